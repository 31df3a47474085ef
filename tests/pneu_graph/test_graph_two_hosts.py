"""Two hosts: master in one network namespace, slave, channel and recorder in another, joined by a veth pair.

The test creates its own namespaces and link (nothing leaves them) and runs a full scenario across it with
the per-host commands of docs/deployment.md, read from the guide (``pneu_host slave ...`` and ``pneu_host
master ...`` after ``. .venv/bin/activate``), with the namespaces' addresses for the guide's, and a bag
directory, ``--duration`` and ``--json`` added: each host's nodes get the deployment's Fast DDS profile
(UDP on that interface only, unicast, no multicast, no shared memory), and the slave's host drives the
master across the link through the lifecycle services.  The veth's byte counters show that the master's
streams crossed the link.  It skips, saying why, where the machine forbids network namespaces (not root, no
`ip`, no veth).
"""
from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from netns import ip as _ip

from pneu_msgs_py.bag import read_arrays

DURATION_S = 6.0
DELAY_S = 0.1
ROOT = Path(__file__).resolve().parents[2]
GUIDE_ADDRESSES = {"10.0.0.1": 0, "10.0.0.2": 1}
"""The guide's master and slave host addresses, replaced by the namespaces' (index into the fixture's)."""


def guide_commands() -> dict[str, list[str]]:
    """The per-host commands of docs/deployment.md (the lines starting ``pneu_host ROLE``), as argument lists."""
    text = (ROOT / "docs" / "deployment.md").read_text().replace("\\\n", " ")
    out: dict[str, list[str]] = {}
    for line in text.splitlines():
        if line.strip().startswith("pneu_host "):
            words = shlex.split(line.strip())
            if len(words) > 1 and words[1] in ("slave", "master"):
                out.setdefault(words[1], words)
    assert set(out) == {"slave", "master"}, "docs/deployment.md lost its per-host commands"
    return out


def _host(ns: str, words: list[str], log: Path) -> subprocess.Popen:
    """``words`` run in namespace ``ns`` after ``. .venv/bin/activate``, as a user types them."""
    script = f". {shlex.quote(str(ROOT / '.venv' / 'bin' / 'activate'))} && exec {shlex.join(words)}"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("ROS_", "FASTRTPS_", "VIRTUAL_ENV"))}
    with open(log, "w") as err:
        return subprocess.Popen(["ip", "netns", "exec", ns, "bash", "-c", script], stdout=subprocess.PIPE,
                                stderr=err, text=True, env=env, start_new_session=True)


def _rx_bytes(ns: str, iface: str) -> int:
    """Bytes received so far on ``iface`` inside namespace ``ns``."""
    r = _ip("-n", ns, "-s", "-j", "link", "show", iface)
    assert r.returncode == 0, r.stderr
    return int(json.loads(r.stdout)[0]["stats64"]["rx"]["bytes"])


def test_guide_commands_run_a_scenario_across_two_namespaces(two_hosts, tmp_path: Path) -> None:
    if not (ROOT / ".venv" / "bin" / "activate").exists():
        pytest.skip("no .venv here (bash scripts/dev.sh setup makes it)")
    ns_m, ns_s = two_hosts["ns"]
    _v_m, v_s = two_hosts["veth"]
    addresses = two_hosts["addr"]
    bag = tmp_path / "bag"
    cmds = {}
    for role, words in guide_commands().items():
        words = [",".join(addresses[GUIDE_ADDRESSES[a]] if a in GUIDE_ADDRESSES else a for a in w.split(","))
                 for w in words]
        words += ["--duration", str(DURATION_S), "--json"] + (["--out", str(bag)] if role == "slave" else [])
        cmds[role] = words
    for words in cmds.values():
        assert words[2:4] == ["stiff", str(DELAY_S)], words
    rx0 = _rx_bytes(ns_s, v_s)
    logs = {role: tmp_path / f"{role}.log" for role in ("master", "slave")}
    procs = {role: _host(ns_m if role == "master" else ns_s, cmds[role], logs[role]) for role in ("master", "slave")}
    out = {}
    try:
        for role in ("slave", "master"):
            try:
                out[role], _ = procs[role].communicate(timeout=180)
            except subprocess.TimeoutExpired:
                raise AssertionError(f"the {role} host did not finish: {logs[role].read_text()[-3000:]}") from None
            assert procs[role].returncode == 0, (role, logs[role].read_text()[-3000:])
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, 9)
                p.wait(5)
    slave, master = json.loads(out["slave"]), json.loads(out["master"])
    assert master["exit_code"] == 0 and master["nodes"]["pneu_master"]["cycles"] >= DURATION_S * 500
    assert set(slave["nodes"]) == {"pneu_recorder", "pneu_channel", "pneu_slave"}
    # the master's four streams crossed the veth (not shared memory): about 4 x 500 Hz x 100 bytes
    crossed = _rx_bytes(ns_s, v_s) - rx0
    assert crossed > 0.5 * 4 * 500 * 80 * DURATION_S, crossed
    # the master's samples crossed the link: recorded on the slave's host, at 500 Hz, delayed 0.1 s
    arrays = read_arrays(bag, ["/master/state", "/slave/state", "/slave/master_state"])
    for topic in ("/master/state", "/slave/state"):
        st = np.sort(arrays[topic].stamp_ns)
        assert st.size >= 0.99 * DURATION_S * 500, (topic, st.size)
        rate = (st.size - 1) / ((st[-1] - st[0]) / 1e9)
        assert abs(rate - 500.0) <= 5.0, (topic, rate)
    rx = arrays["/slave/master_state"]
    delay_ms = (rx.log_time_ns - rx.stamp_ns) / 1e6
    assert np.median(delay_ms) == pytest.approx(DELAY_S * 1e3, abs=3.0)
    # and the run is the scenario's: same metric names and sound figures as in process (the slave host's
    # figures are the analysis of its bag)
    res = subprocess.run([sys.executable, "-m", "pneu_sim.analyze", str(bag), "--json"], capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr
    m = json.loads(res.stdout)
    assert m["first_contact_s"] == slave["first_contact_s"]
    assert m["first_contact_s"] == pytest.approx(1.59, abs=0.05)
    # bounded, and free motion not oscillating (in contact the sim gains ring against the stiff obstacle,
    # in process too: test_sim_simulate)
    assert m["free_tracking_rms_mm"] < 0.5 and m["stability"]["verdict"] != "diverged"
    assert m["stability"]["phases"]["free"]["verdict"] in ("stable", "settling"), m["stability"]
