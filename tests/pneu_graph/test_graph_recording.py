"""Recording survives faults: SIGKILL of the recorder, or of the whole run, leaves a bag that opens."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from graph_procs import descendants, wait_nodes


# rosbags closes an MCAP chunk at 1 MiB; the graph records about 0.5 MB/s, so the chunk being
# written when the process dies holds at most about 2 s of messages: allow 3 s.
MAX_LOSS_S = 3.0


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


def _last_log_ns(bag: Path) -> int:
    from rosbags.rosbag2 import Reader

    with Reader(bag) as r:
        return r.end_time


def test_recorder_killed_mid_run(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    proc = subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0.1", "--duration", "8",
                             "--allow-exit", "pneu_recorder", "--out", str(bag), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        rec = wait_nodes(proc.pid, ("pneu_msgs_py.recorder",))["pneu_msgs_py.recorder"]
        deadline = time.monotonic() + 60
        while not any(bag.glob("*.mcap")) and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(6.0)  # discovery, then some seconds of the run
        killed_ns = time.time_ns()
        os.kill(rec, signal.SIGKILL)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err[-2000:]
    result = json.loads(out)
    assert "pneu_recorder" in result["died"] and sum(result["recovered_messages"].values()) > 1000
    assert _opens(bag) == sum(result["recovered_messages"].values())
    assert _last_log_ns(bag) >= killed_ns - MAX_LOSS_S * 1e9
    assert (tmp_path / "bag.partial").is_dir()  # the damaged original, kept


def test_whole_run_killed(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    proc = subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", "soft", "0", "--duration", "20",
                             "--out", str(bag)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_nodes(proc.pid, ("pneu_msgs_py.recorder",))
        deadline = time.monotonic() + 60
        while not any(bag.glob("*.mcap")) and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(7.0)
        every = [proc.pid, *descendants(proc.pid)]
        killed_ns = time.time_ns()
        for p in every:  # all at once, as a power cut would: nobody finalizes anything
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
    assert _last_log_ns(bag) >= killed_ns - MAX_LOSS_S * 1e9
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
