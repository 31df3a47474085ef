"""Plumbing shared by the node processes (no physics; the ROS 2 part is :mod:`.middleware`).

* :class:`Parameters`: typed access to the values rclpy declared, with errors
  naming the parameter.
* :func:`set_priorities`: SCHED_FIFO for the loop thread and, one level
  above it, the middleware's threads (they stamp arrivals).
* :class:`StartGate`: how a node begins its run: ``auto`` (when its peers are
  matched) or ``stdin`` (print ``READY``, wait for ``START <t0_ns>``: the
  orchestrator's protocol, which starts every node on the same instant).
* :class:`LoopClock`: absolute-deadline periodic scheduling and its timing
  statistics.
* :func:`status_message`, :func:`diagnostic_level`: a ``/…/status`` DiagnosticArray, its level by mode;
  :class:`DiagnosticsOut`: the same statuses on ``/diagnostics``.
* :class:`NodeProcess`: a node process as a managed (lifecycle) node.
* :func:`periodic_run`, :func:`node_main`: the loop and the entry point of a node (``--help`` from its
  parameters' descriptors).
"""
from __future__ import annotations

import builtins
import gc
import json
import math
import os
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from . import cdr
from . import topics as T
from .middleware import MiddlewareError, Node, NodeArgumentError, create_node, node_logger
from .msg import DiagnosticArray, DiagnosticStatus, Header, KeyValue, Time
from .parameters import START_AT_PARAMETER, START_MODES, START_PARAMETER, ParamSpec

__all__ = ["DelayStats", "DiagnosticsOut", "LatencyTrace", "LoopClock", "MiddlewareError", "NodeArgumentError",
           "NodeProcess", "Parameters", "START_AT_PARAMETER", "START_MODES", "START_PARAMETER", "Samples",
           "StartGate", "StdinCommands", "diagnostic_level", "help_text", "log", "node_main", "periodic_run", "say",
           "set_priorities", "status_message"]

SWITCH_INTERVAL_S = 0.0002
"""GIL switch interval of the node processes.  Each node runs one Python thread
(its loop); the interval bounds how long a helper thread (the stdin reader)
can hold the loop up."""

SERVE_EVERY_S = 0.1
"""The nodes answer service requests (parameter services) at this period, s."""


def _set_fifo(tid: int, priority: int) -> None:
    if priority <= 0:
        if os.sched_getscheduler(tid) == os.SCHED_FIFO:
            os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
        return
    os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))


def set_priorities(loop_priority: int, node: str, middleware_priority: int | None = None) -> bool:
    """SCHED_FIFO for the calling (loop) thread and for every other thread of the process.

    The other threads are the middleware's (Fast DDS receive, event and
    discovery threads, created with the node): they get ``middleware_priority``
    (default ``loop_priority + 1``), so that an arrival is stamped when it
    happens, not when the loop yields.  ``loop_priority`` 0 selects the normal
    scheduler for all of them.  Needs CAP_SYS_NICE (root, or ``ulimit -r``);
    without it the node says so once and runs normally.  Returns whether the
    real-time policy was applied.
    """
    mw = (loop_priority + 1 if loop_priority > 0 else 0) if middleware_priority is None else middleware_priority
    me = threading.get_native_id()
    try:
        tids = [int(t) for t in os.listdir(f"/proc/{os.getpid()}/task")]
    except OSError:
        tids = [me]
    try:
        for tid in tids:
            _set_fifo(tid, loop_priority if tid == me else mw)
    except (PermissionError, OSError) as exc:
        log(node, f"real-time priority {loop_priority} refused ({exc}); running with the normal scheduler")
        for tid in tids:
            try:
                _set_fifo(tid, 0)
            except OSError:
                pass
        return False
    return loop_priority > 0


@dataclass
class Parameters:
    """Typed access to a node's declared parameter values.

    rclpy has already checked each value's type and range against its
    descriptor (:class:`pneu_msgs_py.parameters.ParamSpec`); these accessors
    check again, with a message naming the node and the parameter, and add
    what a descriptor cannot say (finite numbers, a list of choices).  The
    range and the choices are the spec's (``specs``, by name): they live
    only there; a read gives choices only where they are not static (a gain
    set of the loaded model).
    """

    node: str
    values: dict[str, Any]
    specs: dict[str, Any] = field(default_factory=dict)

    def _get(self, name: str) -> Any:
        if name not in self.values:
            raise KeyError(name)
        return self.values[name]

    def _range(self, name: str, lo, hi, default_lo, default_hi):
        spec = self.specs.get(name)
        if lo is None:
            lo = spec.low if spec is not None and spec.low is not None else default_lo
        if hi is None:
            hi = spec.high if spec is not None and spec.high is not None else default_hi
        return lo, hi

    def str(self, name: str, choices: Iterable[str] | None = None) -> str:
        if choices is None and self.specs.get(name) is not None and self.specs[name].choices:
            choices = self.specs[name].choices
        v = self._get(name)
        if not isinstance(v, str):
            raise NodeArgumentError(f'{self.node}: parameter {name}: expected a string, got {v!r}')
        if choices is not None:
            options = list(choices)
            if v not in options:
                raise NodeArgumentError(f'{self.node}: parameter {name}: {v!r} not one of {", ".join(options)}')
        return v

    def float(self, name: builtins.str, lo: builtins.float | None = None,
              hi: builtins.float | None = None) -> builtins.float:
        lo, hi = self._range(name, lo, hi, -math.inf, math.inf)
        v = self._get(name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
            raise NodeArgumentError(f'{self.node}: parameter {name}: expected a number in [{lo}, {hi}], got {v!r}')
        return float(v)

    def int(self, name: builtins.str, lo: builtins.int | None = None,
            hi: builtins.int | None = None) -> builtins.int:
        lo, hi = self._range(name, lo, hi, -(2 ** 63), 2 ** 63 - 1)
        v = self._get(name)
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise NodeArgumentError(f'{self.node}: parameter {name}: expected an integer in [{lo}, {hi}], got {v!r}')
        return v


class NodeProcess:
    """A node process: a managed (lifecycle) ROS 2 node, configured from its parameters.

    Parameters
    ----------
    name : str
        The node's name (``-r __node:=...`` may rename it: :attr:`name` is the one it got).
    argv : list of str
        The process's arguments (``--ros-args ...``).
    specs : sequence of ParamSpec
        The parameters it declares.

    The parameters are declared at construction; the ``configure``
    transition reads them and builds what the process runs (:meth:`_setup`:
    the model, the driver, the topics), and the constructor carries it out:
    a bad parameter (:class:`NodeArgumentError`) leaves it ``unconfigured``
    and is raised again, with the node closed, so that :func:`node_main`
    reports it with nothing left open.  ``activate`` comes with the run's
    start (:meth:`started`); a lifecycle client may then ``deactivate`` it
    (:meth:`_deactivate`: a side goes to safe hold), ``activate`` it again
    (:meth:`_activate`) or ``shutdown`` it (the run ends).  ``cleanup`` is
    refused during a run: the loop owns the driver until it ends.  The
    transitions run in the loop thread (:meth:`Node.serve`), between periods.
    """

    hardware_id = ""
    """What the node's statuses name as their ``hardware_id`` (a side: its driver); default: the node's name."""

    def __init__(self, name: str, argv: list[str], specs: tuple[ParamSpec, ...]) -> None:
        self.stop = threading.Event()
        self.node: Node = create_node(name, argv, specs, managed=True)
        self.name: str = self.node.name
        self.diagnostics = DiagnosticsOut(self.node)
        self._running = False
        self._error: BaseException | None = None
        node = self.node
        node.on_transition("configure", self._configure)
        node.on_transition("activate", lambda: self._arm() if not self._running else self._activate())
        node.on_transition("deactivate", lambda: None if not self._running else self._deactivate())
        node.on_transition("cleanup", lambda: "this node releases its driver and topics at shutdown, not before")
        node.on_transition("shutdown", self._shutdown)
        try:
            if not node.trigger("configure"):
                raise self._error or MiddlewareError(f"{self.name}: configure failed")
        except BaseException:
            node.close()
            raise
        node.on_parameter_change(self._on_parameter)

    def _configure(self) -> str | None:
        try:
            self._declare_late(Parameters(self.node.name, self.node.parameters, self.node.specs))
            self.node.check_unknown()  # a misspelled parameter stops the node before it opens anything
            self._setup(Parameters(self.node.name, self.node.parameters, self.node.specs))
        except Exception as exc:  # noqa: BLE001 - kept, and raised again by the constructor
            self._error = exc
            return str(exc)
        return None

    def _declare_late(self, p: Parameters) -> None:
        """Declare the parameters whose defaults depend on the others (a side's safety limits: its model's)."""

    def _setup(self, p: Parameters) -> None:
        """Read the parameters and build what the process runs."""
        raise NotImplementedError

    def started(self) -> None:
        """The run starts: the node becomes ``active`` (with ``start:=lifecycle`` a client activated it)."""
        if self.node.lifecycle_state != "active":
            self.node.trigger("activate")
        self._running = True

    def ready(self) -> bool:
        """The node's peers are matched (``start:=lifecycle`` refuses ``activate`` until then)."""
        return True

    def lifecycle_start(self) -> tuple[str, int]:
        """The node's lifecycle state and its ``start_at_ns`` (for :class:`StartGate`)."""
        return self.node.lifecycle_state, int(self.node.parameters.get("start_at_ns", 0))

    def _arm(self) -> str | None:
        if getattr(self, "start_mode", "") == "lifecycle" and not self.ready():
            return "its peers are not matched yet"
        return None

    def _on_parameter(self, name: str, value: Any) -> str | None:
        if name == "start_at_ns":
            if self._running:
                return "the run has started"
            now = time.time_ns()
            if value > 0 and not now - START_LATE_NS <= value <= now + int(START_AHEAD_MAX_S * 1e9):
                return (f"{value} is not a wall-clock time (ns) within [now - {START_LATE_NS / 1e9:g} s, "
                        f"now + {START_AHEAD_MAX_S:g} s]")
            return None
        return self._set_live(name, value)

    def _set_live(self, name: str, value: Any) -> str | None:
        """A live parameter set while running (``ros2 param set``): None when applied, else why not."""
        return "read-only while running"

    def _activate(self) -> str | None:
        """``activate`` during the run (after a ``deactivate``): None, or why not."""
        return None

    def _deactivate(self) -> str | None:
        """``deactivate`` during the run: None when done, else why not."""
        return "this node has no inactive state during a run (shutdown ends it)"

    def _shutdown(self) -> str | None:
        self.stop.set()
        self.node.wake()
        return None

    def publish_status(self, publisher: Any, stamp_ns: int, mode: str, values: dict[str, Any],
                       reason: str = "", level: int | None = None) -> None:
        """The node's status: on its own topic (``publisher``) always, on ``/diagnostics`` at 1 Hz and on a
        change of level.  ``level`` defaults to :func:`diagnostic_level` of ``mode``; ``reason`` goes into
        the message (``mode (reason)``)."""
        lvl = diagnostic_level(mode) if level is None else level
        data = status_message(stamp_ns, self.name, mode, values, level=lvl, hardware_id=self.hardware_id or self.name,
                              message=f"{mode} ({reason})" if reason else mode)
        publisher.publish(data)
        self.diagnostics.offer(stamp_ns, lvl, data)


def say(line: str) -> None:
    """A protocol line on stdout (``READY``, ``DONE {...}``), flushed."""
    sys.stdout.write(line + '\n')
    sys.stdout.flush()


def log(node: str, text: str, level: str = "info") -> None:
    """A human-readable line: through the node's rclpy logger (stderr and ``/rosout``, filtered by
    ``--log-level``) while it is open, else on stderr.  ``level``: debug, info, warning, error."""
    write = node_logger(node)
    if write is not None:
        write(level, text)
        return
    sys.stderr.write(f'[{node}] {text}\n')
    sys.stderr.flush()


class StdinCommands:
    """The orchestrator's line protocol on a node's stdin, read by one thread.

    ``START <t0_ns>`` (the run's start instant), ``STOP`` (finish: the channel
    and the recorder end their run; master and slave, which end on their own
    after ``duration_s``, close their middleware only then, so that no sample
    still in flight meets a reader being torn down), ``ENABLE`` (the slave:
    leave safe hold) and any other word registered with :meth:`on`.  End of
    input counts as ``STOP``.
    """

    def __init__(self) -> None:
        self.start_ns: int | None = None
        self.started = threading.Event()
        self.stopped = threading.Event()
        self._handlers: dict[str, Callable[[list[str]], None]] = {}
        self._on_stop: list[Callable[[], None]] = []
        self._thread: threading.Thread | None = None

    def on(self, word: str, handler: Callable[[list[str]], None]) -> None:
        """Call ``handler(arguments)`` for each line whose first word is ``word``."""
        self._handlers[word] = handler

    def on_stop(self, callback: Callable[[], None]) -> None:
        """Also call ``callback()`` when ``STOP`` (or the end of input) arrives."""
        self._on_stop.append(callback)

    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._read, name='stdin', daemon=True)
            self._thread.start()

    def _read(self) -> None:
        for line in sys.stdin:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == 'START' and len(parts) == 2 and not self.started.is_set():
                try:
                    self.start_ns = int(parts[1])
                except ValueError:
                    continue
                self.started.set()
            elif parts[0] == 'STOP':
                break
            elif parts[0] in self._handlers:
                self._handlers[parts[0]](parts[1:])
        self.stopped.set()
        for cb in self._on_stop:
            cb()


START_LATE_NS = 100_000_000
"""A ``start_at_ns`` more than this in the past is not a start time (an old parameter file's): the run starts
at once, with a warning (a loop started in the past would run its missed periods back to back)."""
START_PREPARE_NS = 300_000_000
"""A lifecycle start this close (ns) is returned to the loop at once: what it does before its first period
(a garbage collection, ``gc.freeze``) must not make it late; farther ahead, the node answers services until
then."""
START_AHEAD_MAX_S = 600.0
"""The farthest ahead a ``start_at_ns`` may be set, s."""


class StartGate:
    """Decides when a node's run starts.

    Parameters
    ----------
    mode : str
        ``auto``: start as soon as ``ready()`` is true (peers matched), or
        after ``timeout_s`` anyway (with a warning); ``stdin``: when ``ready()``, print
        ``READY`` and wait for ``START <t0_ns>`` on stdin (:class:`StdinCommands`);
        ``lifecycle``: when a lifecycle client has activated the node (which it
        refuses until ``ready()``) and its ``start_at_ns`` parameter is not -1:
        at that wall-clock time, or at once for 0 (``lifecycle()`` gives the
        state and that value).  A coordinator arms every node with -1, activates
        them, then sets one start time on all.
    ready : callable
        True once the node's peers are matched.
    serve : callable, optional
        Called while waiting (every 10 ms), so the node answers its services
        before the run too.
    """

    def __init__(self, mode: str, ready: Callable[[], bool], timeout_s: float = 30.0,
                 serve: Callable[[], Any] | None = None, node: str = '', on_start: Callable[[], Any] | None = None,
                 lifecycle: Callable[[], tuple[str, int]] | None = None) -> None:
        if mode not in START_MODES:
            raise NodeArgumentError(f'start mode {mode!r}: choose {", ".join(START_MODES)}')
        if mode == 'lifecycle' and lifecycle is None:
            raise ValueError('the lifecycle start needs the node\'s state and start time')
        self.mode = mode
        self._node = node
        self._on_start = on_start or (lambda: None)
        self._lifecycle = lifecycle or (lambda: ('active', 0))
        self._ready = ready
        self._timeout = timeout_s
        self._serve = serve or (lambda: None)
        self.commands = StdinCommands()

    def wait(self, stop: threading.Event) -> int | None:
        """Block until the run may start; return its start time (ns) or None if stopped."""
        if self.mode == 'lifecycle':
            while not stop.is_set():
                state, start_at_ns = self._lifecycle()
                now = time.time_ns()
                if state == 'active' and start_at_ns >= 0:  # activated, and a start time given (0: now)
                    if 0 < start_at_ns < now - START_LATE_NS:  # from an old parameter file: not a start time
                        log(self._node, f'start_at_ns {start_at_ns} is {(now - start_at_ns) / 1e9:.1f} s in the '
                                        'past: starting now', 'warning')
                        start_at_ns = 0
                    if start_at_ns - now > START_PREPARE_NS:  # not yet: keep answering services until close
                        self._serve()
                        time.sleep(0.01)
                        continue
                    self._on_start()
                    return start_at_ns or now
                self._serve()
                time.sleep(0.01)
            return None
        t_end = time.monotonic() + self._timeout
        if self.mode == 'auto' and not self._ready():
            log(self._node, f'waiting for its peers (start:=auto: at most {self._timeout:g} s)')
        while not stop.is_set() and not self._ready():
            if self.mode == 'auto' and time.monotonic() > t_end:
                break
            self._serve()
            time.sleep(0.01)
        if stop.is_set():
            return None
        if self.mode == 'auto':
            if not self._ready():
                log(self._node, f'peers not matched after {self._timeout:g} s: starting without them', 'warning')
            self._on_start()
            return time.time_ns()
        say('READY')
        cmd = self.commands
        cmd.start()
        while not stop.is_set() and not cmd.started.wait(0.01):
            if cmd.stopped.is_set():
                return None
            self._serve()
        if not cmd.started.is_set() or stop.is_set():
            return None
        self._on_start()
        return cmd.start_ns

    def linger(self, stop: threading.Event, serve: Callable[[], Any] | None = None,
               timeout_s: float = 30.0) -> None:
        """After the run (``stdin``: until ``STOP``; ``lifecycle``: until the ``shutdown`` transition): keep the
        middleware up, answering services, at most ``timeout_s``."""
        if self.mode == 'auto':
            return
        end = time.monotonic() + timeout_s
        stopped = self.commands.stopped if self.mode == 'stdin' else stop
        while not stopped.wait(0.02) and not stop.is_set() and time.monotonic() < end:
            if serve is not None:
                serve()


class Samples:
    """The distribution of a stream of durations (ns), cheap enough for a real-time loop.

    :meth:`add` is O(1): the whole run is kept as counts per microsecond (a
    dict), the last ``window`` values exactly.  :meth:`summary_ms` gives the
    whole run's p50/p99 (to the microsecond) and its exact max;
    :meth:`recent_ms` the last ``window`` values' (what a 10 Hz status shows).
    Nothing here ever sorts more than ``window`` values or the distinct
    microsecond bins, however long the run.
    """

    def __init__(self, window: int = 500) -> None:
        import collections

        self._counts: dict[int, int] = {}
        self._recent: collections.deque[int] = collections.deque(maxlen=window)
        self.n = 0
        self.sum_ns = 0
        self.max_ns: int | None = None

    def add(self, value_ns: int) -> None:
        us = value_ns // 1000
        c = self._counts
        c[us] = c.get(us, 0) + 1
        self._recent.append(value_ns)
        self.n += 1
        self.sum_ns += value_ns
        if self.max_ns is None or value_ns > self.max_ns:
            self.max_ns = value_ns

    def mean_ms(self) -> float | None:
        """Exact mean of the whole run, ms, or None when empty."""
        return self.sum_ns / self.n / 1e6 if self.n else None

    def __len__(self) -> int:
        return self.n

    def summary_ms(self) -> tuple[float, float, float] | None:
        """(p50, p99, max) of the whole run, ms (p50/p99 to the microsecond), or None when empty."""
        n = self.n
        if not n:
            return None
        want = (n // 2, min(n - 1, int(0.99 * n)))
        out, seen, i = [], 0, 0
        for us in sorted(self._counts):
            seen += self._counts[us]
            while i < 2 and seen > want[i]:
                out.append(us / 1e3)
                i += 1
            if i == 2:
                break
        assert self.max_ns is not None  # n > 0 samples: a largest one
        return out[0], out[1], self.max_ns / 1e6

    def recent_ms(self) -> tuple[float, float, float] | None:
        """(p50, p99, max) of the last ``window`` values, ms, or None when empty."""
        v = sorted(self._recent)
        n = len(v)
        if not n:
            return None
        return v[n // 2] / 1e6, v[min(n - 1, int(0.99 * n))] / 1e6, v[-1] / 1e6


class LoopClock:
    """Absolute-deadline periodic loop: tick ``k`` is due at ``t0 + k * period``.

    Records how late each tick woke (ns, :class:`Samples`) and how many woke
    more than a period late (overruns), for the status and the benchmarks.
    """

    def __init__(self, t0_ns: int, period_ns: int) -> None:
        self.t0_ns = t0_ns
        self.period_ns = period_ns
        self.k = 0
        self.late = Samples()
        self.overruns = 0

    def wait_next(self, stop: threading.Event) -> int | None:
        """Sleep until the next tick is due; return the wake time (ns) or None if stopped."""
        due = self.t0_ns + self.k * self.period_ns
        while True:
            now = time.time_ns()
            remaining = due - now
            if remaining <= 0 or stop.is_set():
                break
            time.sleep(remaining / 1e9)
        if stop.is_set():
            return None
        now = time.time_ns()
        late = now - due
        self.late.add(late)
        if late > self.period_ns:
            self.overruns += 1
        self.k += 1
        return now

    def stats_ms(self, recent: bool = False) -> dict[str, float]:
        """Wake-up lateness p50/p99/max, ms: the whole run, or (``recent``) the last second."""
        got = self.late.recent_ms() if recent else self.late.summary_ms()
        if got is None:
            return {}
        return {'late_p50_ms': got[0], 'late_p99_ms': got[1], 'late_max_ms': got[2]}


class DelayStats:
    """Experienced delays (the middleware's reception time - stamp) of the samples a node consumed.

    The whole run's figures (:meth:`summary_ms`): ``delay_mean_ms`` exact,
    ``delay_p50_ms`` and ``delay_p99_ms`` nearest-rank to the microsecond
    (:class:`Samples`), ``delay_max_ms`` exact, ``delay_samples`` the count.
    A side node puts them in its last status (``stopped``), so the bag
    carries the delay each side experienced, not the recorder's; the
    analysis reads them from there (:mod:`pneu_sim.analysis.bagdata`).
    """

    def __init__(self) -> None:
        self._s = Samples()

    def add(self, delay_ns: int) -> None:
        self._s.add(delay_ns)

    def summary_ms(self, recent: bool = False) -> dict[str, float | None]:
        """The whole run's figures, or (``recent``) those of the last 500 samples (no mean)."""
        got = self._s.recent_ms() if recent else self._s.summary_ms()
        if got is None:
            return {}
        mean: dict[str, float | None] = {} if recent else {'delay_mean_ms': self._s.mean_ms()}
        return {**mean, 'delay_p50_ms': got[0], 'delay_p99_ms': got[1], 'delay_max_ms': got[2],
                'delay_samples': self._s.n}


LATENCY_TRACE_ENV = "PNEU_LATENCY_TRACE"
"""Environment variable naming a directory: the nodes then record per-sample timestamps into it."""


class LatencyTrace:
    """Per-sample timestamps of a node's latency path, for ``bench/bench_latency_path.py``.

    Off unless :data:`LATENCY_TRACE_ENV` names a directory (:meth:`from_env`
    returns None, and the nodes' one ``if trace:`` per sample is all it
    costs).  On, :meth:`mark` appends a row (a label and wall-clock ns values)
    and :meth:`save` writes them, at the end of the run, to
    ``DIR/<node>.json``.
    """

    def __init__(self, path: str) -> None:
        self.path = path
        self.rows: list[tuple[Any, ...]] = []

    @classmethod
    def from_env(cls, node: str) -> LatencyTrace | None:
        directory = os.environ.get(LATENCY_TRACE_ENV, "")
        return cls(os.path.join(directory, f"{node}.json")) if directory else None

    def mark(self, *row: Any) -> None:
        self.rows.append(row)

    def save(self) -> None:
        with open(self.path, "w") as fh:
            json.dump(self.rows, fh)


OK, WARN, ERROR, STALE = 0, 1, 2, 3
"""``diagnostic_msgs/DiagnosticStatus`` levels."""


def diagnostic_level(mode: str, held_by_operator: bool = False) -> int:
    """The diagnostic level of a node's mode.

    OK: ``running``, ``recording``.  WARN: ``remote_lost`` (the master's
    coupling fades: the operator holds a free master), ``resuming`` (the
    ramp back after a hold), ``safe_hold`` by an operator
    (``held_by_operator``: the node was deactivated).  ERROR: ``safe_hold`` on a timeout or a driver fault
    (the slave holds instead of teleoperating).  STALE: ``waiting`` (before
    the run) and ``stopped`` (after it: the figures no longer change).
    """
    if mode in ("running", "recording"):
        return OK
    if mode == "safe_hold":
        return WARN if held_by_operator else ERROR
    if mode in ("waiting", "stopped"):
        return STALE
    return WARN


def status_message(stamp_ns: int, name: str, mode: str, values: dict[str, Any], level: int = 0,
                   hardware_id: str = "", message: str = "") -> bytes:
    """CDR bytes of a DiagnosticArray with one status whose values include ``mode``.

    ``message`` defaults to ``mode``, ``hardware_id`` to ``name``.
    """
    kv = [KeyValue('mode', mode)] + [KeyValue(k, v if isinstance(v, str) else json.dumps(v))
                                     for k, v in values.items()]
    msg = DiagnosticArray(Header(Time.from_ns(stamp_ns), ''),
                          [DiagnosticStatus(level, name, message or mode, hardware_id or name, kv)])
    return cdr.serialize(msg)


class DiagnosticsOut:
    """A node's statuses on ``/diagnostics`` (the ROS-wide aggregate): once a second, and at once when the
    level changes, so that a diagnostics monitor sees every change without the 10 Hz status stream."""

    EVERY_NS = 1_000_000_000

    def __init__(self, node: Node) -> None:
        self.publisher = node.publisher(T.DIAGNOSTICS_TOPIC)
        self._last_ns: int | None = None
        self._level: int | None = None

    def offer(self, stamp_ns: int, level: int, data: bytes) -> None:
        """Publish ``data`` (a status's CDR bytes) when a second has passed or ``level`` changed."""
        if level != self._level or self._last_ns is None or stamp_ns - self._last_ns >= self.EVERY_NS:
            self.publisher.publish(data)
            self._last_ns, self._level = stamp_ns, level


STATUS_EVERY_S = 0.1
"""Period of the nodes' ``/…/status`` messages (10 Hz)."""


def periodic_run(name: str, gate: StartGate, stop: threading.Event, period_ns: int, duration_s: float,
                 tick: Callable[[int, int], None], status: Callable[[int, LoopClock, str], None],
                 report: Callable[[], dict[str, Any]], mode: Callable[[], str] | None = None,
                 serve: Callable[[], Any] | None = None) -> int:
    """The control loop of a side node.

    Waits for the start, then calls ``tick(k, wake_time_ns)`` every period
    (``duration_s`` 0: until ``stop``), ``status(now, clock, mode)`` at 10 Hz,
    at once after a tick that changed ``mode()`` (default: always
    ``running``), and once more with mode ``stopped``; ``serve()`` (the
    node's service requests) every :data:`SERVE_EVERY_S`, after a tick.
    Then prints ``DONE {...}`` with the loop's timing and ``report()``.
    Returns the exit code.

    The objects alive before the loop are frozen out of the garbage
    collector's generations (``gc.freeze``), so that a collection in the loop
    only looks at what the loop made.
    """
    t0 = gate.wait(stop)
    if t0 is None:
        return 0
    clock = LoopClock(t0, period_ns)
    steps = int(round(duration_s * 1e9 / period_ns)) if duration_s > 0 else None
    status_every = max(1, int(round(STATUS_EVERY_S * 1e9 / period_ns)))
    serve_every = max(1, int(round(SERVE_EVERY_S * 1e9 / period_ns)))
    serve = serve or (lambda: None)
    gc.collect()
    gc.freeze()
    k = 0
    last = None
    while steps is None or k <= steps:
        now = clock.wait_next(stop)
        if now is None:
            break
        tick(k, now)
        current = mode() if mode is not None else 'running'
        if current != last:  # a mode change goes out at once, not at the next 10 Hz status
            if k:
                log(name, f'mode {current}')
            last = current
            status(now, clock, current)
        elif k % status_every == 0:
            status(now, clock, current)
        elif k % serve_every == serve_every // 2:
            serve()
        k += 1
    status(time.time_ns(), clock, 'stopped')
    say('DONE ' + json.dumps({'node': name, 'cycles': k, 'overruns': clock.overruns, **clock.stats_ms(),
                              **report()}))
    gate.linger(stop, serve)
    return 0


def param_arg(name: str, value: Any) -> list[str]:
    """``["-p", "name:=value"]`` as rcl parses it (the value is YAML): a string single-quoted, so that one
    that looks like a number or a bool (a session id ``8876331821041531``, a directory ``2026``) stays a
    string; bools as ``true``/``false``; numbers as Python's shortest round-trip form."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, (int, float)):
        text = repr(value)
    else:
        text = "'" + str(value).replace("'", "''") + "'"
    return ["-p", f"{name}:={text}"]


TEARDOWN_TIMEOUT_S = 5.0
"""After its run, a node has this long to destroy its middleware entities and exit (it takes milliseconds).
Beyond it, :mod:`faulthandler` prints every thread's Python stack after a line starting with
:data:`TEARDOWN_TIMEOUT_MARK` and ends the process with exit code 1: a teardown that does not return (seen
once, a master alone in its network namespace, in two full test runs) is then shown where it hung, not
waited for.  The orchestrator and the tests read the mark: the run's results stand, the node is named."""
TEARDOWN_TIMEOUT_MARK = "Timeout ("
"""How :func:`faulthandler.dump_traceback_later`'s report begins (``Timeout (0:00:05)!``)."""


def help_text(label: str, doc: str, specs: Iterable[ParamSpec]) -> str:
    """A node's ``--help``: usage, the first paragraph of its module's docstring, its parameters from their
    descriptors (type, default, range or choices, whether it changes while running)."""
    words = {bool: "bool", int: "integer", float: "double", str: "string"}
    summary = (doc or "").strip().split("\n\n")[0].replace("\n", " ")
    lines = [f"usage: {label} [-h] [--ros-args [-p NAME:=VALUE] [--params-file FILE] [--log-level LEVEL] "
             "[-r __node:=NAME] ...]", "", summary, "",
             "parameters (-p NAME:=VALUE or --params-file FILE; 'live': ros2 param set applies it while running):"]
    for sp in specs:
        extra = []
        if sp.choices:
            extra.append("one of " + ", ".join(sp.choices))
        if sp.low is not None or sp.high is not None:
            extra.append(f"in [{'-inf' if sp.low is None else f'{sp.low:g}'}, "
                         f"{'inf' if sp.high is None else f'{sp.high:g}'}]")
        if not sp.read_only:
            extra.append("live")
        lines.append(f"  {sp.name} ({words[type(sp.default)]}, default {sp.default!r}"
                     + ("; " + "; ".join(extra) if extra else "") + ")")
        lines.append(f"      {sp.description}")
    lines += ["", "A managed (lifecycle) node: ros2 lifecycle get/set work on it; its status is on /diagnostics "
              "too, its log on /rosout."]
    return "\n".join(lines)


def node_main(factory: Callable[[list[str]], Any], label: str, argv: list[str] | None,
              errors: tuple[type[BaseException], ...] = ()) -> None:
    """Entry point shared by the node processes.

    ``-h``/``--help`` (before any ``--ros-args``): :func:`help_text` from
    ``factory.PARAMETERS`` and the docstring of the factory's module, exit 0.
    Otherwise builds the node from ``argv`` (a bad parameter or ROS argument:
    one line on stderr, exit code 2), stops it on SIGINT/SIGTERM (the handler
    sets the node's ``stop`` event and wakes its middleware wait), runs it,
    closes its middleware entities in this thread, exits with its code.
    """
    import faulthandler
    import signal

    argv = sys.argv[1:] if argv is None else argv
    ros = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    if any(a in ("-h", "--help") for a in argv[:ros]):
        doc = getattr(sys.modules.get(getattr(factory, "__module__", ""), None), "__doc__", "") or ""
        print(help_text(label, doc, getattr(factory, "PARAMETERS", ())))
        sys.exit(0)
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    faulthandler.enable()  # a crash in the middleware prints every thread's Python stack
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # on demand: where is it stuck?
    try:
        node = factory(argv)
    except (NodeArgumentError, MiddlewareError) + tuple(errors) as exc:
        print(f'error: {label}: {exc}' if not str(exc).startswith(label) else f'error: {exc}', file=sys.stderr)
        sys.exit(2)

    def on_signal(*_: Any) -> None:
        node.stop.set()
        node.node.wake()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    try:
        code = node.run()
    finally:
        # the run and its report are complete: the middleware's teardown and the interpreter's exit get
        # TEARDOWN_TIMEOUT_S, then every thread's stack is printed and the process ends (code 1)
        faulthandler.dump_traceback_later(TEARDOWN_TIMEOUT_S, exit=True)
        try:
            if node.node.lifecycle_state != "finalized":
                node.node.trigger("shutdown")
        except Exception:  # noqa: BLE001 - the run is over; the teardown goes on
            pass
        node.node.close()
    sys.exit(code)
