"""Standard ROS 2 tooling on a run: a stock operator's console (tests/pneu_graph/stock_operator.py, not project
code) drives the slave through its lifecycle services and its enable service, and reads /diagnostics and
/rosout, during an orchestrated run with a link cut."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

STOCK = Path(__file__).with_name("stock_operator.py")
OK, WARN, ERROR, STALE = 0, 1, 2, 3


def test_a_stock_console_drives_the_slave_and_reads_its_diagnostics(tmp_path: Path) -> None:
    from pneu_sim.tools.orchestrate import free_domain

    domain = free_domain()
    env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    console = subprocess.Popen([sys.executable, str(STOCK), "--timeout", "90"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=env)
    try:
        # the link is cut 2 s into the run for 1.5 s; the console re-enables, deactivates and activates
        run = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0.1", "--domain-id",
                              str(domain), "--duration", "10", "--outage", "2:1.5", "--out", str(tmp_path / "bag"),
                              "--json"], capture_output=True, text=True, timeout=180, env=dict(os.environ))
        out, err = console.communicate(timeout=90)
    finally:
        if console.poll() is None:
            console.kill()
            console.wait()
    assert run.returncode == 0, run.stderr[-2000:]
    assert console.returncode == 0, err[-2000:]
    seen = json.loads(out.strip().splitlines()[-1])
    assert seen["failed"] is None, seen
    diag = seen["diagnostics"]
    levels = [lv for _t, lv, _m, _h in diag]
    messages = [m for _t, _lv, m, _h in diag]
    # lifecycle: active during the run; deactivate holds the slave (WARN: an operator's hold), activate resumes
    assert seen["states"] == {"running": "active", "deactivated": "inactive", "activated": "active"}, seen["states"]
    assert seen["calls"]["deactivate"] is True and seen["calls"]["activate"] is True
    assert seen["calls"]["level_deactivated"] == WARN
    assert "safe_hold (deactivated)" in messages
    # diagnostics: ERROR in the link cut's safe hold, OK again after the re-enable, STALE at the end
    assert "safe_hold (timeout)" in messages
    cut = messages.index("safe_hold (timeout)")
    assert levels[cut] == ERROR and OK in levels[:cut] and OK in levels[cut:]
    assert levels[-1] == STALE and messages[-1] == "stopped"
    assert {h for _t, _lv, _m, h in diag} == {"sim"}  # the driver
    # enable: a wrong session is refused with the reason; while cut, refused for want of fresh samples
    wrong = seen["calls"]["wrong_session"]
    assert wrong["successful"] is False and "is not this run's" in wrong["reason"], wrong
    assert seen["calls"]["right_session"] == {"successful": True, "reason": ""}
    assert all("fresh master samples" in r["reason"] for r in seen["calls"]["refused_while_cut"])
    # logs: the nodes' lines on /rosout
    slave_log = [m for n, _lv, m in seen["rosout"] if n == "pneu_slave"]
    assert "mode safe_hold" in slave_log and "re-enable accepted (service)" in slave_log, slave_log
    assert any("re-enable refused (service): session" in m for m in slave_log)
    # the run's own figures: the bag holds what was published
    result = json.loads(run.stdout)
    assert all(c["published"] == c["recorded"] for c in result["counts"].values())
