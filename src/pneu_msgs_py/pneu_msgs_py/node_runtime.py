"""Plumbing shared by the node processes (no physics, no middleware choice).

* :func:`parse_ros_args`: the ROS 2 command-line conventions a launch file or
  ``ros2 run`` passes (``--ros-args -r __node:=NAME -p key:=value --params-file FILE``),
  so the nodes take the same arguments with or without ROS.
* :class:`Parameters`: typed access with errors naming the parameter.
* :class:`StartGate`: how a node begins its run: ``auto`` (when its peers are
  matched) or ``stdin`` (print ``READY``, wait for ``START <t0_ns>``: the
  orchestrator's protocol, which starts every node on the same instant).
* :class:`LoopClock`: absolute-deadline periodic scheduling and its timing
  statistics.
* :func:`status_message`: a ``/…/status`` DiagnosticArray.
"""
from __future__ import annotations

import json
import math
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import yaml

from . import cdr
from .msg import DiagnosticArray, DiagnosticStatus, Header, KeyValue, Time


SWITCH_INTERVAL_S = 0.0002
"""GIL switch interval of the node processes (CPython's default, 5 ms, would let a
middleware callback thread hold up the control loop for several periods)."""


def set_realtime(priority: int, node: str) -> bool:
    """Run the calling thread (and the threads it creates afterwards) under SCHED_FIFO.

    ``priority`` 0 selects the normal scheduler (and leaves SCHED_FIFO if the thread was in it).  Needs CAP_SYS_NICE (root, or
    ``ulimit -r``); without it the node warns and runs normally.  Call it
    before the middleware starts its threads, so that they inherit it.
    """
    import os

    if priority <= 0:
        if os.sched_getscheduler(0) == os.SCHED_FIFO:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError) as exc:
        log(node, f"real-time priority {priority} refused ({exc}); running with the normal scheduler")
        return False
    return True


class NodeArgumentError(ValueError):
    """A node parameter or argument is invalid (exit code 2, one line)."""


def _read_params_file(path: str, node: str) -> dict[str, Any]:
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise NodeArgumentError(f'--params-file {path}: cannot read ({exc.strerror})') from None
    except yaml.YAMLError:
        raise NodeArgumentError(f'--params-file {path}: not valid YAML') from None
    out: dict[str, Any] = {}
    if not isinstance(doc, dict):
        raise NodeArgumentError(f'--params-file {path}: expected NODE: {{ros__parameters: ...}}')
    for key in ('/**', node, '/' + node):
        sec = doc.get(key)
        if isinstance(sec, dict) and isinstance(sec.get('ros__parameters'), dict):
            out.update(_flatten(sec['ros__parameters']))
    return out


def _flatten(d: dict[str, Any], prefix: str = '') -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f'{prefix}{k}'
        if isinstance(v, dict):
            out.update(_flatten(v, key + '.'))
        else:
            out[key] = v
    return out


def parse_ros_args(argv: list[str], default_name: str) -> tuple[str, dict[str, Any], list[str]]:
    """Split ``argv`` into (node name, parameters, other arguments).

    Understands ``--ros-args`` ... ``[--]`` with ``-r __node:=NAME``,
    ``-p NAME:=VALUE`` (VALUE parsed as YAML, as ROS 2 does) and
    ``--params-file FILE``; later settings override earlier ones.
    """
    name = default_name
    files: list[str] = []
    overrides: list[tuple[str, Any]] = []
    rest: list[str] = []
    i = 0
    in_ros = False
    while i < len(argv):
        a = argv[i]
        if a == '--ros-args':
            in_ros = True
        elif a == '--' and in_ros:
            in_ros = False
        elif in_ros and a in ('-p', '--param', '-r', '--remap', '--params-file', '--log-level'):
            if i + 1 >= len(argv):
                raise NodeArgumentError(f'{a} needs a value')
            val = argv[i + 1]
            i += 1
            if a in ('-p', '--param'):
                if ':=' not in val:
                    raise NodeArgumentError(f'-p {val}: expected NAME:=VALUE')
                k, v = val.split(':=', 1)
                try:
                    overrides.append((k, yaml.safe_load(v) if v != '' else ''))
                except yaml.YAMLError:
                    overrides.append((k, v))
            elif a in ('-r', '--remap'):
                if val.startswith('__node:=') or val.startswith('__name:='):
                    name = val.split(':=', 1)[1]
            elif a == '--params-file':
                files.append(val)
        elif in_ros:
            raise NodeArgumentError(f'unknown ROS argument {a!r}')
        else:
            rest.append(a)
        i += 1
    params: dict[str, Any] = {}
    for f in files:
        params.update(_read_params_file(f, name))
    params.update(overrides)
    return name, params, rest


@dataclass
class Parameters:
    """Declared parameters of a node: defaults, then values given on the command line.

    Unknown names are refused (they are typos); every accessor raises
    :class:`NodeArgumentError` naming the parameter.
    """

    node: str
    given: dict[str, Any]
    declared: dict[str, Any] = field(default_factory=dict)

    def declare(self, defaults: dict[str, Any]) -> None:
        self.declared.update(defaults)

    def check_unknown(self, ignore: Iterable[str] = ()) -> None:
        skip = set(ignore)
        for key in self.given:
            if key not in self.declared and key not in skip and key != 'use_sim_time':
                raise NodeArgumentError(f'{self.node}: unknown parameter {key!r}')

    def _get(self, name: str) -> Any:
        if name not in self.declared:
            raise KeyError(name)
        return self.given.get(name, self.declared[name])

    def str(self, name: str, choices: Iterable[str] | None = None) -> str:
        v = self._get(name)
        if not isinstance(v, str):
            raise NodeArgumentError(f'{self.node}: parameter {name}: expected a string, got {v!r}')
        if choices is not None and v not in set(choices):
            raise NodeArgumentError(f'{self.node}: parameter {name}: {v!r} not one of {", ".join(choices)}')
        return v

    def float(self, name: str, lo: float = -math.inf, hi: float = math.inf) -> float:
        v = self._get(name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
            raise NodeArgumentError(f'{self.node}: parameter {name}: expected a number in [{lo}, {hi}], got {v!r}')
        return float(v)

    def int(self, name: str, lo: int = -(2 ** 63), hi: int = 2 ** 63 - 1) -> int:
        v = self._get(name)
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise NodeArgumentError(f'{self.node}: parameter {name}: expected an integer in [{lo}, {hi}], got {v!r}')
        return v


def say(line: str) -> None:
    """A protocol line on stdout (``READY``, ``DONE {...}``), flushed."""
    sys.stdout.write(line + '\n')
    sys.stdout.flush()


def log(node: str, text: str) -> None:
    """A human-readable line on stderr."""
    sys.stderr.write(f'[{node}] {text}\n')
    sys.stderr.flush()


class StartGate:
    """Decides when a node's run starts.

    Parameters
    ----------
    mode : str
        ``auto``: start as soon as ``ready()`` is true (peers matched), or
        after ``timeout_s`` anyway; ``stdin``: when ``ready()``, print
        ``READY`` and wait for ``START <t0_ns>`` on stdin.
    ready : callable
        True once the node's peers are matched.
    """

    def __init__(self, mode: str, ready: Callable[[], bool], timeout_s: float = 30.0) -> None:
        if mode not in ('auto', 'stdin'):
            raise NodeArgumentError(f'start mode {mode!r}: choose auto or stdin')
        self.mode = mode
        self._ready = ready
        self._timeout = timeout_s

    def wait(self, stop: threading.Event) -> int | None:
        """Block until the run may start; return its start time (ns) or None if stopped."""
        t_end = time.monotonic() + self._timeout
        while not stop.is_set() and not self._ready():
            if self.mode == 'auto' and time.monotonic() > t_end:
                break
            time.sleep(0.01)
        if stop.is_set():
            return None
        if self.mode == 'auto':
            return time.time_ns()
        say('READY')
        while not stop.is_set():
            line = sys.stdin.readline()
            if not line:
                return None
            parts = line.split()
            if len(parts) == 2 and parts[0] == 'START':
                return int(parts[1])
        return None


class LoopClock:
    """Absolute-deadline periodic loop: tick ``k`` is due at ``t0 + k * period``.

    Records, per tick, how late it woke (ns) and the interval since the
    previous tick, for the status and the benchmarks.
    """

    def __init__(self, t0_ns: int, period_ns: int) -> None:
        self.t0_ns = t0_ns
        self.period_ns = period_ns
        self.k = 0
        self.late_ns: list[int] = []
        self.overruns = 0
        self._last = None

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
        self.late_ns.append(late)
        if late > self.period_ns:
            self.overruns += 1
        self.k += 1
        return now

    def stats_ms(self) -> dict[str, float]:
        if not self.late_ns:
            return {}
        v = sorted(self.late_ns)
        n = len(v)
        return {'late_p50_ms': v[n // 2] / 1e6, 'late_p99_ms': v[min(n - 1, int(0.99 * n))] / 1e6,
                'late_max_ms': v[-1] / 1e6}


class DelayStats:
    """Experienced delays (receive time - stamp) of the samples a node consumed, last ``maxlen``."""

    def __init__(self, maxlen: int = 200_000) -> None:
        import collections

        self._d: collections.deque[int] = collections.deque(maxlen=maxlen)

    def add(self, delay_ns: int) -> None:
        self._d.append(delay_ns)

    def summary_ms(self) -> dict[str, float]:
        if not self._d:
            return {}
        v = sorted(self._d)
        n = len(v)
        return {'delay_p50_ms': v[n // 2] / 1e6, 'delay_p99_ms': v[min(n - 1, int(0.99 * n))] / 1e6,
                'delay_max_ms': v[-1] / 1e6, 'delay_samples': n}


def status_message(stamp_ns: int, name: str, mode: str, values: dict[str, Any], level: int = 0) -> bytes:
    """CDR bytes of a DiagnosticArray with one status whose values include ``mode``."""
    kv = [KeyValue('mode', mode)] + [KeyValue(k, v if isinstance(v, str) else json.dumps(v))
                                     for k, v in values.items()]
    msg = DiagnosticArray(Header(Time.from_ns(stamp_ns), ''),
                          [DiagnosticStatus(level, name, mode, name, kv)])
    return cdr.serialize(msg)


STATUS_EVERY_S = 0.1
"""Period of the nodes' ``/…/status`` messages (10 Hz)."""


def periodic_run(name: str, gate: StartGate, stop: threading.Event, period_ns: int, duration_s: float,
                 tick: Callable[[int, int], None], status: Callable[[int, LoopClock, str], None],
                 report: Callable[[], dict[str, Any]], mode: Callable[[], str] | None = None) -> int:
    """The control loop of a side node.

    Waits for the start, then calls ``tick(k, wake_time_ns)`` every period
    (``duration_s`` 0: until ``stop``), ``status(now, clock, mode)`` at 10 Hz,
    at once after a tick that changed ``mode()`` (default: always
    ``running``), and once more with mode ``stopped``; then prints
    ``DONE {...}`` with the loop's timing and ``report()``.  Returns the exit code.
    """
    t0 = gate.wait(stop)
    if t0 is None:
        return 0
    clock = LoopClock(t0, period_ns)
    steps = int(round(duration_s * 1e9 / period_ns)) if duration_s > 0 else None
    status_every = max(1, int(round(STATUS_EVERY_S * 1e9 / period_ns)))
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
        k += 1
    status(time.time_ns(), clock, 'stopped')
    say('DONE ' + json.dumps({'node': name, 'cycles': k, 'overruns': clock.overruns, **clock.stats_ms(),
                              **report()}))
    return 0


def node_main(factory: Callable[[list[str]], Any], label: str, argv: list[str] | None,
              errors: tuple[type[BaseException], ...] = ()) -> None:
    """Entry point shared by the node processes.

    Builds the node from ``argv`` (a bad parameter: one line on stderr, exit
    code 2), stops it on SIGINT/SIGTERM, runs it, closes its middleware
    entities, exits with its code.
    """
    import signal

    from .middleware import MiddlewareError

    argv = sys.argv[1:] if argv is None else argv
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    try:
        node = factory(argv)
    except (NodeArgumentError, MiddlewareError, *errors) as exc:
        print(f'error: {label}: {exc}', file=sys.stderr)
        sys.exit(2)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: node.stop.set())
    try:
        code = node.run()
    finally:
        node.node.close()
    sys.exit(code)
