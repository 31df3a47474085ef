"""Recording survives faults: SIGKILL of the recorder, or of the whole run, leaves a bag that opens."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from graph_procs import descendants, wait_nodes

MAX_LOSS_S = 0.5
"""A recorder killed at any moment after the run starts loses at most this much of every stream (it closes a
chunk every pneu_msgs_py.parameters.FLUSH_EVERY_S = 0.25 s)."""
STREAMS = ("/master/state", "/slave/state", "/master/pressure_p", "/master/pressure_n", "/slave/pressure_p",
           "/slave/pressure_n", "/master/valve_cmd", "/slave/valve_cmd", "/slave/contact")
"""The sides' 500 Hz topics: they start with the run."""
RELAYED = ("/slave/master_state", "/master/slave_state")
"""The channel's 500 Hz topics: they start one delay after the run."""


def _check_losses(bag: Path, t0_ns: int, delay_s: float, killed_ns: int) -> dict[str, float]:
    """Seconds lost at the end of each 500 Hz stream (kill time - last message kept); fails where a stream
    that had run longer than MAX_LOSS_S lost more than MAX_LOSS_S (a stream younger than that may be empty)."""
    last = _last_per_topic_ns(bag)
    lost, short = {}, {}
    for topic in (*STREAMS, *RELAYED):
        began = t0_ns + (int(delay_s * 1e9) if topic in RELAYED else 0)
        lost[topic] = (killed_ns - last[topic]) / 1e9 if topic in last else None
        if killed_ns - MAX_LOSS_S * 1e9 > began and (topic not in last or lost[topic] > MAX_LOSS_S):
            short[topic] = lost[topic]
    assert not short, f"lost more than {MAX_LOSS_S} s (kill - last message kept, s): {short}"
    return lost


def _opens(bag: Path) -> int:
    """Messages in the bag, read with rosbags and with mcap (neither uses our code)."""
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    with Reader(bag) as r:
        n = sum(1 for _ in r.messages())
    (mcap_file,) = bag.glob("*.mcap")
    with open(mcap_file, "rb") as fh:
        assert sum(1 for _ in make_reader(fh).iter_messages()) == n
    return n


def _last_per_topic_ns(bag: Path) -> dict[str, int]:
    """Log time of the last message of each topic, read with rosbags."""
    from rosbags.rosbag2 import Reader

    last: dict[str, int] = {}
    with Reader(bag) as r:
        for conn, t, _raw in r.messages():
            last[conn.topic] = max(t, last.get(conn.topic, 0))
    return last


def _run_started_ns(proc: subprocess.Popen, timeout_s: float = 90.0) -> int:
    """The run's t = 0 (wall clock, ns), from the orchestrator's ``run starts at`` line on stderr."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        line = proc.stderr.readline()
        if not line:
            raise AssertionError(f"orchestrator ended before the run started (exit {proc.wait()})")
        if line.startswith("run starts at "):
            return int(line.split()[3])
    raise AssertionError("the run did not start")


@pytest.mark.parametrize("kill_after_s", [0.3, 2.1, 4.7])
def test_recorder_killed_at_any_moment_loses_at_most_half_a_second(tmp_path: Path, kill_after_s: float) -> None:
    """SIGKILL of the recorder at a moment of the run (its first second, mid-run, late): the orchestrator
    recovers the bag, the run goes on, and on every 500 Hz topic the last message kept is at most
    MAX_LOSS_S before the kill."""
    bag = tmp_path / "bag"
    duration = f"{kill_after_s + 1.5:g}"  # the run goes on 1.5 s after the kill
    proc = subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0.1", "--duration", duration,
                             "--allow-exit", "pneu_recorder", "--out", str(bag), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        rec = wait_nodes(proc.pid, ("pneu_msgs_py.recorder",))["pneu_msgs_py.recorder"]
        t0 = _run_started_ns(proc)
        kill_at = t0 + int(kill_after_s * 1e9)
        while time.time_ns() < kill_at:
            time.sleep(min(0.01, max(0.0, (kill_at - time.time_ns()) / 1e9)))
        killed_ns = time.time_ns()
        os.kill(rec, signal.SIGKILL)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err[-2000:]
    result = json.loads(out)
    assert "pneu_recorder" in result["died"]
    assert _opens(bag) == sum(result["recovered_messages"].values())
    lost = _check_losses(bag, t0, 0.1, killed_ns)
    print(f"killed {(killed_ns - t0) / 1e9:.3f} s after the start: lost (s) "
          + ", ".join(f"{t} {v:.3f}" if v is not None else f"{t} all" for t, v in lost.items()))
    assert sum(result["recovered_messages"].values()) > 0
    assert (tmp_path / "bag.partial").is_dir()  # the damaged original, kept


def test_whole_run_killed(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    proc = subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", "soft", "0", "--duration", "6",
                             "--out", str(bag)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_nodes(proc.pid, ("pneu_msgs_py.recorder",))
        t0 = _run_started_ns(proc)
        kill_at = t0 + int(2.5e9)
        while time.time_ns() < kill_at:
            time.sleep(0.01)
        every = [proc.pid, *descendants(proc.pid)]
        killed_ns = time.time_ns()
        for p in every:  # all at once, as a crash of the host's session would: nobody finalizes anything
            try:
                os.kill(p, signal.SIGKILL)
            except ProcessLookupError:
                pass
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (bag / "metadata.yaml").exists()  # the writer never closed
    r = subprocess.run([sys.executable, "-m", "pneu_msgs_py.recover", str(bag), "--json"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["needed"] and sum(info["messages"].values()) > 1000
    assert _opens(bag) == sum(info["messages"].values())
    _check_losses(bag, t0, 0.0, killed_ns)
    again = subprocess.run([sys.executable, "-m", "pneu_msgs_py.recover", str(bag)], capture_output=True, text=True)
    assert again.returncode == 0 and "nothing to do" in again.stdout


def test_recover_refuses_what_is_not_a_bag(tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-m", "pneu_msgs_py.recover", str(tmp_path / "none")], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "argument BAG" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    (tmp_path / "empty").mkdir()
    r = subprocess.run([sys.executable, "-m", "pneu_msgs_py.recover", str(tmp_path / "empty")], capture_output=True,
                       text=True)
    assert r.returncode == 1 and "one .mcap" in r.stderr
