"""The one module that touches ROS 2: ``rclpy`` nodes for the graph's processes.

Node code (master, slave, channel, recorder, replay) calls :func:`create_node`
and uses the :class:`Node` it returns; nothing else in ``src/`` imports
``rclpy`` but its seam on rclpy's private API, :mod:`pneu_msgs_py.rclpy_internals`
(raw publish and take, the parameter overrides, the wait set, service
requests taken in the loop thread), where each internal is one function with
its own test.  The nodes are real ROS 2 Jazzy nodes: in the ROS graph under their
names, with parameters declared through rclpy (descriptors with type, range,
read-only) and the standard parameter services; rclpy parses their
``--ros-args`` (``-p NAME:=VALUE``, ``--params-file FILE``, ``-r __node:=NAME``);
the domain is ``ROS_DOMAIN_ID`` and discovery follows
``ROS_AUTOMATIC_DISCOVERY_RANGE`` and ``ROS_STATIC_PEERS``, as for any ROS 2
process.  Messages cross this interface as CDR bytes (the ROS 2 wire format,
:mod:`pneu_msgs_py.cdr`; ``publish_raw`` and raw takes), so no Python message
object is built in the 500 Hz loops.

How it holds 500 Hz on two slow cores (BENCHMARKS.md, ``bench/bench_graph.py``):

* **No executor, no callback thread.**  Each process runs one Python thread.
  A control node sleeps until its next period and then *takes* what arrived
  (:meth:`Subscription.take`): the CDR bytes and the reception time that the
  middleware stamped in its own receive thread on arrival, so neither a
  Python wake-up per message nor a GIL hand-over between threads is needed.
  The channel blocks in :meth:`Node.wait` (an rcl wait set) until a sample
  arrives or its next release falls due.
* **Services on the loop's schedule.**  :meth:`Node.serve` answers pending
  service requests (the parameter services, ``~/get_type_description``) with
  the service's own rclpy callback; the nodes call it at 10 Hz.  A parameter
  change is therefore applied in the loop thread, between two periods.
* **A clean end.**  rclpy's signal handlers are not installed
  (``SignalHandlerOptions.NO``): :func:`pneu_msgs_py.node_runtime.node_main`
  turns SIGINT and SIGTERM into a clean stop, and :meth:`Node.close` destroys
  the node, then shuts its context down, in the thread that used them, with
  no other thread inside rclpy: a thread still inside rcl/Fast DDS while the
  context goes down aborts the teardown (``terminate called without an active
  exception``; ``tests/pneu_graph/test_graph_processes.py`` stops every node
  with a signal and checks for it).

rclpy comes from the pinned PyPI wheels of ROS 2 Jazzy (``requirements-ros.txt``)
or from a sourced ``/opt/ros/jazzy``; the RMW is whatever
``RMW_IMPLEMENTATION`` selects (``rmw_fastrtps_cpp`` by default).
"""
from __future__ import annotations

import importlib
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from . import rclpy_internals
from .parameters import ParamSpec
from .topics import QosSpec, TopicSpec

_clock = time.perf_counter_ns

IGNORED_OVERRIDES = frozenset({"use_sim_time", "start_type_description_service"})
"""Parameters every rclpy node declares itself; a file or ``-p`` may set them."""


class MiddlewareError(RuntimeError):
    """The middleware cannot be set up (rclpy missing, bad ROS arguments, bad domain id, ...)."""


class NodeArgumentError(ValueError):
    """A node parameter or argument is invalid (exit code 2, one line)."""


TRANSITIONS = ("configure", "activate", "deactivate", "cleanup", "shutdown")
"""The managed-node transitions a node may handle (:meth:`Node.on_transition`), by their standard labels."""

_AFTER = {"configure": "inactive", "activate": "active", "deactivate": "inactive", "cleanup": "unconfigured",
          "shutdown": "finalized"}

_LOGGERS: dict[str, Any] = {}


def node_logger(name: str) -> Callable[[str, str], None] | None:
    """``f(level, text)``: the log of the open node named ``name`` (rclpy's: stderr and ``/rosout``, filtered by
    ``--log-level``; :func:`pneu_msgs_py.rclpy_internals.log_writer`), or None."""
    return _LOGGERS.get(name)


def _noop(_msg: Any) -> None:  # subscriptions are taken from, never called back
    return None


def _require_rclpy() -> Any:
    try:
        import rclpy
    except ImportError as exc:
        raise MiddlewareError(
            f"ROS 2 (rclpy) is not importable ({exc}); run 'bash scripts/dev.sh setup' "
            "(PyPI wheels of ROS 2 Jazzy) or source /opt/ros/jazzy/setup.bash") from None
    return rclpy


def middleware_info() -> dict[str, str]:
    """What carries the messages: ``middleware`` (rclpy), ``rmw``, ``ros_distro``, ``rclpy`` version."""
    rclpy = _require_rclpy()
    try:
        from importlib.metadata import PackageNotFoundError, version

        try:
            rclpy_version = version("ros-jazzy-rclpy")
            source = "pypi"
        except PackageNotFoundError:
            rclpy_version, source = "", "system"
    except ImportError:  # pragma: no cover
        rclpy_version, source = "", "system"
    return {"middleware": "rclpy", "rmw": rclpy.get_rmw_implementation_identifier(),
            "ros_distro": os.environ.get("ROS_DISTRO", "jazzy"), "rclpy": rclpy_version or source,
            "ros_source": source}


def rmw_problem(environ: dict[str, str] | None = None) -> str | None:
    """Why ``RMW_IMPLEMENTATION`` cannot work here (no ``lib<it>.so`` where this ROS 2's libraries are), or None.

    rcl ends a process whose ``RMW_IMPLEMENTATION`` it cannot load (exit code 102) as soon as its library is
    loaded, ``import rclpy`` included: a tool that starts nodes and then joins the graph itself asks this
    first, without loading rcl.  The places looked in: the venv's ``lib/`` (the PyPI wheels'), every
    ``AMENT_PREFIX_PATH`` entry's ``lib/``, and ``LD_LIBRARY_PATH``.
    """
    env = os.environ if environ is None else environ
    wanted = env.get("RMW_IMPLEMENTATION", "")
    if not wanted:
        return None
    dirs = [os.path.join(sys.prefix, "lib")]
    dirs += [os.path.join(p, "lib") for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    dirs += [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    if any(os.path.exists(os.path.join(d, f"lib{wanted}.so")) for d in dirs):
        return None
    have = sorted({f[3:-3] for d in dirs if os.path.isdir(d) for f in os.listdir(d)
                   if f.startswith("librmw_") and f.endswith("_cpp.so") and "__" not in f
                   and not f.endswith("_shared_cpp.so")})
    return f"{wanted}: no lib{wanted}.so here" + (f" (this ROS 2 has {', '.join(have)})"
                                                                   if have else "")


def _ros_class(ros_type: str) -> Any:
    pkg, _, name = ros_type.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def qos_profile(spec: QosSpec, depth: int | None = None) -> Any:
    """The rclpy QoS profile of a contract QoS (``depth`` overrides the history depth)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=spec.depth if depth is None else depth,
        reliability=(ReliabilityPolicy.RELIABLE if spec.reliability == "reliable"
                     else ReliabilityPolicy.BEST_EFFORT),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if spec.durability == "transient_local"
                    else DurabilityPolicy.VOLATILE))


class Publisher:
    """Publishes CDR bytes on one topic of the contract, and times every call.

    :attr:`max_ns` is the longest ``publish`` call so far (wall time, ns: what
    the calling loop waited, preemption included) and :attr:`count` the calls:
    the evidence that no reader holds a writer up (a writer that waited for a
    slow reader would show its blocking time here).
    """

    def __init__(self, pub: Any, topic: str) -> None:
        self._pub = pub
        self.topic = topic
        self._raw: Callable[[bytes], None] = rclpy_internals.raw_publisher(pub)
        self.max_ns = 0
        self.count = 0

    def publish(self, data: bytes) -> None:
        """Send ``data``, the serialized message as it goes on the wire."""
        t = _clock()
        self._raw(data)
        d = _clock() - t
        self.count += 1
        if d > self.max_ns:
            self.max_ns = d

    def matched(self) -> int:
        """Number of matched subscriptions."""
        return self._pub.get_subscription_count()


def publish_report(publishers: Iterable[Publisher]) -> dict[str, Any]:
    """The longest publish call of a node's publishers: ``publish_max_ms``, on ``publish_max_topic``,
    over ``published`` calls."""
    pubs = list(publishers)
    worst = max(pubs, key=lambda p: p.max_ns, default=None)
    if worst is None:
        return {}
    return {"publish_max_ms": worst.max_ns / 1e6, "publish_max_topic": worst.topic,
            "published": sum(p.count for p in pubs)}


class Subscription:
    """A subscription that the loop takes from.

    :meth:`take` returns what arrived since the last call, in arrival order,
    as ``(cdr_bytes, received_ns)``: the reception time is the middleware's
    (stamped by its receive thread on arrival, system clock, ns).  A gap in a
    writer's sequence numbers counts as :attr:`lost` (the samples the reader's
    history dropped, or a best-effort sample that never arrived), counted
    from the first sample taken (what a volatile reader missed before it
    matched is not a loss).
    """

    def __init__(self, sub: Any, msg_class: Any) -> None:
        self._sub = sub
        self._take = rclpy_internals.raw_taker(sub, msg_class)
        self._cls = msg_class
        self.lost = 0
        self.taken = 0
        self._last_seq: int | None = None

    def take(self) -> list[tuple[bytes, int]]:
        """Everything that arrived, ``[(cdr_bytes, received_ns), ...]`` in arrival order."""
        out: list[tuple[bytes, int]] = []
        take_one = self.take_one
        while (got := take_one()) is not None:
            out.append(got)
        return out

    def take_one(self) -> tuple[bytes, int] | None:
        """The oldest sample that arrived, ``(cdr_bytes, received_ns)``, or None: one middleware call
        (a relay forwards each sample as soon as it has it, not after the rest was taken)."""
        got = self._take()
        if got is None:
            return None
        data, info = got
        seq = info["publication_sequence_number"]
        last = self._last_seq
        if last is not None and seq > last + 1:
            self.lost += seq - last - 1
        self._last_seq = seq
        self.taken += 1
        return data, info["received_timestamp"]

    def matched(self) -> int:
        """Number of matched publishers."""
        return self._sub.get_publisher_count()


class Node:
    """A ROS 2 node of the graph (rclpy), driven by its process's one loop thread.

    Parameters
    ----------
    name : str
        Default node name (``-r __node:=NAME`` in ``argv`` renames it).
    argv : sequence of str
        The process's arguments after the program name; rclpy parses the ROS
        part (``--ros-args ... [--]``).  Anything else is refused.
    params : sequence of ParamSpec
        The node's parameters, declared with descriptors; values come from
        ``--params-file`` and ``-p`` (rclpy), else the defaults.
    managed : bool
        A managed (lifecycle) node, ``rclpy.lifecycle.LifecycleNode``: it has the
        standard ``~/change_state``, ``~/get_state``, ... services (answered by
        :meth:`serve`, so a transition runs in the loop thread, between two
        periods) and calls the handlers given to :meth:`on_transition`.

    Its logger (:attr:`logger`, :func:`node_logger`) is rclpy's: lines go to
    stderr and to ``/rosout``, at the level ``--ros-args --log-level LEVEL``
    sets.

    Raises
    ------
    MiddlewareError
        rclpy missing, invalid ROS arguments, a parameter file rclpy cannot
        read, the middleware refusing to start.
    NodeArgumentError
        A parameter of the wrong type or out of its range, an unknown one, a
        non-ROS argument.
    """

    def __init__(self, name: str, argv: Sequence[str], params: Sequence[ParamSpec] = (), managed: bool = False) -> None:
        rclpy = _require_rclpy()
        from rclpy.signals import SignalHandlerOptions

        self._context = rclpy.Context()
        try:
            with _quiet_stderr():  # rcl logs its own copy of a parse error; ours is the one line
                rclpy.init(args=[name, *argv], context=self._context,
                           signal_handler_options=SignalHandlerOptions.NO)
        except Exception as exc:  # RCLInvalidROSArgsError, UnknownROSArgsError, RCLError
            if type(exc).__name__ == "UnknownROSArgsError":
                raise MiddlewareError(f"{name}: unknown ROS argument(s) {_first_line(exc)}") from None
            raise MiddlewareError(f"{name}: invalid ROS arguments: {_rcl_message(exc)}") from None
        self._node: Any = None
        try:
            rest = rclpy.utilities.remove_ros_args([name, *argv])[1:]
            if rest:
                raise NodeArgumentError(f"{name}: unexpected argument {rest[0]!r} (node options go after --ros-args)")
            try:
                self._node = (_managed_class()(name, context=self._context) if managed
                              else rclpy.create_node(name, context=self._context))
            except Exception as exc:  # a bad node name or domain id, the RMW refusing
                raise MiddlewareError(f"cannot create node {name}: {_rcl_message(exc)}") from None
            self.name: str = self._node.get_name()
            self.logger: Any = self._node.get_logger()
            """rclpy's logger of the node (stderr and ``/rosout``)."""
            self.log: Callable[[str, str], None] = rclpy_internals.log_writer(self.logger)
            """``log(level, text)``: through :attr:`logger`, at the cost of the C call (no frame inspection)."""
            _LOGGERS[self.name] = self.log
            self.managed = managed
            self.lifecycle_state = "unconfigured" if managed else "active"
            """The managed node's state (``unconfigured``, ``inactive``, ``active``, ``finalized``)."""
            self.info: dict[str, str] = middleware_info()
            """``middleware``, ``rmw``, ``ros_distro``, ``rclpy``: what the node reports in its status."""
            self.specs = {s.name: s for s in params}
            self.parameters: dict[str, Any] = self._declare(params)
            if not managed:  # a managed node may declare more when it configures, then checks (check_unknown)
                self._check_unknown()
        except BaseException:
            self.close()
            raise
        self._on_set: Callable[[str, Any], str | None] | None = None
        if managed:
            self._node.pneu_transition = self._transition
        self._handlers: dict[str, Callable[[], str | None]] = {}
        self._internal = False
        self._wait_set: Any = None
        self._guard = self._node.create_guard_condition(_noop_gc)

    # -- parameters ---------------------------------------------------------------------------
    def _declare(self, specs: Iterable[ParamSpec]) -> dict[str, Any]:
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
        from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

        values: dict[str, Any] = {}
        for s in specs:
            d = ParameterDescriptor(name=s.name, description=s.description, read_only=s.read_only)
            if s.choices:
                d.additional_constraints = "one of: " + ", ".join(s.choices)
            if isinstance(s.default, float) and (s.low is not None or s.high is not None):
                d.floating_point_range = [FloatingPointRange(
                    from_value=float(s.low if s.low is not None else -sys.float_info.max),
                    to_value=float(s.high if s.high is not None else sys.float_info.max), step=0.0)]
            elif isinstance(s.default, int) and not isinstance(s.default, bool) and (
                    s.low is not None or s.high is not None):
                d.integer_range = [IntegerRange(from_value=int(s.low if s.low is not None else -(2 ** 63)),
                                                to_value=int(s.high if s.high is not None else 2 ** 63 - 1),
                                                step=1)]
            try:
                p = self._node.declare_parameter(s.name, s.default, d)
            except InvalidParameterTypeException:
                given = self._override(s.name)
                raise NodeArgumentError(
                    f"{self.name}: parameter {s.name}: expected {_type_word(s.default)}, got {given!r}"
                    + (f" (write {float(given)!r})" if isinstance(s.default, float) and isinstance(given, int)
                       and not isinstance(given, bool) else "")) from None
            except InvalidParameterValueException:
                raise NodeArgumentError(
                    f"{self.name}: parameter {s.name}: {self._override(s.name)!r} outside "
                    f"[{s.low}, {s.high}]") from None
            values[s.name] = p.value
            if s.choices and p.value not in s.choices:
                raise NodeArgumentError(f"{self.name}: parameter {s.name}: {p.value!r} not one of "
                                        f"{', '.join(s.choices)}")
        return values

    def _override(self, name: str) -> Any:
        over = rclpy_internals.parameter_overrides(self._node).get(name)
        return None if over is None else over.value

    def declare(self, specs: Sequence[ParamSpec]) -> dict[str, Any]:
        """Declare more parameters (a managed node's, when it configures: their defaults come from its model);
        their values, with what the command line or a parameter file gave."""
        got = self._declare(specs)
        self.specs.update({s.name: s for s in specs})
        self.parameters.update(got)
        return got

    def check_unknown(self) -> None:
        """Refuse (:class:`NodeArgumentError`) a parameter given for this node that it did not declare."""
        self._check_unknown()

    def _check_unknown(self) -> None:
        """A parameter given for this node but not declared by it is a typo: refused."""
        given = rclpy_internals.parameter_overrides(self._node)
        for key in given:
            if key not in self.specs and key not in IGNORED_OVERRIDES:
                raise NodeArgumentError(f"{self.name}: unknown parameter {key!r}")

    def on_parameter_change(self, apply: Callable[[str, Any], str | None]) -> None:
        """Accept changes of the writable parameters while running.

        ``apply(name, value)`` returns None when it applied the value, else the
        reason it refused it; the set request then gets ``successful = false``
        with that reason and the running value stays.  Read-only parameters are
        refused by rclpy before ``apply`` is called.  Runs in the thread that
        calls :meth:`serve`.
        """
        from rcl_interfaces.msg import SetParametersResult

        self._on_set = apply

        def on_set(params: list[Any]) -> Any:
            for p in params:
                spec = self.specs.get(p.name)
                if spec is None:
                    continue
                if spec.choices and p.value not in spec.choices:
                    return SetParametersResult(successful=False,
                                               reason=f"{p.name}: {p.value!r} not one of {', '.join(spec.choices)}")
                why = apply(p.name, p.value)
                if why is not None:
                    return SetParametersResult(successful=False, reason=f"{p.name}: {why}")
                self.parameters[p.name] = p.value
            return SetParametersResult(successful=True)

        self._node.add_on_set_parameters_callback(on_set)

    def set_parameter(self, name: str, value: Any) -> None:
        """Set a declared parameter from inside the node (what ``ros2 param get`` and ``dump`` then show).

        Goes through the callbacks of :meth:`on_parameter_change` like any set; the node calls it before
        registering them (to show the value a ``-1`` default resolved to).
        """
        from rclpy.parameter import Parameter

        result = self._node.set_parameters([Parameter(name, value=value)])[0]
        if not result.successful:
            raise NodeArgumentError(f"{self.name}: parameter {name}: {result.reason}")
        self.parameters[name] = value

    # -- lifecycle ------------------------------------------------------------------------------
    def on_transition(self, label: str, handler: Callable[[], str | None]) -> None:
        """Handle the managed-node transition ``label`` (one of :data:`TRANSITIONS`).

        ``handler()`` returns None when the transition may complete, else the
        reason it may not (logged; the transition fails and the state stays).
        A transition without a handler completes.  Called by :meth:`trigger`
        or by a client of ``~/change_state`` (in the thread calling :meth:`serve`).
        """
        if label not in TRANSITIONS:
            raise ValueError(f"transition {label!r}: one of {', '.join(TRANSITIONS)}")
        self._handlers[label] = handler

    def _transition(self, label: str) -> bool:
        handler = self._handlers.get(label)
        try:
            why = handler() if handler is not None else None
        except Exception as exc:  # noqa: BLE001 - refused, not an error state the node does not track
            why = f"{type(exc).__name__}: {exc}"
        if why is not None:
            if not self._internal:  # a client's request: the node says why (its own start reports the error)
                self.log("warning", f"{label} refused: {why}")
            if label == "shutdown":  # ROS 2's lifecycle: a shutdown ends in finalized whatever its callback says
                self.lifecycle_state = "finalized"
            return False
        self.lifecycle_state = _AFTER[label]
        return True

    def trigger(self, label: str) -> bool:
        """Carry out the transition ``label`` from inside the node (its handler decides); True when done."""
        if not self.managed:
            return True
        from rclpy.lifecycle import TransitionCallbackReturn

        self._internal = True
        try:
            got = self._node.trigger_shutdown() if label == "shutdown" else getattr(self._node, f"trigger_{label}")()
        except Exception:  # noqa: BLE001 - not a transition of the current state
            return False
        finally:
            self._internal = False
        return got == TransitionCallbackReturn.SUCCESS

    # -- services ---------------------------------------------------------------------------------
    def request_service(self, name: str, handler: Callable[[dict[str, Any]], tuple[bool, str]]) -> None:
        """A service ``name`` that answers a request with accepted or refused, and why.

        Its type is the stock ``rcl_interfaces/srv/SetParameters``: the request's
        parameters are the named arguments (``handler`` gets them as a dict,
        name -> value), the answer is one ``SetParametersResult`` (``successful``,
        ``reason``).  ``handler(arguments)`` returns ``(accepted, reason)``; it
        runs in the thread calling :meth:`serve`.
        """
        from rcl_interfaces.msg import SetParametersResult
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import parameter_value_to_python

        def on_request(request: Any, response: Any) -> Any:
            args = {p.name: parameter_value_to_python(p.value) for p in request.parameters}
            ok, why = handler(args)
            response.results = [SetParametersResult(successful=ok, reason=why)]
            return response

        self._node.create_service(SetParameters, name, on_request)

    # -- topics ---------------------------------------------------------------------------------
    def publisher(self, topic: TopicSpec) -> Publisher:
        """A publisher for a topic of the contract, with its QoS."""
        return Publisher(self._node.create_publisher(_ros_class(topic.ros_type), topic.name, qos_profile(topic.qos)),
                         topic.name)

    def subscription(self, topic: TopicSpec, depth: int | None = None) -> Subscription:
        """A subscription to a topic of the contract (its QoS; ``depth``: reader history, samples)."""
        cls = _ros_class(topic.ros_type)
        sub = self._node.create_subscription(cls, topic.name, _noop, qos_profile(topic.qos, depth), raw=True)
        return Subscription(sub, cls)

    def wait(self, subscriptions: Sequence[Subscription], timeout_ns: int) -> None:
        """Block until one of ``subscriptions`` has data, :meth:`wake` is called, or ``timeout_ns`` passes."""
        ws = self._wait_set
        if ws is None or ws[1] != len(subscriptions):
            ws = self._wait_set = (rclpy_internals.wait_set(len(subscriptions), self._context), len(subscriptions))
        rclpy_internals.wait(ws[0], [s._sub for s in subscriptions], self._guard, timeout_ns)

    def wake(self) -> None:
        """Make a :meth:`wait` in progress (or the next one) return at once."""
        if self._guard is not None:
            self._guard.trigger()

    def serve(self) -> int:
        """Answer the pending service requests (parameter and lifecycle services, ...); return how many.

        A request whose callback raises (a transition the state machine does not have) gets the
        default response (``success`` false) and a warning in the log: a client cannot stop the loop.
        """
        n = 0
        for srv in self._node.services:
            while True:
                request, header = rclpy_internals.take_request(srv)
                if header is None:
                    break
                response = srv.srv_type.Response()
                try:
                    response = srv.callback(request, response)
                except Exception as exc:  # noqa: BLE001 - e.g. a transition the state machine does not have
                    self.log("warning", f"{srv.srv_name}: request refused ({_rcl_message(exc)})")
                srv.send_response(response, header)
                n += 1
        return n

    def close(self) -> None:
        """Destroy the node, then shut its context down (idempotent)."""
        node, self._node = self._node, None
        name = getattr(self, "name", "")
        if name and _LOGGERS.get(name) is getattr(self, "log", None):
            _LOGGERS.pop(name, None)
        if node is not None:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001 - best effort on the way out
                pass
        self._guard = None
        self._wait_set = None
        ctx = getattr(self, "_context", None)
        if ctx is not None and ctx.ok():
            ctx.try_shutdown()


def _noop_gc() -> None:
    return None


_MANAGED: Any = None


def _managed_class() -> Any:
    """``rclpy.lifecycle.LifecycleNode`` whose transition callbacks call the :class:`Node`'s handlers."""
    global _MANAGED
    if _MANAGED is None:
        from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

        def callback(label: str) -> Callable[[Any, Any], Any]:
            def on(self: Any, _state: Any) -> Any:
                handler = getattr(self, "pneu_transition", None)
                ok = True if handler is None else handler(label)
                return TransitionCallbackReturn.SUCCESS if ok else TransitionCallbackReturn.FAILURE
            return on

        _MANAGED = type("ManagedNode", (LifecycleNode,), {f"on_{t}": callback(t) for t in TRANSITIONS})
    return _MANAGED


def _type_word(default: Any) -> str:
    return {bool: "a bool", int: "an integer", float: "a double", str: "a string"}[type(default)]


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]


def _rcl_message(exc: BaseException) -> str:
    """An rcl error without its source locations (``..., at /project/src/...``)."""
    text = _first_line(exc).removeprefix("failed to initialize rcl: ")
    return text.split(", at /")[0]


class _quiet_stderr:
    """Send file descriptor 2 to /dev/null for the duration (C libraries' log lines)."""

    def __enter__(self) -> None:
        sys.stderr.flush()
        self._saved = os.dup(2)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        os.close(null)

    def __exit__(self, *exc: object) -> None:
        os.dup2(self._saved, 2)
        os.close(self._saved)


def create_node(name: str, argv: Sequence[str] = (), params: Sequence[ParamSpec] = (),
                managed: bool = False) -> Node:
    """A ROS 2 node named ``name`` with its parameters declared (``managed``: a lifecycle node); see :class:`Node`."""
    return Node(name, argv, params, managed)


class NodeManager:
    """A manager of the graph's nodes through the standard ROS 2 services: not real time, an rclpy executor.

    What a stock lifecycle client does (``lifecycle_msgs/srv/GetState``, ``ChangeState`` by the transition's
    label, ``rcl_interfaces/srv/SetParameters``), and the nodes' request services
    (:meth:`Node.request_service`).  Each call waits for the service (discovery included) and its answer at
    most ``timeout_s``; None means no answer.  The node names are absolute or relative to the root
    (``pneu_slave`` -> ``/pneu_slave/get_state``).
    """

    def __init__(self, name: str = "pneu_manager") -> None:
        rclpy = _require_rclpy()
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self._context = rclpy.Context()
        try:
            rclpy.init(args=[name], context=self._context, signal_handler_options=SignalHandlerOptions.NO)
            from rclpy.parameter import Parameter

            # a client only: no parameter or type-description services of its own (what an SROS2 enclave that
            # may only request allows)
            self._node = rclpy.create_node(name, context=self._context, start_parameter_services=False,
                                           parameter_overrides=[Parameter("start_type_description_service",
                                                                          value=False)])
        except Exception as exc:  # a bad domain id, the RMW refusing
            raise MiddlewareError(f"cannot create node {name}: {_rcl_message(exc)}") from None
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._clients: dict[str, Any] = {}

    def _call(self, srv_type: Any, service: str, request: Any, timeout_s: float) -> Any:
        cli = self._clients.get(service)
        if cli is None:
            cli = self._clients[service] = self._node.create_client(srv_type, service)
        end = time.monotonic() + timeout_s
        while not cli.service_is_ready():
            if time.monotonic() > end:
                return None
            self._executor.spin_once(timeout_sec=0.02)
        fut = cli.call_async(request)
        self._executor.spin_until_future_complete(fut, timeout_sec=max(0.0, end - time.monotonic()))
        if not fut.done():
            cli.remove_pending_request(fut)
            return None
        return fut.result()

    @staticmethod
    def _path(node: str, service: str) -> str:
        return f"/{node.lstrip('/')}/{service}"

    def state(self, node: str, timeout_s: float = 2.0) -> str | None:
        """The node's lifecycle state label (``unconfigured``, ``inactive``, ``active``, ...), or None."""
        from lifecycle_msgs.srv import GetState

        got = self._call(GetState, self._path(node, "get_state"), GetState.Request(), timeout_s)
        return None if got is None else got.current_state.label

    def change(self, node: str, label: str, timeout_s: float = 5.0) -> bool | None:
        """Ask the node for the transition ``label`` (``activate``, ``deactivate``, ``shutdown``, ...): True when
        it completed, False when refused, None without an answer."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        got = self._call(ChangeState, self._path(node, "change_state"),
                         ChangeState.Request(transition=Transition(label=label)), timeout_s)
        return None if got is None else bool(got.success)

    def set_parameters(self, node: str, values: dict[str, Any], timeout_s: float = 5.0
                       ) -> list[tuple[bool, str]] | None:
        """Set the node's parameters (``ros2 param set``): ``(successful, reason)`` per value, or None."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        request = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg()
                                                    for k, v in values.items()])
        got = self._call(SetParameters, self._path(node, "set_parameters"), request, timeout_s)
        return None if got is None else [(r.successful, r.reason) for r in got.results]

    def get_parameters(self, node: str, names: list[str], timeout_s: float = 5.0) -> dict[str, Any] | None:
        """The node's values of ``names`` (``ros2 param get``), or None; a name it does not declare is absent."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python

        got = self._call(GetParameters, self._path(node, "get_parameters"), GetParameters.Request(names=names),
                         timeout_s)
        if got is None:
            return None
        return {n: parameter_value_to_python(v) for n, v in zip(names, got.values) if v.type != 0}

    def request(self, service: str, arguments: dict[str, Any], timeout_s: float = 5.0) -> tuple[bool, str] | None:
        """Call a request service (:meth:`Node.request_service`): ``(accepted, reason)``, or None."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        request = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg()
                                                    for k, v in arguments.items()])
        got = self._call(SetParameters, service, request, timeout_s)
        return None if got is None or not got.results else (got.results[0].successful, got.results[0].reason)

    def close(self) -> None:
        """Destroy the node and shut its context down (idempotent)."""
        node, self._node = self._node, None
        if node is not None:
            self._executor.remove_node(node)
            node.destroy_node()
        if self._context.ok():
            self._context.try_shutdown()
