"""``python -m pneu_sim.replay``: a bag republished on ROS 2 with its timing, seen by another node."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest


def test_replay_republishes_the_bag(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from pneu_msgs_py import cdr
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.middleware import create_node
    from pneu_sim.tools.orchestrate import free_domain

    subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "free", "0", "--duration", "1", "--quiet",
                    "--out", str(tmp_path / "b")], check=True, capture_output=True)
    domain = free_domain()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    node = create_node("test_listener")
    got: list[tuple[int, int]] = []
    sub = node.subscription(T.TOPICS[T.MASTER_STATE], depth=2000)
    other = node.subscription(T.TOPICS[T.SLAVE_STATE], depth=2000)  # a reader of each topic played
    try:
        proc = subprocess.Popen([sys.executable, "-m", "pneu_sim.replay", str(tmp_path / "b"), "--rate", "2",
                                 "--topics", "/master/state", "/slave/state", "--domain-id", str(domain),
                                 "--start", "stdin"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, env=dict(os.environ))
        # both ends matched (a best-effort reader drops what comes before it has matched the writer), then go
        assert proc.stdout.readline().strip() == "READY", proc.stderr.read()
        end = time.monotonic() + 60
        while (sub.matched() < 1 or other.matched() < 1) and time.monotonic() < end:
            node.wait([sub], 20_000_000)
        proc.stdin.write("START\n")
        proc.stdin.flush()
        end = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < end:
            node.wait([sub], 50_000_000)
            got += [(cdr.deserialize(d, "sensor_msgs/msg/JointState").header.stamp.to_ns(), rx) for d, rx in sub.take()]
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 0, err
        assert "replayed 1002 messages on 2 topics" in out
        end = time.monotonic() + 10  # the last samples in flight (the replay lingers MATCH_SETTLE_S for them)
        while len(got) < 501 and time.monotonic() < end:
            node.wait([sub], 20_000_000)
            got += [(cdr.deserialize(d, "sensor_msgs/msg/JointState").header.stamp.to_ns(), rx) for d, rx in sub.take()]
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
