"""Two hosts: master in one network namespace, slave, channel and recorder in another, joined by a veth pair.

The test creates its own namespaces and link (nothing leaves them) and runs a full scenario across it,
with the deployment's discovery settings: each host's Fast DDS profile from ``python -m pneu_msgs_py.fastdds
--interface <its address> --peers <both>`` (UDP on that interface only, unicast, no multicast, no shared
memory), with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``, and a start instant sent to every process,
as the orchestrator does.  The veth's byte counters show that the master's streams crossed the link.  It skips,
saying why, where the machine forbids network namespaces (not root, no `ip`, no veth).
"""
from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from netns import ip as _ip

from pneu_msgs_py.bag import read_arrays
from pneu_msgs_py.node_runtime import TEARDOWN_TIMEOUT_MARK
from pneu_sim.model.params import params_dir

DURATION_S = 6.0
DELAY_S = 0.1


def _lines(proc: subprocess.Popen) -> queue.Queue:
    """Its stdout, line by line, from a reader thread (so that waiting for a line can time out)."""
    q: queue.Queue = queue.Queue()

    def pump() -> None:
        for line in proc.stdout:
            q.put(line)
        q.put(None)

    threading.Thread(target=pump, daemon=True).start()
    return q


def _node(ns: str, profile: Path, module: str, params: list[str], log: Path) -> subprocess.Popen:
    env = dict(os.environ, ROS_DOMAIN_ID="7", ROS_AUTOMATIC_DISCOVERY_RANGE="SYSTEM_DEFAULT",
               FASTRTPS_DEFAULT_PROFILES_FILE=str(profile), PYTHONUNBUFFERED="1")
    cmd = ["ip", "netns", "exec", ns, sys.executable, "-m", module, "--ros-args", *params]
    with open(log, "w") as err:  # the child keeps its own descriptor
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err, text=True,
                                env=env, start_new_session=True)
    proc.lines = _lines(proc)
    proc.log = log
    return proc


def _exit_code(name: str, proc: subprocess.Popen, timeout: float) -> int:
    """Its exit code, 0 also when its run completed but its middleware's teardown timed out (the node then
    prints its stacks and exits with 1; shown as a warning, as the orchestrator names it in
    ``stuck_at_exit``); if it has not exited within ``timeout``, its threads' stacks (SIGUSR1: the nodes dump
    them on stderr) in the failure."""
    try:
        code = proc.wait(timeout)
        log = proc.log.read_text()
        if code != 0 and TEARDOWN_TIMEOUT_MARK in log:
            warnings.warn(f"{name}: teardown timed out after its run:\n{log[log.index(TEARDOWN_TIMEOUT_MARK):][:3000]}",
                          stacklevel=2)
            return 0
        return code
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGUSR1)  # `ip netns exec` execs the node: this is its PID
        time.sleep(1.0)
        tail = proc.log.read_text()[-3000:]
        raise AssertionError(f"{name} did not exit within {timeout} s of STOP; its stderr:\n{tail}") from None


def _rx_bytes(ns: str, iface: str) -> int:
    """Bytes received so far on ``iface`` inside namespace ``ns``."""
    r = _ip("-n", ns, "-s", "-j", "link", "show", iface)
    assert r.returncode == 0, r.stderr
    return int(json.loads(r.stdout)[0]["stats64"]["rx"]["bytes"])


def _wait_line(proc: subprocess.Popen, word: str, timeout: float) -> None:
    end = time.monotonic() + timeout
    while True:
        left = end - time.monotonic()
        if left <= 0:
            raise AssertionError(f"no {word} within {timeout} s")
        try:
            line = proc.lines.get(timeout=left)
        except queue.Empty:
            raise AssertionError(f"no {word} within {timeout} s") from None
        if line is None:
            raise AssertionError(f"process ended before {word} (exit code {proc.wait()})")
        if line.strip().startswith(word):
            return


def test_scenario_across_two_namespaces(two_hosts, tmp_path: Path) -> None:
    ns_m, ns_s = two_hosts["ns"]
    v_m, v_s = two_hosts["veth"]
    a_m, a_s = two_hosts["addr"]
    prof_m, prof_s = tmp_path / "master_host.xml", tmp_path / "slave_host.xml"
    for path, addr in ((prof_m, a_m), (prof_s, a_s)):
        r = subprocess.run([sys.executable, "-m", "pneu_msgs_py.fastdds", "--interface", addr, "--peers",
                            f"{a_m},{a_s}", "--out", str(path)], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
    teleop = str(params_dir() / "teleop.yaml")
    common = ["--params-file", teleop, "-p", "start:=stdin", "-p", f"duration_s:={DURATION_S}",
              "-p", f"expected_delay_s:={DELAY_S}", "-p", "session:=twohosts"]
    bag = tmp_path / "bag"
    procs = {
        "recorder": _node(ns_s, prof_s, "pneu_msgs_py.recorder",
                          ["--params-file", teleop, "-p", f"output:={bag}", "-p", "start:=stdin"],
                          tmp_path / "recorder.log"),
        "channel": _node(ns_s, prof_s, "pneu_channel.node",
                         ["--params-file", teleop, "-p", f"delay_s:={DELAY_S}", "-p", "start:=stdin"],
                         tmp_path / "channel.log"),
        "slave": _node(ns_s, prof_s, "pneu_slave.node", [*common, "-p", "environment:=stiff"],
                       tmp_path / "slave.log"),
        "master": _node(ns_m, prof_m, "pneu_master.node", common, tmp_path / "master.log"),
    }
    rx0 = _rx_bytes(ns_s, v_s)
    try:
        for p in procs.values():
            _wait_line(p, "READY", 60.0)
        t0 = time.time_ns() + 500_000_000
        for name in ("channel", "slave", "master"):
            procs[name].stdin.write(f"START {t0}\n")
            procs[name].stdin.flush()
        done = {}
        for name in ("slave", "master"):
            _wait_line(procs[name], "DONE", DURATION_S + 30)
        procs["channel"].stdin.write("STOP\n")
        procs["channel"].stdin.flush()
        _exit_code("channel", procs["channel"], 15)
        for name in ("slave", "master"):
            procs[name].stdin.write("STOP\n")
            procs[name].stdin.flush()
        time.sleep(0.3)
        procs["recorder"].stdin.write("STOP\n")
        procs["recorder"].stdin.flush()
        _exit_code("recorder", procs["recorder"], 60)
        for name in ("slave", "master"):
            done[name] = _exit_code(name, procs[name], 15)
        assert done == {"slave": 0, "master": 0}, done
        assert procs["recorder"].returncode == 0
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, 9)
                p.wait(5)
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
    # and the run is the scenario's: same metric names and sound figures as in process
    res = subprocess.run([sys.executable, "-m", "pneu_sim.analyze", str(bag), "--json"], capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr
    m = json.loads(res.stdout)
    assert m["first_contact_s"] == pytest.approx(1.59, abs=0.05)
    # bounded, and free motion not oscillating (in contact the sim gains ring against the stiff obstacle,
    # in process too: test_sim_simulate)
    assert m["free_tracking_rms_mm"] < 0.5 and m["stability"]["verdict"] != "diverged"
    assert m["stability"]["phases"]["free"]["verdict"] in ("stable", "settling"), m["stability"]
