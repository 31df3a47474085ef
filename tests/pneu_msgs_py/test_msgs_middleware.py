"""The rclpy layer of the nodes: arguments, declared parameters and their services, take, wait, close."""
from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from pneu_msgs_py import cdr
from pneu_msgs_py import topics as T
from pneu_msgs_py.middleware import MiddlewareError, NodeArgumentError, create_node
from pneu_msgs_py.parameters import ParamSpec

SPECS = (ParamSpec("delay_s", 0.0, "one-way delay, s", read_only=False, low=0.0, high=60.0),
         ParamSpec("order", "fifo", "order policy", choices=("fifo", "latest")),
         ParamSpec("seed", 0, "seed", low=0),
         ParamSpec("name_tag", "", "free text"))


@pytest.fixture()
def domain(monkeypatch: pytest.MonkeyPatch) -> int:
    from pneu_sim.tools.orchestrate import free_domain

    d = free_domain()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(d))
    return d


@pytest.fixture()
def nodes(domain):
    made = []

    def make(*args, **kw):
        n = create_node(*args, **kw)
        made.append(n)
        return n

    try:
        yield make
    finally:
        for n in made:
            n.close()


def test_ros_arguments_are_parsed_by_rclpy(nodes, tmp_path: Path) -> None:
    f = tmp_path / "p.yaml"
    f.write_text("renamed:\n  ros__parameters:\n    seed: 2\n    delay_s: 0.5\nother:\n  ros__parameters:\n    seed: 9\n")
    n = nodes("pneu_x", ["--ros-args", "-r", "__node:=renamed", "--params-file", str(f), "-p", "delay_s:=0.1",
                         "-p", "order:=latest"], SPECS)
    assert n.name == "renamed"
    assert n.parameters == {"delay_s": 0.1, "order": "latest", "seed": 2, "name_tag": ""}
    assert n.info["middleware"] == "rclpy" and n.info["rmw"].startswith("rmw_")


@pytest.mark.parametrize("argv, error, needle", [
    (["--ros-args", "-p", "delay_s:=0"], NodeArgumentError, r"parameter delay_s: expected a double, got 0 \(write 0.0\)"),
    (["--ros-args", "-p", "delay_s:=-1.0"], NodeArgumentError, r"parameter delay_s: -1.0 outside \[0.0, 60.0\]"),
    (["--ros-args", "-p", "seed:=-3"], NodeArgumentError, "parameter seed: -3 outside"),
    (["--ros-args", "-p", "order:=lifo"], NodeArgumentError, "parameter order: 'lifo' not one of fifo, latest"),
    (["--ros-args", "-p", "dleay_s:=0.1"], NodeArgumentError, "unknown parameter 'dleay_s'"),
    (["extra"], NodeArgumentError, "unexpected argument 'extra'"),
    (["--ros-args", "--bogus"], MiddlewareError, "unknown ROS argument"),
    (["--ros-args", "-p", "delay_s"], MiddlewareError, "invalid ROS arguments: Couldn't parse parameter override"),
    (["--ros-args", "--params-file", "/nonexistent.yaml"], MiddlewareError, "/nonexistent.yaml"),
])
def test_bad_arguments_are_named_in_one_line(domain, argv, error, needle) -> None:
    with pytest.raises(error, match=needle) as info:
        create_node("pneu_x", argv, SPECS).close()
    assert "\n" not in str(info.value) and ", at /" not in str(info.value)


def test_a_file_given_after_p_overrides_it(nodes, tmp_path: Path) -> None:
    """rcl's order: a node's section of a later file wins over -p given before it (why the orchestrator
    passes its file first)."""
    f = tmp_path / "p.yaml"
    f.write_text("pneu_x:\n  ros__parameters:\n    seed: 2\n")
    assert nodes("pneu_x", ["--ros-args", "--params-file", str(f), "-p", "seed:=5"], SPECS).parameters["seed"] == 5
    assert nodes("pneu_x", ["--ros-args", "-p", "seed:=5", "--params-file", str(f)], SPECS).parameters["seed"] == 2


def _serve_while(node, done: threading.Event) -> threading.Thread:
    def loop() -> None:
        while not done.is_set():
            node.serve()
            time.sleep(0.005)

    t = threading.Thread(target=loop, daemon=True)
    t.start()
    return t


def test_parameter_services_describe_accept_and_refuse(nodes) -> None:
    import rclpy
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, SetParameters

    n = nodes("pneu_x", [], SPECS)
    applied = []

    def apply(name, value):
        if value > 10.0:
            return "too large for this test"
        applied.append((name, value))
        return None

    n.on_parameter_change(apply)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    client_node = rclpy.create_node("stock_client", context=ctx)
    done = threading.Event()
    _serve_while(n, done)
    try:
        def call(srv_type, name, request):
            cli = client_node.create_client(srv_type, f"/pneu_x/{name}")
            assert cli.wait_for_service(timeout_sec=10.0)
            fut = cli.call_async(request)
            ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
            ex.add_node(client_node)
            ex.spin_until_future_complete(fut, timeout_sec=10.0)
            ex.remove_node(client_node)
            return fut.result()

        desc = call(DescribeParameters, "describe_parameters", DescribeParameters.Request(names=["delay_s", "order"]))
        d, o = desc.descriptors
        assert d.type == ParameterType.PARAMETER_DOUBLE and not d.read_only
        assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.0, 60.0)
        assert o.read_only and "fifo, latest" in o.additional_constraints

        def set_(name, value):
            v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
            return call(SetParameters, "set_parameters",
                        SetParameters.Request(parameters=[ParameterMsg(name=name, value=v)])).results[0]

        ok = set_("delay_s", 0.05)
        assert ok.successful and applied == [("delay_s", 0.05)] and n.parameters["delay_s"] == 0.05
        refused = set_("delay_s", 20.0)
        assert not refused.successful and "too large" in refused.reason and n.parameters["delay_s"] == 0.05
        out_of_range = set_("delay_s", 100.0)
        assert not out_of_range.successful and n.parameters["delay_s"] == 0.05
        sv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="latest")
        ro = call(SetParameters, "set_parameters",
                  SetParameters.Request(parameters=[ParameterMsg(name="order", value=sv)])).results[0]
        assert not ro.successful and "read-only" in ro.reason
    finally:
        done.set()
        client_node.destroy_node()
        ctx.try_shutdown()


class _StockClient:
    """A stock rclpy client node in its own context (not project code), calling services of a node served by
    another thread."""

    def __init__(self) -> None:
        import rclpy

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("stock_client", context=self.ctx)

    def call(self, srv_type, name: str, request):
        import rclpy

        cli = self.node.create_client(srv_type, name)
        assert cli.wait_for_service(timeout_sec=10.0), name
        fut = cli.call_async(request)
        ex = rclpy.executors.SingleThreadedExecutor(context=self.ctx)
        ex.add_node(self.node)
        ex.spin_until_future_complete(fut, timeout_sec=10.0)
        ex.remove_node(self.node)
        return fut.result()

    def close(self) -> None:
        self.node.destroy_node()
        self.ctx.try_shutdown()


def test_a_managed_node_answers_the_stock_lifecycle_services(nodes) -> None:
    """The standard ~/get_state and ~/change_state, answered by serve(); a handler that refuses keeps the state,
    with its reason logged."""
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState, GetState

    n = nodes("pneu_managed", [], SPECS, managed=True)
    calls = []
    n.on_transition("configure", lambda: calls.append("configure"))
    n.on_transition("deactivate", lambda: "not in this test")

    def broken():
        raise RuntimeError("a handler that fails")

    n.on_transition("shutdown", broken)
    assert n.lifecycle_state == "unconfigured"
    assert n.trigger("configure") and n.lifecycle_state == "inactive" and calls == ["configure"]
    client, done = _StockClient(), threading.Event()
    server = _serve_while(n, done)
    try:
        def change(tid):
            return client.call(ChangeState, "/pneu_managed/change_state",
                               ChangeState.Request(transition=Transition(id=tid))).success

        def state():
            return client.call(GetState, "/pneu_managed/get_state", GetState.Request()).current_state.label

        assert state() == "inactive"
        assert change(Transition.TRANSITION_ACTIVATE) and state() == "active" and n.lifecycle_state == "active"
        assert not change(Transition.TRANSITION_DEACTIVATE) and state() == "active"  # refused: stays
        assert not change(Transition.TRANSITION_CONFIGURE)  # not a transition of 'active'
        # a handler that raises refuses; a shutdown finalizes all the same (ROS 2's design), and the node tracks it
        assert not change(Transition.TRANSITION_ACTIVE_SHUTDOWN) and state() == "finalized" == n.lifecycle_state
    finally:
        done.set()
        server.join()
        client.close()
    with pytest.raises(ValueError, match="transition 'pause'"):
        n.on_transition("pause", lambda: None)


def test_a_request_service_answers_accepted_or_refused_with_the_reason(nodes) -> None:
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    n = nodes("pneu_req", [], SPECS)
    got = []

    def handler(args):
        got.append(args)
        return (True, "") if args.get("session") == "s1" else (False, f"session {args.get('session')!r}: no")

    n.request_service("/pneu_req/enable", handler)
    client, done = _StockClient(), threading.Event()
    server = _serve_while(n, done)
    try:
        def ask(session):
            v = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=session)
            res = client.call(SetParameters, "/pneu_req/enable",
                              SetParameters.Request(parameters=[ParameterMsg(name="session", value=v)]))
            return res.results[0].successful, res.results[0].reason

        assert ask("s1") == (True, "")
        assert ask("s2") == (False, "session 's2': no")
        assert got == [{"session": "s1"}, {"session": "s2"}]
    finally:
        done.set()
        server.join()
        client.close()


def test_take_gives_bytes_reception_times_and_losses(nodes) -> None:
    pub_node, sub_node = nodes("pneu_pub", []), nodes("pneu_sub", [])
    spec = T.TOPICS[T.MASTER_STATE]
    pub = pub_node.publisher(spec)
    sub = sub_node.subscription(spec, depth=3)
    end = time.monotonic() + 10
    while (pub.matched() < 1 or sub.matched() < 1) and time.monotonic() < end:
        time.sleep(0.01)
    pub.publish(cdr.serialize_joint_state(time.time_ns(), "master", 0.0, 0.0, 0.0))
    sub_node.wait([sub], 1_000_000_000)
    assert len(sub.take()) == 1 and sub.lost == 0  # the first sample starts the count
    sent = []
    for i in range(5):
        t = time.time_ns()
        data = cdr.serialize_joint_state(t, "master", 0.01 * i, 0.0, 0.0)
        pub.publish(data)
        sent.append((t, data))
    sub_node.wait([sub], 1_000_000_000)
    time.sleep(0.2)
    got = sub.take()
    taken = time.time_ns()
    # depth 3: the two oldest were dropped by the reader's history, and counted
    assert [d for d, _ in got] == [d for _, d in sent[2:]]
    assert sub.lost == 2 and sub.taken == 4
    assert all(t <= rx <= taken for (t, _), (_, rx) in zip(sent[2:], got))
    assert sub.take() == []


def test_wait_returns_on_wake_and_on_timeout(nodes) -> None:
    n = nodes("pneu_w", [])
    sub = n.subscription(T.TOPICS[T.SLAVE_STATE])
    t = time.monotonic()
    n.wait([sub], 50_000_000)
    assert 0.04 < time.monotonic() - t < 1.0
    threading.Timer(0.05, n.wake).start()
    t = time.monotonic()
    n.wait([sub], 5_000_000_000)
    assert time.monotonic() - t < 2.0


def test_close_is_idempotent(domain) -> None:
    """close() destroys the node and shuts its context down; a second close() finds nothing to do, raises
    nothing, and leaves the node's logger unregistered."""
    from pneu_msgs_py.middleware import node_logger

    n = create_node("pneu_c", [])
    assert node_logger("pneu_c") is not None and n._context.ok()
    n.close()
    assert n._node is None and not n._context.ok() and node_logger("pneu_c") is None
    n.close()
    assert n._node is None and not n._context.ok()
    n.wake()  # a late signal handler must not crash
