"""The graph as processes: every way a run ends (duration, SIGINT, SIGTERM, a node killed), bad input."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from graph_procs import cmdline, descendants, wait_gone, wait_line, wait_nodes, wait_progress


def _start(tmp_path: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", *args, "--out", str(tmp_path / "bag")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_node_death_is_reported_and_leaves_no_orphans(tmp_path: Path) -> None:
    proc = _start(tmp_path, "stiff", "0.1", "--duration", "20")
    try:
        nodes = wait_nodes(proc.pid, ("pneu_slave", "pneu_master", "pneu_channel"))
        wait_progress(proc.stderr, 0.0)  # discovery done, run under way
        every = descendants(proc.pid)
        os.kill(nodes["pneu_slave"], signal.SIGKILL)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1
    assert "pneu_slave" in err and "exited" in err
    left = wait_gone(every)
    assert not left, [cmdline(p) for p in left]


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 130)])
def test_interrupt_stops_everything(tmp_path: Path, sig: int, code: int) -> None:
    """Ctrl-C or SIGTERM to the orchestrator: every node stops, none crashes (no abort, no core)."""
    proc = _start(tmp_path, "soft", "0", "--duration", "20")
    try:
        wait_nodes(proc.pid, ("pneu_slave", "pneu_master", "pneu_channel"))
        wait_progress(proc.stderr, 0.0)  # the run under way
        every = descendants(proc.pid)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code
    assert "terminate called" not in err and "core dumped" not in err
    assert not wait_gone(every)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("module", ["pneu_channel.node", "pneu_master.node", "pneu_msgs_py.recorder"])
def test_a_node_stopped_by_a_signal_exits_cleanly(tmp_path: Path, module: str, sig: int) -> None:
    """A node on its own (start:=auto) finishes on SIGINT/SIGTERM: exit code 0, its DONE line, no abort.

    rclpy's own signal handlers are not installed; the node's handler stops the loop, and the node
    destroys its middleware entities before its context is shut down."""
    from pneu_sim.tools.orchestrate import free_domain

    env = dict(os.environ, ROS_DOMAIN_ID=str(free_domain()))
    extra = ["-p", f"output:={tmp_path / 'bag'}"] if module.endswith("recorder") else []
    proc = subprocess.Popen([sys.executable, "-m", module, "--ros-args", *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        # up, waiting for peers that never come (or, the recorder, recording)
        wait_line(proc.stderr, lambda line: "waiting for its peers" in line or "recording to" in line)
        assert proc.poll() is None
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err[-1500:]
    assert "terminate called" not in err
    if module.endswith("recorder"):
        assert out.strip().splitlines()[-1].startswith("DONE ") and (tmp_path / "bag" / "metadata.yaml").is_file()


@pytest.mark.parametrize("args, needle", [
    (["wall", "0.1"], "argument ENV"),
    (["stiff", "-1"], "argument DELAY"),
    (["stiff", "0.1", "--loss", "2"], "argument --loss"),
    (["stiff", "0.1", "--domain-id", "999"], "argument --domain-id"),
    (["stiff", "0.1", "--params-dir", "/nonexistent"], "/nonexistent"),
    (["stiff", "0.1", "--outage", "1"], "argument --outage"),
    (["stiff", "0.1", "--allow-exit", "pneu_slave"], "argument --allow-exit"),
    (["stiff", "0.1", "--slave-driver", "usb0"], "argument --slave-driver"),
])
def test_bad_input_starts_nothing(tmp_path: Path, args: list[str], needle: str) -> None:
    t0 = time.monotonic()
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", *args, "--out", str(tmp_path / "b")],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert needle in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "b").exists()
    assert time.monotonic() - t0 < 20


def test_bad_parameter_file_starts_nothing(tmp_path: Path, params_copy: Path) -> None:
    """The orchestrator validates the files the nodes will read, before starting them."""
    text = (params_copy / "valve_fit.yaml").read_text().replace("degree_u: 3", "degree_u: x")
    (params_copy / "valve_fit.yaml").write_text(text)
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0", "--params-dir",
                          str(params_copy), "--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "valve_fit.degree_u" in res.stderr


def test_node_start_failure_is_reported(tmp_path: Path) -> None:
    """A node that exits at start (its board's serial port does not exist) stops the run, named, exit code 1."""
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "free", "0", "--duration", "2",
                          "--slave-driver", "serial:/dev/pneu_no_such_port", "--out", str(tmp_path / "b")],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 1
    assert re.search(r"node pneu_slave exited with code 2: .*pneu_no_such_port", res.stderr), res.stderr


def test_an_rmw_this_ros_lacks_starts_nothing(tmp_path: Path) -> None:
    """RMW_IMPLEMENTATION naming an RMW that is not there: one line, exit code 2, before any node starts (rcl
    would end the orchestrator itself when it joins the graph)."""
    env = dict(os.environ, RMW_IMPLEMENTATION="rmw_nonexistent_cpp")
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "free", "0", "--duration", "2",
                          "--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=60, env=env)
    assert res.returncode == 2 and not (tmp_path / "b").exists()
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "RMW_IMPLEMENTATION" in lines[0] and "rmw_nonexistent_cpp" in lines[0], res.stderr
