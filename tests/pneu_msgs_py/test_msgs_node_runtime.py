"""ROS 2 command-line conventions and the middleware choice."""
from __future__ import annotations

from pathlib import Path

import pytest

from pneu_msgs_py import middleware
from pneu_msgs_py.node_runtime import DelayStats, LoopClock, NodeArgumentError, Parameters, parse_ros_args


def test_parse_ros_args(tmp_path: Path) -> None:
    f = tmp_path / "p.yaml"
    f.write_text("/**:\n  ros__parameters:\n    delay_s: 0.5\n    seed: 1\n"
                 "chan:\n  ros__parameters:\n    seed: 2\n    nested: {a: 1.5}\n")
    name, params, rest = parse_ros_args(
        ["--foo", "--ros-args", "-r", "__node:=chan", "--params-file", str(f), "-p", "delay_s:=0.1",
         "-p", "order:=latest", "--"], "pneu_channel")
    assert name == "chan" and rest == ["--foo"]
    assert params == {"delay_s": 0.1, "seed": 2, "nested.a": 1.5, "order": "latest"}


@pytest.mark.parametrize("argv, needle", [
    (["--ros-args", "-p", "delay_s"], "expected NAME:=VALUE"),
    (["--ros-args", "-p"], "needs a value"),
    (["--ros-args", "--bogus"], "unknown ROS argument"),
    (["--ros-args", "--params-file", "/nonexistent.yaml"], "cannot read"),
])
def test_parse_ros_args_errors(argv: list[str], needle: str) -> None:
    with pytest.raises(NodeArgumentError, match=needle):
        parse_ros_args(argv, "n")


def test_parameters_typed_and_unknown_refused() -> None:
    p = Parameters("n", {"delay_s": "slow", "sed": 3})
    p.declare({"delay_s": 0.0, "seed": 0})
    with pytest.raises(NodeArgumentError, match="unknown parameter 'sed'"):
        p.check_unknown()
    with pytest.raises(NodeArgumentError, match="parameter delay_s: expected a number"):
        p.float("delay_s")
    assert Parameters("n", {"seed": 4}, {"seed": 0}).int("seed", 0) == 4


def test_backend_choice(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PNEU_MIDDLEWARE", "cyclonedds")
    assert middleware.backend_name() == "cyclonedds"
    monkeypatch.setenv("PNEU_MIDDLEWARE", "auto")
    assert middleware.backend_name() == "cyclonedds"  # no rclpy on this machine
    monkeypatch.setenv("PNEU_MIDDLEWARE", "zenoh")
    with pytest.raises(middleware.MiddlewareError, match="PNEU_MIDDLEWARE"):
        middleware.backend_name()


@pytest.mark.parametrize("value, ok", [("0", True), ("232", True), ("233", False), ("x", False), ("-1", False)])
def test_domain_id(monkeypatch: pytest.MonkeyPatch, value: str, ok: bool) -> None:
    monkeypatch.setenv("ROS_DOMAIN_ID", value)
    if ok:
        assert middleware.domain_id() == int(value)
    else:
        with pytest.raises(middleware.MiddlewareError, match="ROS_DOMAIN_ID"):
            middleware.domain_id()


def test_default_dds_config_is_loopback_unicast(monkeypatch: pytest.MonkeyPatch) -> None:
    from pneu_msgs_py import dds_backend

    monkeypatch.delenv("CYCLONEDDS_URI", raising=False)
    cfg = dds_backend.default_config()
    assert '<NetworkInterface name="lo"/>' in cfg and "<AllowMulticast>false</AllowMulticast>" in cfg
    assert '<Peer address="127.0.0.1"/>' in cfg
    monkeypatch.setenv("CYCLONEDDS_URI", "file:///etc/cyclone.xml")
    assert dds_backend.default_config() is None


def test_loop_clock_deadlines() -> None:
    import threading
    import time

    period = 2_000_000
    clock = LoopClock(time.time_ns() + 1_000_000, period)
    stop = threading.Event()
    wakes = [clock.wait_next(stop) for _ in range(20)]
    assert all(w >= clock.t0_ns + i * period for i, w in enumerate(wakes))
    assert len(clock.late_ns) == 20 and min(clock.late_ns) >= 0


def test_delay_stats() -> None:
    d = DelayStats(maxlen=3)
    for x in (1_000_000, 2_000_000, 3_000_000, 4_000_000):
        d.add(x)
    s = d.summary_ms()
    assert s["delay_samples"] == 3 and s["delay_max_ms"] == 4.0 and s["delay_p50_ms"] == 3.0
