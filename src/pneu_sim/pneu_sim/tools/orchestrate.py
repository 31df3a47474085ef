"""Orchestrator: runs a scenario on the node graph, in real time, and records it.

``python -m pneu_sim.orchestrate ENV DELAY [--jitter S] [--loss P] [--gains G] [--arch A]
[--duration S] [--seed N] [--order O] [--outage START:LENGTH] [--enable-at S] [--allow-exit NODE]
[--slave-driver sim|serial:PORT] [--master-driver sim|serial:PORT] [--driver-timeout S]
[--domain-id N] [--out DIR] [--json] [--plot FILE.png]``

Starts the recorder, the channel, the slave and the master as separate OS
processes on one DDS domain (default: a free one, found by probing the
domain's discovery ports on loopback), as managed nodes (``start:=lifecycle``),
and drives them through the standard ROS 2 services, as any lifecycle client
could (:mod:`pneu_sim.tools.coordination`): it waits until every node is
configured (``GetState``), activates each (``ChangeState``; a node refuses
until its peers are matched), gives them one start instant (their
``start_at_ns`` parameter; ``run starts at <t0_ns> ns`` on stderr, also with
``--json``), re-enables the slave at ``--enable-at`` (the ``/slave/enable``
service), shows progress, shuts every node down (``ChangeState``), and prints
the metrics of :mod:`pneu_sim.analysis.metrics` computed from the bag, plus the
bag path (``bags/<env>_<delay>_<UTC time>/`` by default).

No process outlives it: children run in their own process group, are told
to die with it (``PR_SET_PDEATHSIG``), and are stopped (SIGINT, then SIGKILL)
on every way out, Ctrl-C included.  If a node dies or cannot start, the run
stops, the node is named, and the exit code is 1.  Bad arguments or
parameter files stop it before any process starts (exit code 2).

This module is ROS-free: it handles processes, files and the bag; the service calls go through
:class:`pneu_msgs_py.middleware.NodeManager`.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model

import argparse
import ctypes
import dataclasses
import json
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from pneu_msgs_py.node_runtime import TEARDOWN_TIMEOUT_MARK, TEARDOWN_TIMEOUT_S, param_arg
from pneu_sim.analysis import metrics as M
from pneu_sim.base.cli import check_writable, integer_in, number_in, run_command
from pneu_sim.base.errors import PneuError, ScenarioError
from pneu_sim.config.loader import load_model
from pneu_sim.config.scenario import Scenario, add_arguments, default_bag_dir, scenario_from_args
from pneu_sim.drivers.sides import run_record
from pneu_sim.model.params import read_parameter_file
from pneu_sim.tools import coordination as C

READY_TIMEOUT_S = 60.0
DEFAULT_RT_PRIORITY = 20
EXIT_TIMEOUT_S = 10.0
"""A node has this long to exit after its run before it is killed (and named)."""


LIVE_PORT = 8765


def parse_live(text: str) -> tuple[str, int]:
    """``--live`` as (host, port): ``PORT``, ``HOST:PORT`` (host default 127.0.0.1)."""
    host, _, port = text.rpartition(":")
    host = host or "127.0.0.1"
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ScenarioError("--live", f"expected [HOST:]PORT, got {text!r}")
    return host, int(port)


INTERRUPTED = threading.Event()
"""Set by the command's SIGINT/SIGTERM handler: a KeyboardInterrupt raised inside a middleware call (a service
wait of the lifecycle coordination) can be swallowed there, so the run's checks raise it again."""

class RunError(PneuError):
    """A node failed during an orchestrated run (exit code 1)."""


def _domain_in_use(domain: int) -> bool:
    """True if a DDS participant on this host already holds one of the domain's first unicast ports."""
    base = 7400 + 250 * domain
    for port in [base] + [base + 10 + 2 * i for i in range(4)]:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return True
        finally:
            s.close()
    return False


DOMAIN_IDS_ENV = "PNEU_DOMAIN_IDS"
"""Environment variable ``FIRST-LAST``: the domain ids :func:`free_domain` may choose from (default 1-230),
e.g. to keep two users, or two test workers, of one host apart."""


def domain_candidates(environ: dict[str, str] | None = None) -> list[int]:
    """The domain ids a free domain is chosen from: :data:`DOMAIN_IDS_ENV`, else 1-230.

    Raises
    ------
    ScenarioError
        The variable is not ``FIRST-LAST`` with 0 <= FIRST <= LAST <= 232.
    """
    text = (os.environ if environ is None else environ).get(DOMAIN_IDS_ENV, "")
    if not text:
        return list(range(1, 231))
    try:
        first, last = (int(x) for x in text.split("-"))
    except ValueError:
        raise ScenarioError(DOMAIN_IDS_ENV, f"expected FIRST-LAST, got {text!r}") from None
    if not 0 <= first <= last <= 232:
        raise ScenarioError(DOMAIN_IDS_ENV, f"need 0 <= FIRST <= LAST <= 232, got {text!r}")
    return list(range(first, last + 1))


def free_domain(rng: random.Random | None = None) -> int:
    """A DDS domain id (in [1, 230], or the range of :data:`DOMAIN_IDS_ENV`) that no participant on this
    host uses."""
    rng = rng or random.Random(os.getpid() ^ time.time_ns())
    candidates = domain_candidates()
    rng.shuffle(candidates)
    for d in candidates:
        if not _domain_in_use(d):
            return d
    raise RunError("no free DDS domain id on this host")


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    os.setpgrp()
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


@dataclass
class Child:
    """One node process and what it said."""

    name: str
    cmd: list[str]
    proc: subprocess.Popen | None = None
    ready: threading.Event = field(default_factory=threading.Event)
    done: threading.Event = field(default_factory=threading.Event)
    result: dict = field(default_factory=dict)
    stderr_tail: list[str] = field(default_factory=list)
    teardown_dump: list[str] | None = None
    """What the node printed from :data:`~pneu_msgs_py.node_runtime.TEARDOWN_TIMEOUT_MARK` on (its
    threads' stacks), if its teardown timed out after its run."""

    def start(self, env: dict[str, str]) -> None:
        self.proc = subprocess.Popen(self.cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, bufsize=1, env=env,
                                     preexec_fn=_die_with_parent)
        self._readers = [threading.Thread(target=self._read_stdout, daemon=True),
                         threading.Thread(target=self._read_stderr, daemon=True)]
        for t in self._readers:
            t.start()

    def _read_stdout(self) -> None:
        assert self.proc is not None and self.proc.stdout is not None
        for line in self.proc.stdout:
            line = line.strip()
            if line == "READY":
                self.ready.set()
            elif line.startswith("DONE "):
                try:
                    self.result = json.loads(line[5:])
                except json.JSONDecodeError:
                    self.result = {}
                self.done.set()

    def _read_stderr(self) -> None:
        assert self.proc is not None and self.proc.stderr is not None
        for line in self.proc.stderr:
            self.stderr_tail = (self.stderr_tail + [line.rstrip()])[-20:]
            if self.teardown_dump is None and self.done.is_set() and line.startswith(TEARDOWN_TIMEOUT_MARK):
                self.teardown_dump = []
            if self.teardown_dump is not None and len(self.teardown_dump) < 80:
                self.teardown_dump.append(line.rstrip())

    def send(self, line: str) -> None:
        if self.proc is not None and self.proc.poll() is None and self.proc.stdin is not None:
            try:
                self.proc.stdin.write(line + "\n")
                self.proc.stdin.flush()
            except (BrokenPipeError, OSError):
                pass

    def exited(self) -> int | None:
        """Exit code once the process has ended and everything it printed has been read."""
        if self.proc is None or self.proc.poll() is None:
            return None
        for t in self._readers:
            t.join(timeout=2.0)
        return self.proc.returncode

    def why(self) -> str:
        last = [line for line in self.stderr_tail if line.strip()]
        return last[-1] if last else "no message"

    def cpu_s(self) -> float | None:
        """CPU time (user + system, s) the process has used so far, from /proc."""
        if self.proc is None:
            return None
        try:
            fields = Path(f"/proc/{self.proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            return None
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def stop(self, timeout_s: float = 5.0) -> None:
        """SIGINT to its process group, then SIGKILL."""
        if self.proc is None or self.proc.poll() is not None:
            return
        try:
            os.killpg(self.proc.pid, signal.SIGINT)
        except ProcessLookupError:
            return
        try:
            self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait(5.0)


def node_environment(domain: int, base: dict[str, str] | None = None,
                     params_dir: str | None = None) -> dict[str, str]:
    """The environment of a run's nodes: its domain, loopback-only discovery, one BLAS thread.

    Discovery: :func:`pneu_msgs_py.fastdds.discovery_env`, i.e. the shipped
    loopback profile (UDP on 127.0.0.1, unicast, no shared memory, so that no
    watcher can hold a writer up), unless the caller's environment chose a
    range (``ROS_AUTOMATIC_DISCOVERY_RANGE``, with any ``ROS_STATIC_PEERS``) or a
    profile file: nothing leaves this host by default.
    """
    from pneu_msgs_py.fastdds import discovery_env
    from pneu_sim.model.params import params_dir as default_params_dir

    env = discovery_env(dict(os.environ if base is None else base), params_dir or default_params_dir())
    env["ROS_DOMAIN_ID"] = str(domain)
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("OPENBLAS_NUM_THREADS", "1")  # the nodes do no linear algebra: no idle BLAS threads
    return env


def priority_ladder(rt_priority: int) -> dict[str, int]:
    """SCHED_FIFO priorities of the run's nodes for ``--rt-priority N`` (0: all on the normal scheduler).

    * channel: N + 2 (its middleware threads N + 3): the relay is on the
      critical path of both directions, so it runs ahead of everything;
    * master and slave loops: N (middleware threads N + 1, they stamp arrivals);
    * recorder: its middleware threads (which stamp arrivals for the bag) at
      max(1, N - 10), below every control thread; the thread that writes the
      bag on the normal scheduler.  A recorder never delays a control loop.
    """
    if rt_priority <= 0:
        return {"pneu_channel": 0, "pneu_master": 0, "pneu_slave": 0, "pneu_recorder": 0}
    return {"pneu_channel": rt_priority + 2, "pneu_master": rt_priority, "pneu_slave": rt_priority,
            "pneu_recorder": max(1, rt_priority - 10)}


def node_commands(scenario: Scenario, params_dir: str, bag: Path, scenario_file: Path,
                  rt_priority: int = 0, session: str = "", drivers: dict[str, str] | None = None,
                  driver_timeout_s: float = 0.005, start: str = "lifecycle") -> list[Child]:
    """The four processes of a run, in start order; the nodes' parameters from
    :func:`pneu_sim.config.node_params.node_parameters` (the launch file's map too), started by
    ``start`` (``lifecycle``: driven through the lifecycle services, :mod:`pneu_sim.tools.coordination`).

    The parameter file comes first: rcl lets the node's section of a file
    override ``-p`` values given before the file (they land in ``/**``), so
    every ``-p`` follows it.
    """
    from pneu_sim.config.node_params import node_parameters

    py = [sys.executable, "-m"]
    p = param_arg
    defaults = ["--params-file", str(Path(params_dir) / "teleop.yaml")]
    prio = priority_ladder(rt_priority)
    sides = {role: (drivers or {}).get(role, "sim") for role in ("master", "slave")}
    params = node_parameters(scenario, params_dir=str(params_dir), session=session, start=start,
                             rt_priority=rt_priority, drivers=sides, driver_timeout_s=driver_timeout_s)
    params["pneu_channel"]["rt_priority"] = prio["pneu_channel"]

    def args(node: str) -> list[str]:
        return [a for name, value in params[node].items() for a in p(name, value)]

    return [
        Child("pneu_recorder", py + ["pneu_msgs_py.recorder", "--ros-args", *defaults, *p("output", str(bag)),
                                     *p("scenario_file", str(scenario_file)), *p("start", start),
                                     *p("rt_priority", prio["pneu_recorder"])]),
        Child("pneu_channel", py + ["pneu_channel.node", "--ros-args", *defaults, *args("pneu_channel")]),
        Child("pneu_slave", py + ["pneu_slave.node", "--ros-args", *defaults, *args("pneu_slave")]),
        Child("pneu_master", py + ["pneu_master.node", "--ros-args", *defaults, *args("pneu_master")]),
    ]


class Orchestrator:
    """One orchestrated run."""

    def __init__(self, scenario: Scenario, params_dir: str, bag: Path, domain: int,
                 progress: bool = True, rt_priority: int = 0, allow_exit: tuple[str, ...] = (),
                 drivers: dict[str, str] | None = None, driver_timeout_s: float = 0.005,
                 live: tuple[str, int] | None = None) -> None:
        import secrets

        self.live = live

        self.drivers = drivers or {}
        self.driver_timeout_s = driver_timeout_s
        self.rt_priority = rt_priority
        self.allow_exit = allow_exit
        self.session = secrets.token_hex(8)  # the run's id in header.frame_id (pneu_sim.control.safety)
        self.died: dict[str, int] = {}
        self.stuck: dict[str, list[str]] = {}
        self.scenario = scenario
        self.params_dir = params_dir
        self.bag = bag
        self.domain = domain
        self.progress = progress
        self.children: list[Child] = []

    def _check(self) -> None:
        if INTERRUPTED.is_set():  # a Ctrl-C swallowed inside a middleware call (a service wait): raise it again
            raise KeyboardInterrupt
        for c in self.children:
            code = c.exited()
            if code is not None and not c.done.is_set():
                if c.name in self.allow_exit:  # a fault the run is meant to survive
                    if c.name not in self.died:
                        self.died[c.name] = code
                        self._say(f"node {c.name} exited with code {code}; the run goes on (--allow-exit)")
                    continue
                raise RunError(f"node {c.name} exited with code {code}: {c.why()}")

    def _wait(self, event_of, timeout_s: float, what: str) -> None:
        end = time.monotonic() + timeout_s
        while not all(event_of(c).is_set() or c.name in self.died for c in self._waiting):
            self._check()
            if time.monotonic() > end:
                late = [c.name for c in self._waiting if not event_of(c).is_set()]
                raise RunError(f"{what} timed out after {timeout_s:g} s waiting for {', '.join(late)}")
            time.sleep(0.02)

    def run(self, model: Model) -> dict:
        env = node_environment(self.domain, params_dir=self.params_dir)
        self.bag.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="pneu_orch_") as tmp:
            scen_file = Path(tmp) / "scenario.yaml"
            scen_file.write_text(run_record(self.scenario, model))
            self.children = node_commands(self.scenario, self.params_dir, self.bag, scen_file, self.rt_priority,
                                          self.session, self.drivers, self.driver_timeout_s, start="lifecycle")
            nodes = [c.name for c in self.children]
            if self.live is not None:  # a watcher like any other: it may die without stopping the run
                host, port = self.live
                self.children.append(Child("pneu_live", [sys.executable, "-m", "pneu_sim.live", "--host", host,
                                                         "--port", str(port), "--stdin"]))
                self.allow_exit = (*self.allow_exit, "pneu_live")
            manager = None
            try:
                for c in self.children:
                    try:
                        c.start(env)
                    except OSError as exc:
                        raise RunError(f"node {c.name} cannot start: {exc}") from None
                self._say(f"domain {self.domain}: waiting for {len(nodes)} nodes to configure and discover each "
                          "other")
                manager = C.manager_for(env)
                deadline = time.monotonic() + READY_TIMEOUT_S
                try:
                    C.wait_configured(manager, nodes, deadline, self._check)
                    self._waiting = [c for c in self.children if c.name == "pneu_live"]
                    self._wait(lambda c: c.ready, READY_TIMEOUT_S, "the live view")  # it shows the first samples
                    t0 = C.start_together(manager, nodes, deadline, self._check)
                except C.CoordinationError as exc:
                    raise RunError(f"start: {exc}") from None
                cpu0 = {c.name: c.cpu_s() for c in self.children}
                self._follow(t0, manager)
                self._waiting = [c for c in self.children if c.name in ("pneu_master", "pneu_slave")]
                self._wait(lambda c: c.done, 30.0, "end of run")
                cpu1 = {c.name: c.cpu_s() for c in self.children}
                wall = (time.time_ns() - t0) / 1e9
                by_name = {c.name: c for c in self.children}
                channel, recorder = by_name["pneu_channel"], by_name["pneu_recorder"]
                if channel.name not in self.died:
                    C.shut_down(manager, [channel.name])
                    self._waiting = [channel]
                    self._wait(lambda c: c.done, 10.0, "channel stop")
                C.shut_down(manager, ["pneu_slave", "pneu_master"])  # they kept their middleware up until now
                time.sleep(0.3)  # last messages in flight reach the recorder
                if recorder.name not in self.died:
                    C.shut_down(manager, [recorder.name])
                    self._waiting = [recorder]
                    self._wait(lambda c: c.done, 60.0, "bag finalization")
                for c in self.children:
                    if c.name == "pneu_live":
                        c.send("STOP")
                    if not self._wait_exit(c, EXIT_TIMEOUT_S):
                        continue
                    assert c.proc is not None  # started
                    if c.proc.returncode != 0 and c.teardown_dump is not None:
                        # its run is complete and reported; its middleware's teardown hung and it said where
                        self.stuck[c.name] = c.teardown_dump
                        self._say(f"node {c.name} did not finish its teardown within {TEARDOWN_TIMEOUT_S:g} s "
                                  "after its run (its stacks are in the result's stuck_at_exit)")
                        continue
                    if c.proc.returncode != 0 and c.name not in self.died:
                        raise RunError(f"node {c.name} exited with code {c.proc.returncode}: {c.why()}")
            finally:
                if manager is not None:
                    manager.close()
                for c in reversed(self.children):
                    c.stop()
        out = {c.name: dict(c.result) for c in self.children}
        for name, r in out.items():
            before, after = cpu0.get(name), cpu1.get(name)
            if before is not None and after is not None and wall > 0:
                r["cpu_fraction"] = (after - before) / wall  # of one core, during the run
        return out

    def _wait_exit(self, c: Child, timeout_s: float) -> bool:
        """Wait for ``c`` to exit after its run; True if it did.

        A node that finished its run (its ``DONE`` line is in) but does not exit
        is asked for a traceback of its threads (SIGUSR1, ``faulthandler``), then
        killed; the run's results stand, and the node is listed under
        ``stuck_at_exit`` with the last lines it wrote.
        """
        assert c.proc is not None  # started
        try:
            c.proc.wait(timeout_s)
            return True
        except subprocess.TimeoutExpired:
            pass
        try:
            os.kill(c.proc.pid, signal.SIGUSR1)
            time.sleep(0.5)
        except ProcessLookupError:
            pass
        c.stop(timeout_s=1.0)
        c.exited()
        self.stuck[c.name] = c.stderr_tail[-12:]
        self._say(f"node {c.name} did not exit {timeout_s:g} s after its run; killed")
        return False

    def _follow(self, t0: int, manager: Any) -> None:
        """Wait for the run's end, showing progress (a live line on a terminal, else a line every 2 s).

        Re-enables the slave (its ``/slave/enable`` service) at the scenario's ``enable_at`` times.
        """
        end = t0 + int(self.scenario.duration_s * 1e9)
        tty = sys.stderr.isatty()
        last = 0.0
        enables = sorted(t0 + int(round(x * 1e9)) for x in self.scenario.enable_at)
        while time.time_ns() < end:
            self._check()
            now = time.time_ns()
            while enables and enables[0] <= now:
                enables.pop(0)
                got = C.re_enable(manager, self.session)
                self._say(f"re-enable at {(now - t0) / 1e9:.2f} s: "
                          + ("no answer" if got is None else "accepted" if got[0] else f"refused: {got[1]}"))
            if self.progress and time.monotonic() - last > (0.25 if tty else 2.0):
                frac = min(1.0, max(0.0, (now - t0) / (end - t0)))
                print(f"{chr(13) if tty else ''}running {self.scenario.environment} {self.scenario.delay_s:g} s "
                      f"on domain {self.domain}: {frac * 100:5.1f} %", end="" if tty else "\n",
                      file=sys.stderr, flush=True)
                last = time.monotonic()
            time.sleep(0.05)
        if self.progress and tty:
            print(file=sys.stderr)

    def _say(self, text: str) -> None:
        if self.progress:
            print(text, file=sys.stderr)


def orchestrate(scenario: Scenario, model: Model, bag: Path, domain: int, progress: bool = True,
                plot: Path | None = None, rt_priority: int = 0, allow_exit: tuple[str, ...] = (),
                drivers: dict[str, str] | None = None, driver_timeout_s: float = 0.005,
                live: tuple[str, int] | None = None) -> dict:
    """Run ``scenario`` on the graph; return the metrics (from the bag) with run details."""
    from pneu_sim.analysis.bagdata import run_data_from_bag

    orch = Orchestrator(scenario, model.source, bag, domain, progress, rt_priority, allow_exit, drivers,
                        driver_timeout_s, live)
    results = orch.run(model)
    recovered = None
    if "pneu_recorder" in orch.died:  # killed mid-run: the bag has no summary; keep its complete chunks
        from pneu_msgs_py.recover import RecoverError, recover

        try:
            recovered = recover(bag).messages
        except RecoverError as exc:
            raise RunError(f"the recorder died and its bag cannot be recovered: {exc}") from None
    data = run_data_from_bag(bag)  # counts: published from the nodes' final status, as analyze reads them
    result = M.compute(data)
    if plot is not None:
        from pneu_sim.analysis.plots import plot_run

        plot_run(data, plot, f"graph: {scenario.environment}, delay {scenario.delay_s:g} s, "
                 f"{scenario.architecture}, gains {scenario.gains}")
    result["scenario"] = dataclasses.asdict(scenario)
    result["bag"] = str(bag)
    result["domain_id"] = domain
    result["session"] = orch.session
    result["nodes"] = results
    result["died"] = orch.died
    result["stuck_at_exit"] = orch.stuck
    if recovered is not None:  # the metrics then cover what the bag kept, not the whole run
        result["recovered_messages"] = recovered
    return result


def build_parser() -> argparse.ArgumentParser:
    """The command line: the scenario's options (:func:`pneu_sim.config.scenario.add_arguments`) and the run's."""
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.orchestrate",
                                     description="Run a scenario on the node graph in real time and record it.")
    add_arguments(parser)
    parser.add_argument("--domain-id", default=None, metavar="N", help="DDS domain (default: a free one)")
    parser.add_argument("--out", type=Path, default=None, help="bag directory (default bags/<env>_<delay>_<UTC>)")
    parser.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    parser.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                        help="draw positions, forces, contact, valve inputs and delays from the bag")
    parser.add_argument("--rt-priority", default=str(DEFAULT_RT_PRIORITY), metavar="N",
                        help="SCHED_FIFO priority 1-96 of the master and slave loops (default "
                             f"{DEFAULT_RT_PRIORITY}; the channel 2 above, the recorder's middleware 10 below; "
                             "0: the normal scheduler; without the privilege the nodes warn and use the normal "
                             "scheduler)")
    parser.add_argument("--live", nargs="?", const=f"127.0.0.1:{LIVE_PORT}", default=None, metavar="[HOST:]PORT",
                        help=f"serve the run to Foxglove as well (python -m pneu_sim.live; default 127.0.0.1:{LIVE_PORT})")
    parser.add_argument("--allow-exit", default="", metavar="NODE[,NODE]",
                        help="fault injection: these nodes may die (be killed) without stopping the run "
                             "(pneu_channel, pneu_recorder)")
    parser.add_argument("--slave-driver", default="sim", metavar="SPEC",
                        help="the slave's driver: sim (default) or serial:PORT (pneu_sim.drivers.driver)")
    parser.add_argument("--master-driver", default="sim", metavar="SPEC", help="the master's driver, as --slave-driver")
    parser.add_argument("--driver-timeout", default="0.005", metavar="S",
                        help="longest wait for a board's reply, s (serial drivers; default 0.005)")
    parser.add_argument("--repeat", default="1", metavar="N",
                        help="run the scenario N times (graph runs differ from run to run): the medians and "
                             "spreads of the metrics; the bags in --out/run_1 ... run_N")
    return parser


class Request(NamedTuple):
    """A checked command line: what to run, where, how often, and what to print."""

    args: argparse.Namespace
    scenario: Scenario
    model: Model
    bag: Path
    domain: int
    repeat: int
    rt_priority: int
    allow: tuple[str, ...]
    drivers: dict[str, str]
    driver_timeout_s: float
    live: Any


def checked_request(args: argparse.Namespace) -> Request:
    """Every option checked, the scenario built and its model loaded, before anything starts (a bad one: a
    ScenarioError naming it, exit 2)."""
    repeat = integer_in("--repeat", args.repeat, 1, 100)
    if repeat > 1 and (args.plot is not None or args.live is not None):
        raise ScenarioError("--plot" if args.plot is not None else "--live", "not with --repeat")
    driver_timeout = number_in("--driver-timeout", args.driver_timeout, 1e-4, 1.0, " s")
    drivers = {}
    for role in ("slave", "master"):
        spec = getattr(args, f"{role}_driver")
        if spec != "sim" and not (spec.startswith("serial:") and len(spec) > 7):
            raise ScenarioError(f"--{role}-driver", f"{spec!r}: choose sim or serial:PORT")
        drivers[role] = spec
    allow = tuple(x for x in args.allow_exit.split(",") if x)
    live = None if args.live is None else parse_live(args.live)
    for name in allow:
        if name not in ("pneu_channel", "pneu_recorder"):
            raise ScenarioError("--allow-exit", f"{name!r}: only pneu_channel and pneu_recorder may be allowed to exit")
    scenario = scenario_from_args(args)
    model = load_model(args.params_dir)
    run_record(scenario, model)
    C.check_rmw()
    teleop = Path(model.source) / "teleop.yaml"
    for node in ("pneu_recorder", "pneu_channel", "pneu_slave", "pneu_master"):
        read_parameter_file(teleop, node)  # the nodes' defaults: refuse a missing or broken file now
    domain = free_domain() if args.domain_id is None else integer_in("--domain-id", args.domain_id, 0, 230)
    rt_priority = integer_in("--rt-priority", args.rt_priority, 0, 96)
    bag = args.out if args.out is not None else default_bag_dir(scenario)
    if bag.exists():
        raise ScenarioError("--out", f"{bag} exists; choose a new directory")
    if args.plot is not None:
        check_writable("--plot", args.plot, ".png")
    if bag.parent.exists():
        check_writable("--out", bag)
    return Request(args, scenario, model, bag, domain, repeat, rt_priority, allow, drivers, driver_timeout, live)


def print_result(result: dict, scenario: Scenario, plot: Path | None) -> None:
    """The run's summary on stdout: the metrics, what the recorder lost, the longest publish, the notes."""
    rec = result["nodes"].get("pneu_recorder", {})
    print(f"graph run {scenario.describe()}, domain {result['domain_id']}, "
          f"{rec.get('middleware', '?')} on {rec.get('rmw', '?')} (ROS 2 {rec.get('ros_distro', '?')})")
    print(M.summary(result))
    lost = rec.get("lost_total", 0)
    if lost:
        print(f"note: the recorder lost {lost} message(s) (writers' sequence gaps): "
              + ", ".join(f"{t} {n}" for t, n in rec.get("lost", {}).items()))
    worst = max((r for r in result["nodes"].values() if "publish_max_ms" in r), key=lambda r: r["publish_max_ms"],
                default=None)
    if worst is not None:
        print(f"longest publish          {worst['publish_max_ms']:.3f} ms ({worst['node']}, {worst['publish_max_topic']})")
    print(f"bag {result['bag']}")
    if "pneu_live" in result["nodes"] and result["nodes"]["pneu_live"].get("url"):
        lv = result["nodes"]["pneu_live"]
        print(f"live view {lv['url']}: {lv['forwarded']} of {lv['offered']} messages forwarded")
    for name, code in result["died"].items():
        print(f"note: {name} died during the run (exit code {code})")
    for name in result["stuck_at_exit"]:
        print(f"note: {name} finished its run but did not exit; it was killed (its threads' traceback: --json)")
    if "recovered_messages" in result:
        print(f"note: the bag was recovered from its complete chunks ({sum(result['recovered_messages'].values())} "
              "messages); the metrics cover what it kept")
    if plot is not None:
        print(f"plot {plot}")


def command(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    req = checked_request(args)

    def on_interrupt(_signum, _frame):  # SIGTERM like Ctrl-C: the finally blocks stop the children
        INTERRUPTED.set()
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_interrupt)
    signal.signal(signal.SIGINT, on_interrupt)
    if req.repeat > 1:
        return _repeated(args, req.scenario, req.model, req.bag, req.domain if args.domain_id is not None else None,
                         req.repeat, req.rt_priority, req.allow, req.drivers, req.driver_timeout_s)
    try:  # progress on stderr, with --json too
        result = orchestrate(req.scenario, req.model, req.bag, req.domain, progress=True, plot=args.plot,
                             rt_priority=req.rt_priority, allow_exit=req.allow, drivers=req.drivers, live=req.live,
                             driver_timeout_s=req.driver_timeout_s)
    except RunError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result, sort_keys=True))
        return 0
    print_result(result, req.scenario, args.plot)
    return 0


def _repeated(args, scenario: Scenario, model: Model, bag: Path, domain: int | None, repeat: int, rt_priority: int,
              allow: tuple[str, ...], drivers: dict[str, str], driver_timeout: float) -> int:
    """``--repeat N``: N runs (each on a free domain unless ``--domain-id``), their medians and spreads."""
    results = []
    for k in range(1, repeat + 1):
        print(f"run {k} of {repeat}", file=sys.stderr, flush=True)
        try:
            results.append(orchestrate(scenario, model, bag / f"run_{k}", domain if domain is not None
                                       else free_domain(), progress=True, rt_priority=rt_priority, allow_exit=allow,
                                       drivers=drivers, driver_timeout_s=driver_timeout))
        except RunError as exc:
            print(f"error: run {k} of {repeat}: {exc}", file=sys.stderr)
            return 1
    rep = M.repeat_summary(results)
    if args.json:
        print(json.dumps({"repeat": rep, "runs": results}, sort_keys=True))
        return 0
    print(f"{repeat} graph runs {scenario.describe()}")
    print(M.repeat_text(rep))
    print(f"bags {bag}/run_1 ... run_{repeat}")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
