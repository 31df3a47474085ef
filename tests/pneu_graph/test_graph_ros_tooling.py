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
    # only activate ends an operator's hold: the enable service refuses, saying so
    held = seen["calls"]["enable_while_deactivated"]
    assert held["successful"] is False and "deactivated" in held["reason"], held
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
    # `ros2 param dump` gives a file that starts the node again: configured (inactive) from it alone
    _starts_from_dump(seen["dump"], tmp_path)
    # the shipped SROS2 policy (deploy/sros2/policy.xml) allows each node exactly what it has in the graph
    from pneu_msgs_py.sros2 import node_endpoints

    for node, ends in node_endpoints().items():
        want = {k: sorted(n.replace("~/", f"/{node}/") for n in v) for k, v in ends.items()}
        assert seen["endpoints"][node] == want, node


GAIN = Path(__file__).with_name("stock_gain.py")


def test_a_gain_set_mid_run_is_ramped_in_without_a_valve_step(tmp_path: Path) -> None:
    """A stock client halves the master's C_y (500 -> 250 V/m, the exp gains) while the operator pushes in free
    motion at 0.1 s: the delayed slave lags by millimetres, so an immediate change would step the master's valve
    by |dC_y| |y_s - y_m| (about 0.6 V); ramped in over 0.5 s, no period's step exceeds the bound
    B = 2 x the largest step of the 0.5 s before + |dC_y| max|y_s - y_m| / N (N = 250 periods of the ramp)."""
    import numpy as np

    from pneu_msgs_py import topics as T
    from pneu_msgs_py.bag import BagReader
    from pneu_sim.tools.orchestrate import free_domain

    domain = free_domain()
    env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    client = subprocess.Popen([sys.executable, str(GAIN), "--node", "pneu_master", "--name", "position_gain_V_per_m",
                               "--value", "250.0", "--timeout", "90"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env=env)
    bag = tmp_path / "bag"
    try:
        run = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "free", "0.1", "--gains", "exp",
                              "--domain-id", str(domain), "--duration", "4", "--out", str(bag), "--json"],
                             capture_output=True, text=True, timeout=180, env=dict(os.environ))
        out, err = client.communicate(timeout=90)
    finally:
        if client.poll() is None:
            client.kill()
            client.wait()
    assert run.returncode == 0, run.stderr[-2000:]
    assert client.returncode == 0, err[-2000:]
    seen = json.loads(out.strip().splitlines()[-1])
    assert seen["set"] == {"successful": True, "reason": ""} and seen["read"] == 250.0, seen
    t_set = seen["set_ns"]
    reader = BagReader(bag)
    u = np.array([(t, m.data) for _tp, t, m in reader.messages([T.MASTER_VALVE_CMD])])
    y_m = np.array([(t, m.position[0]) for _tp, t, m in reader.messages([T.MASTER_STATE])])
    y_s = np.array([(t, m.position[0]) for _tp, t, m in reader.messages([T.MASTER_SLAVE_STATE])])
    ramp_ns, n = 500_000_000, 250
    steps, t_steps = np.abs(np.diff(u[:, 1])), u[1:, 0]
    before = steps[(t_steps >= t_set - ramp_ns) & (t_steps < t_set)]
    during = (t_steps >= t_set) & (t_steps < t_set + ramp_ns + 200_000_000)  # served within 0.1 s, + a margin
    err_y = np.interp(t_steps[during], y_s[:, 0], y_s[:, 1]) - np.interp(t_steps[during], y_m[:, 0], y_m[:, 1])
    bound = 2.0 * before.max() + 250.0 * np.abs(err_y).max() / n
    immediate = 250.0 * abs(np.interp(t_set, y_s[:, 0], y_s[:, 1]) - np.interp(t_set, y_m[:, 0], y_m[:, 1]))
    print(f"gain change: largest step before {before.max():.4f} V, during the ramp {steps[during].max():.4f} V, "
          f"bound {bound:.4f} V, an immediate change {immediate:.3f} V")
    assert immediate > 5.0 * bound, (immediate, bound)  # the bound tells a ramp from a step
    assert steps[during].max() <= bound, (steps[during].max(), bound)
    # it took effect: the master's status shows the new gain, ramping, then ramped in
    status = [(t, {kv.key: kv.value for kv in m.status[0].values}) for _tp, t, m in reader.messages([T.MASTER_STATUS])]
    gains = [(t, float(v["position_gain_V_per_m"]), v["gain_ramping"]) for t, v in status if v["mode"] != "stopped"]
    assert all(g == 500.0 for t, g, _r in gains if t < t_set)
    assert any(r == "true" for t, _g, r in gains if t > t_set)
    assert gains[-1][1:] == (250.0, "false")


def _starts_from_dump(dumped: dict, tmp_path: Path) -> None:
    import signal

    import yaml

    from pneu_msgs_py.middleware import NodeManager
    from pneu_sim.tools.orchestrate import free_domain

    params = dumped["/pneu_slave"]["ros__parameters"]
    assert params["position_gain_V_per_m"] == 800.0 and params["force_gain_V_per_N"] == 4.0  # the values in use
    assert params["start"] == "lifecycle" and isinstance(params["session"], str)
    path = tmp_path / "slave.yaml"
    path.write_text(yaml.safe_dump(dumped))
    domain = str(free_domain())
    env = dict(os.environ, ROS_DOMAIN_ID=domain)
    node = subprocess.Popen([sys.executable, "-m", "pneu_slave.node", "--ros-args",
                             "--params-file", str(path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, start_new_session=True)
    old = os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_DOMAIN_ID"] = domain
    manager = NodeManager("dump_check")
    try:
        state = None
        for _ in range(100):  # configured within 20 s (the wait is for the answer, not a sleep)
            state = manager.state("pneu_slave", timeout_s=0.2)
            if state is not None or node.poll() is not None:
                break
        assert state == "inactive", (state, node.poll(), node.stderr.read() if node.poll() is not None else "")
    finally:
        manager.close()
        if old is None:
            os.environ.pop("ROS_DOMAIN_ID", None)
        else:
            os.environ["ROS_DOMAIN_ID"] = old
        if node.poll() is None:
            os.killpg(node.pid, signal.SIGINT)
        code = node.wait(20)
    assert code == 0, node.stderr.read()[-2000:]


def test_safety_limits_are_read_only_node_parameters(tmp_path: Path) -> None:
    """A side's safety limits are node parameters: the model file itself is a valid --params-file, a -p value
    overrides it, ros2 param get shows what is in use, a set is refused (read-only), a bad value stops the
    node with one line naming the file and the key."""
    import signal

    from pneu_msgs_py.middleware import NodeManager
    from pneu_sim.model.params import params_dir
    from pneu_sim.tools.orchestrate import free_domain

    domain = str(free_domain())
    env = dict(os.environ, ROS_DOMAIN_ID=domain)
    cmd = [sys.executable, "-m", "pneu_slave.node", "--ros-args", "--params-file", str(params_dir() / "safety.yaml")]
    node = subprocess.Popen([*cmd, "-p", "safety.timeout_s:=0.2", "-p", "start:=lifecycle"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)
    old = os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_DOMAIN_ID"] = domain
    manager = NodeManager("safety_check")
    try:
        state = None
        for _ in range(100):
            state = manager.state("pneu_slave", timeout_s=0.2)
            if state is not None or node.poll() is not None:
                break
        assert state == "inactive", (state, node.poll())
        got = manager.get_parameters("pneu_slave", ["safety.timeout_s", "safety.hold_force_limit_N"])
        assert got == {"safety.timeout_s": 0.2, "safety.hold_force_limit_N": 20.0}
        refused = manager.set_parameters("pneu_slave", {"safety.timeout_s": 0.5})
        assert refused is not None and refused[0][0] is False and "read-only" in refused[0][1]
    finally:
        manager.close()
        if old is None:
            os.environ.pop("ROS_DOMAIN_ID", None)
        else:
            os.environ["ROS_DOMAIN_ID"] = old
        if node.poll() is None:
            os.killpg(node.pid, signal.SIGINT)
        node.wait(20)
    bad = subprocess.run([*cmd, "-p", "safety.timeout_s:=-1.0"], capture_output=True, text=True, timeout=60, env=env)
    lines = bad.stderr.strip().splitlines()
    assert bad.returncode == 2 and len(lines) == 1, bad.stderr
    assert "safety.yaml: safety.timeout_s: must be a finite number > 0" in lines[0]
