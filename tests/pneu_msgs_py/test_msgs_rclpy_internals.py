"""rclpy's private API as :mod:`pneu_msgs_py.rclpy_internals` uses it: one test per internal, on plain rclpy.

An rclpy release that changes one of them fails the test named after it here (and nothing is hidden behind
the middleware's own classes: each test builds its rclpy entities with rclpy's public API and calls the one
function under test).  Waits are for the event, with a deadline.
"""
from __future__ import annotations

import time

import pytest

from pneu_msgs_py import cdr
from pneu_msgs_py import rclpy_internals as R

rclpy = pytest.importorskip("rclpy")
DEADLINE_S = 20.0
"""Longest wait for a sample or a response on loopback (discovery included)."""


@pytest.fixture()
def ros(monkeypatch: pytest.MonkeyPatch):
    """An rclpy context on a free domain, initialised with ``-p given:=3``, and a node in it."""
    from rclpy.signals import SignalHandlerOptions

    from pneu_sim.tools.orchestrate import free_domain

    monkeypatch.setenv("ROS_DOMAIN_ID", str(free_domain()))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ctx = rclpy.Context()
    rclpy.init(args=["seam", "--ros-args", "-p", "given:=3"], context=ctx,
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("seam_test", context=ctx)
    try:
        yield ctx, node
    finally:
        node.destroy_node()
        ctx.try_shutdown()


def _float64():
    from std_msgs.msg import Float64

    return Float64


def _until(done, what: str) -> None:
    end = time.monotonic() + DEADLINE_S
    while not done():
        if time.monotonic() > end:
            raise AssertionError(f"no {what} within {DEADLINE_S} s")
        time.sleep(0.01)


def test_raw_publisher(ros) -> None:
    """CDR bytes published raw arrive as the message they encode (read with rclpy's public API)."""
    ctx, node = ros
    got = []
    node.create_subscription(_float64(), "seam_raw_pub", got.append, 10)
    publish = R.raw_publisher(node.create_publisher(_float64(), "seam_raw_pub", 10))
    executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
    executor.add_node(node)

    def arrived() -> bool:
        publish(cdr.serialize_float64(1.5))
        executor.spin_once(timeout_sec=0.05)
        return bool(got)

    _until(arrived, "sample")
    assert got[0].data == 1.5


def test_raw_taker(ros) -> None:
    """A message published with rclpy's public API is taken as its CDR bytes, with its reception time and
    sequence number."""
    _ctx, node = ros
    pub = node.create_publisher(_float64(), "seam_raw_take", 10)
    take = R.raw_taker(node.create_subscription(_float64(), "seam_raw_take", lambda _m: None, 10, raw=True),
                       _float64())
    assert take() is None
    got = []

    def arrived() -> bool:
        pub.publish(_float64()(data=2.5))
        s = take()
        if s is not None:
            got.append(s)
        return bool(got)

    t0 = time.time_ns()
    _until(arrived, "sample")
    data, info = got[0]
    assert bytes(data) == cdr.serialize_float64(2.5)
    assert info["received_timestamp"] >= t0 - 1_000_000_000 and info["publication_sequence_number"] >= 1


def test_parameter_overrides(ros) -> None:
    """What ``--ros-args -p`` gave, before it is declared."""
    _ctx, node = ros
    over = R.parameter_overrides(node)
    assert over["given"].value == 3
    assert "not_given" not in over


def test_wait_set(ros) -> None:
    """A wait set for one subscription and one guard condition: nothing ready times out after the timeout."""
    ctx, node = ros
    ws = R.wait_set(1, ctx)
    sub = node.create_subscription(_float64(), "seam_wait_set", lambda _m: None, 10, raw=True)
    guard = node.create_guard_condition(lambda: None)
    t = time.monotonic()
    R.wait(ws, [sub], guard, 50_000_000)
    assert time.monotonic() - t >= 0.04


def test_wait(ros) -> None:
    """The wait returns when the guard is triggered and when a sample arrives, long before its timeout."""
    ctx, node = ros
    ws = R.wait_set(1, ctx)
    sub = node.create_subscription(_float64(), "seam_wait", lambda _m: None, 10, raw=True)
    take = R.raw_taker(sub, _float64())
    guard = node.create_guard_condition(lambda: None)
    guard.trigger()
    t = time.monotonic()
    R.wait(ws, [sub], guard, int(DEADLINE_S * 1e9))
    assert time.monotonic() - t < DEADLINE_S / 2
    publish = R.raw_publisher(node.create_publisher(_float64(), "seam_wait", 10))
    end = time.monotonic() + DEADLINE_S
    while (got := take()) is None:  # until discovery matched the two: then one wait sees the sample
        assert time.monotonic() < end, "no sample"
        publish(cdr.serialize_float64(4.0))
        R.wait(ws, [sub], node.create_guard_condition(lambda: None), 100_000_000)
    assert bytes(got[0]) == cdr.serialize_float64(4.0)


def test_take_request(ros) -> None:
    """A parameter-service request is taken in the caller's thread and answered with the service's callback."""
    from rcl_interfaces.srv import ListParameters

    ctx, node = ros
    node.declare_parameter("given", 0)
    client_node = rclpy.create_node("seam_client", context=ctx)
    try:
        assert all(R.take_request(srv) == (None, None) for srv in node.services)
        client = client_node.create_client(ListParameters, "/seam_test/list_parameters")
        _until(client.service_is_ready, "service")
        future = client.call_async(ListParameters.Request())
        executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
        executor.add_node(client_node)
        answered = []

        def done() -> bool:
            for srv in node.services:
                request, header = R.take_request(srv)
                if header is not None:
                    srv.send_response(srv.callback(request, srv.srv_type.Response()), header)
                    answered.append(srv.srv_name)
            executor.spin_once(timeout_sec=0.05)
            return future.done()

        _until(done, "response")
        assert [a.lstrip("/") for a in answered] == ["seam_test/list_parameters"]
        assert "given" in future.result().result.names
    finally:
        client_node.destroy_node()


def test_log_writer(ros) -> None:
    """A line written goes to /rosout with the node's name, the severity, the text and the caller's function;
    a severity below the logger's level is not written."""
    from rcl_interfaces.msg import Log
    from rclpy.executors import SingleThreadedExecutor

    ctx, node = ros
    got = []
    node.create_subscription(Log, "/rosout", got.append, 100)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    write = R.log_writer(node.get_logger())

    def caller() -> None:  # as node_runtime.log calls it: the writer names the frame two up
        write("warning", "seam log line")

    def emit() -> None:
        caller()

    end = time.monotonic() + DEADLINE_S
    while not any(m.msg == "seam log line" for m in got):
        assert time.monotonic() < end, "no /rosout line"
        write("debug", "seam debug line")  # below the default level (info): never written
        emit()
        ex.spin_once(timeout_sec=0.05)
    line = next(m for m in got if m.msg == "seam log line")
    assert (line.name, line.level, line.function) == ("seam_test", Log.WARN, "emit")
    assert not any(m.msg == "seam debug line" for m in got)
    assert R.LOG_LEVELS == ("debug", "info", "warning", "error")
