"""Faults on the node graph: a cut link (--outage) and a killed channel; the slave's safe hold from the bag."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from graph_procs import wait_nodes, wait_progress

from pneu_sim.analysis.bagdata import mode_timeline, safe_hold_summary
from pneu_sim.config.loader import load_model

# The bag's clock for "input went silent" is the recorder's receive time of the last
# /slave/master_state, which the slave receives within a millisecond or two of it (before
# or after); the hold's stamp is the slave's tick.  Allowance for that measurement: 5 ms
# either way.
MEASUREMENT_MS = 5.0


@pytest.fixture(scope="module")
def limits():
    m = load_model()
    return m.safety.timeout_s * 1e3, m.period_ns / 1e6


def _orchestrate(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", *args, "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_cut_link_holds_the_slave_and_re_enable_resumes(tmp_path: Path, limits) -> None:
    timeout_ms, period_ms = limits
    bag = tmp_path / "bag"
    proc = _orchestrate("stiff", "0.1", "--duration", "6", "--outage", "2:1.5", "--enable-at", "4.5",
                        "--out", str(bag))
    try:
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err[-2000:]
    s = safe_hold_summary(bag)
    assert s["reason"] == "timeout"
    assert timeout_ms - MEASUREMENT_MS < s["latency_ms"] <= timeout_ms + period_ms + MEASUREMENT_MS, s
    assert s["drift_mm"] < 0.2, s  # nothing moves while held
    assert s["resumed_ns"] is not None and s["running_ns"] is not None, s  # ENABLE at 4.5 s, ramp of 1 s
    assert s["max_step_V"] < 1.0, s
    master = [m for _t, m, _v in mode_timeline(bag, "master")]
    assert master[-1] == "stopped" and "remote_lost" in master and master[-2] == "running"  # faded back in
    result = json.loads(out)
    assert result["scenario"]["outage"] == [2.0, 1.5]


def test_killed_channel_holds_the_slave(tmp_path: Path, limits) -> None:
    timeout_ms, period_ms = limits
    bag = tmp_path / "bag"
    # without --json: its progress lines on stderr say when the run is under way
    proc = subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0.1", "--duration", "8",
                             "--allow-exit", "pneu_channel", "--out", str(bag)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        channel = wait_nodes(proc.pid, ("pneu_channel",))["pneu_channel"]
        wait_progress(proc.stderr, 50.0)  # 4 s of the 8 s run: into contact
        os.kill(channel, signal.SIGKILL)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err[-2000:]
    assert "note: pneu_channel died during the run" in out
    s = safe_hold_summary(bag)
    assert s["last_received_ns"] is not None, s  # it teleoperated before the kill
    assert timeout_ms - MEASUREMENT_MS < s["latency_ms"] <= timeout_ms + period_ms + MEASUREMENT_MS, s
    assert s["drift_mm"] < 0.2, s
    assert s["resumed_ns"] is None  # no re-enable: it stays held
    assert [m for _t, m, _v in mode_timeline(bag, "slave")][-2] == "safe_hold"  # (the last one is "stopped")


def test_slave_on_a_serial_board_holds_when_the_board_goes_silent(tmp_path: Path, limits) -> None:
    """Hardware in the loop, in software: the slave node drives a simulated I/O board on a pty."""
    board = subprocess.Popen([sys.executable, "-m", "pneu_sim.sim_board", "--role", "slave", "--env", "stiff",
                              "--fault", "silent"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bag = tmp_path / "bag"
    proc = None
    try:
        port = board.stdout.readline().split()[1]
        # the simulated board is a Python process on a shared 2-core machine: give it 50 ms to answer
        proc = subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0.1", "--duration", "7",
                                 "--slave-driver", f"serial:{port}", "--driver-timeout", "0.05", "--out", str(bag)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wait_progress(proc.stderr, 40.0)  # 3 s of the 7 s run at least: teleoperating on the board
        board.send_signal(signal.SIGUSR1)  # the board stops answering
        out, err = proc.communicate(timeout=120)
    finally:
        for p in (proc, board):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(5)
    assert proc.returncode == 0, err[-2000:]
    modes = mode_timeline(bag, "slave")
    held = [(t, v) for t, m, v in modes if m == "safe_hold"]
    assert held and held[0][1]["mode_reason"].startswith("driver: timeout"), modes[-3:]
    running = [t for t, m, _v in modes if m == "running"]
    assert running and running[0] < held[0][0]  # it teleoperated on the board before the fault
