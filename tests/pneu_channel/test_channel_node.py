"""The channel node's own logic: stamps, live parameter changes, the release path, bad parameters."""
from __future__ import annotations

import time

import pytest

from pneu_msgs_py import cdr
from pneu_msgs_py.node_runtime import NodeArgumentError


@pytest.fixture()
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> None:
    from pneu_sim.tools.orchestrate import free_domain

    monkeypatch.setenv("ROS_DOMAIN_ID", str(free_domain()))


@pytest.fixture()
def channel(ros_domain):
    from pneu_channel.node import ChannelNode

    node = ChannelNode(["--ros-args", "-p", "delay_s:=0.1", "-p", "jitter_s:=0.0"])
    try:
        yield node
    finally:
        node.node.close()


def test_stamp_is_read_from_the_cdr_bytes() -> None:
    from pneu_channel.node import stamp_ns

    t = 1_765_000_000_123_456_789
    assert stamp_ns(cdr.serialize_joint_state(t, "master", 0.05, 0.0, 1.0)) == t


def test_delay_changes_while_running(channel) -> None:
    assert channel.set_parameter("delay_s", 0.05) is None
    assert channel.params.delay_ns == 50_000_000
    assert channel.to_slave.line.params.delay_ns == channel.to_master.line.params.delay_ns == 50_000_000
    assert "delay_ns" in channel.set_parameter("delay_s", -1.0)
    assert "loss" in channel.set_parameter("loss", 1.0)
    assert "cannot change 'order'" in channel.set_parameter("order", "latest")
    assert "expected a number" in channel.set_parameter("jitter_s", "x")
    assert channel.params.delay_ns == 50_000_000 and channel.params.loss == 0.0


class _Arrivals:
    """Stands in for a subscription: hands out the samples given, one per take_one."""

    def __init__(self, *samples: bytes) -> None:
        self.samples = [(s, time.time_ns()) for s in samples]
        self.calls = 0

    def take_one(self):
        self.calls += 1
        return self.samples.pop(0) if self.samples else None


def test_samples_are_scheduled_at_stamp_plus_delay(channel) -> None:
    sent = []
    channel.to_slave.publish = lambda data: sent.append(data)
    now = time.time_ns()
    data = cdr.serialize_joint_state(now, "master", 0.05, 0.0, 0.0)
    channel._inputs = ((_Arrivals(data), channel.to_slave),)
    channel._relay_arrivals(now)
    assert not sent and channel.to_slave.line.next_release_ns() == now + 100_000_000


def test_a_sample_late_on_arrival_goes_out_at_once(channel) -> None:
    sent = []
    channel.to_master.publish = lambda data: sent.append(data)
    now = time.time_ns()
    late = cdr.serialize_joint_state(now - 200_000_000, "slave", 0.05, 0.0, 0.0)  # stamped 200 ms ago
    channel._inputs = ((_Arrivals(late), channel.to_master),)
    channel._relay_arrivals(now)
    assert sent == [late] and channel.to_master.on_arrival == 1 and len(channel.to_master.line) == 0


def test_each_direction_is_relayed_after_one_take(channel) -> None:
    """At zero delay the master's sample goes out before the slave's is taken, and both before the rest."""
    channel.set_parameter("delay_s", 0.0)
    order = []
    channel.to_slave.publish = lambda data: order.append(("to_slave", data, slaves.calls))
    channel.to_master.publish = lambda data: order.append(("to_master", data, slaves.calls))
    now = time.time_ns()
    m = [cdr.serialize_joint_state(now - k, "master", 0.05, 0.0, 0.0) for k in (2000, 1000)]
    s = [cdr.serialize_joint_state(now - k, "slave", 0.05, 0.0, 0.0) for k in (2000, 1000)]
    masters, slaves = _Arrivals(*m), _Arrivals(*s)
    channel._inputs = ((masters, channel.to_slave), (slaves, channel.to_master))
    channel._relay_arrivals(now)
    assert order == [("to_slave", m[0], 0), ("to_master", s[0], 1), ("to_slave", m[1], 1), ("to_master", s[1], 2)]
    assert channel.to_slave.on_arrival == channel.to_master.on_arrival == 2


@pytest.mark.parametrize("args, needle", [
    (["-p", "delay_s:=-0.1"], "delay_s"),
    (["-p", "loss:=2.0"], "loss"),
    (["-p", "loss:=1.0"], "loss"),
    (["-p", "order:=lifo"], "order"),
    (["-p", "dleay_s:=0.1"], "unknown parameter 'dleay_s'"),
])
def test_bad_parameters_are_named(ros_domain, args, needle) -> None:
    from pneu_channel.node import ChannelNode

    with pytest.raises(NodeArgumentError, match=needle):
        ChannelNode(["--ros-args", *args])
