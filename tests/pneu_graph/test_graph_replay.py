"""``python -m pneu_sim.replay``: a bag republished on DDS with its timing, seen by an independent subscriber."""
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest


def test_replay_republishes_the_bag(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from pneu_msgs_py import cdr, topics as T
    from pneu_msgs_py.middleware import create_node
    from pneu_sim.orchestrate import free_domain

    subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "free", "0", "--duration", "1", "--quiet",
                    "--out", str(tmp_path / "b")], check=True, capture_output=True)
    domain = free_domain()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    monkeypatch.setenv("PNEU_MIDDLEWARE", "cyclonedds")
    node = create_node("test_listener")
    got: list[tuple[int, float]] = []
    lock = threading.Lock()

    def on_state(data: bytes, rx: int) -> None:
        m = cdr.deserialize(data, "sensor_msgs/msg/JointState")
        with lock:
            got.append((m.header.stamp.to_ns(), rx))

    sub = node.subscribe(T.TOPICS[T.MASTER_STATE], on_state)
    try:
        res = subprocess.run([sys.executable, "-m", "pneu_sim.replay", str(tmp_path / "b"), "--rate", "2",
                              "--topics", "/master/state", "/slave/state", "--domain-id", str(domain)],
                             capture_output=True, text=True, timeout=60, env=dict(os.environ))
        assert res.returncode == 0, res.stderr
        assert "replayed 1002 messages on 2 topics" in res.stdout
        time.sleep(0.3)
    finally:
        node.close()
    stamps = [s for s, _ in got]
    assert len(stamps) == 501 and stamps == sorted(stamps)  # every sample, in order, stamps kept
    assert stamps[0] == 0 and stamps[-1] == 1_000_000_000
    # (the playback speed itself is a timing figure, not asserted here: machines are noisy)


def test_replay_bad_input(tmp_path: Path) -> None:
    for args, needle in (([str(tmp_path / "nope")], "not a rosbag2 directory"),
                         ([str(tmp_path), "--rate", "0"], "--rate")):
        res = subprocess.run([sys.executable, "-m", "pneu_sim.replay", *args], capture_output=True, text=True)
        assert res.returncode == 2 and needle in res.stderr
