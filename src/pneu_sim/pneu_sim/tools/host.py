"""One host's part of a two-host run: the slave's host (slave, channel, recorder) or the master's.

``python -m pneu_sim.host slave ENV DELAY --session ID --interface ADDR --peers A,B --domain-id N [scenario
options] [--out DIR] [--driver sim|serial:PORT] [--rt-priority N] [--json]``

``python -m pneu_sim.host master ENV DELAY --session ID --interface ADDR --peers A,B --domain-id N [scenario
options] [--driver ...] [--rt-priority N] [--json]``

Each host runs its nodes as managed (lifecycle) nodes (``start:=lifecycle``) with the deployment's discovery
profile (:mod:`pneu_msgs_py.fastdds`: UDP on ``--interface`` only, unicast to ``--peers``, no multicast, no
shared memory), the real-time priorities of :func:`pneu_sim.tools.orchestrate.priority_ladder`
(``--rt-priority`` for the side, the channel two above, the recorder's middleware ten below) and its side's
driver.  The slave's host coordinates the run through the standard services, the master across the link:

1. it waits until every node, the other host's master included, is configured (``GetState`` =
   ``inactive``) and checks that the master was started with the same scenario and session (its
   parameters, ``GetParameters``): two hosts given different scenarios stop here, naming the parameter;
2. it arms the channel and both sides (``start_at_ns`` = -1) and activates the recorder, the channel,
   the slave and the master (``ChangeState``; each refuses until its peers are matched, and is asked again);
3. it gives them one start time (``start_at_ns``, half a second ahead; :mod:`pneu_sim.tools.coordination`,
   as the orchestrator does on one host), re-enables the slave at the
   scenario's ``--enable-at`` times (the ``/slave/enable`` service), and after the run shuts every node
   down (``ChangeState`` shutdown: the master's too), and prints the metrics from the bag.

The master's host starts its master and waits until the slave's host has shut it down; it prints what the
master reported.  Start either first.  A bad argument stops the command before any node starts (exit code 2);
a node that dies, or a run the other host never joins within ``--wait`` seconds, ends it with exit code 1.

This module is ROS-free: it starts processes; the lifecycle and parameter calls go through
:class:`pneu_msgs_py.middleware.NodeManager`.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from pneu_sim.base.cli import check_writable, integer_in, number_in, run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.loader import load_model
from pneu_sim.config.node_params import on_both_hosts
from pneu_sim.config.scenario import Scenario, add_arguments, default_bag_dir, scenario_from_args
from pneu_sim.drivers.sides import run_record
from pneu_sim.tools.orchestrate import DEFAULT_RT_PRIORITY, EXIT_TIMEOUT_S, RunError, node_commands

ROLES = ("slave", "master")
WAIT_S = 120.0
"""Default of ``--wait``: how long a host waits for the other one (its nodes configured and matched), s."""
ON_BOTH_HOSTS = on_both_hosts()
"""The master's parameters the slave's host checks against its own scenario (the rest is the host's own:
driver, priorities, parameter directory, the side's hoses)."""


def host_environment(domain: int, profile: Path, base: dict[str, str] | None = None) -> dict[str, str]:
    """The environment of one host's nodes: the domain, the deployment's Fast DDS profile, one BLAS thread."""
    env = dict(os.environ if base is None else base)
    env.pop("ROS_STATIC_PEERS", None)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="SYSTEM_DEFAULT",
               FASTRTPS_DEFAULT_PROFILES_FILE=str(profile), PYTHONUNBUFFERED="1")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return env


def _say(progress: bool, text: str) -> None:
    if progress:
        print(text, file=sys.stderr, flush=True)


class HostRun:
    """One host's nodes, started with ``start:=lifecycle``, and (on the slave's host) the coordination."""

    def __init__(self, role: str, scenario: Scenario, params_dir: str, session: str, env: dict[str, str],
                 bag: Path | None, scenario_file: Path, rt_priority: int, driver: str, driver_timeout_s: float,
                 wait_s: float, progress: bool) -> None:
        every = node_commands(scenario, params_dir, bag or Path("unused"), scenario_file, rt_priority, session,
                              {role: driver}, driver_timeout_s, start="lifecycle")
        mine = ("pneu_master",) if role == "master" else ("pneu_recorder", "pneu_channel", "pneu_slave")
        self.children = [c for c in every if c.name in mine]
        self.role, self.scenario, self.session = role, scenario, session
        self.env, self.wait_s, self.progress = env, wait_s, progress
        self.expected = node_parameters_of(scenario, params_dir, session, rt_priority)

    # -- processes --------------------------------------------------------------------------------
    def _check(self) -> None:
        for c in self.children:
            code = c.exited()
            if code is not None and not c.done.is_set():
                raise RunError(f"node {c.name} exited with code {code}: {c.why()}")

    def start(self) -> None:
        for c in self.children:
            try:
                c.start(self.env)
            except OSError as exc:
                raise RunError(f"node {c.name} cannot start: {exc}") from None

    def stop(self) -> None:
        for c in reversed(self.children):
            c.stop()

    def results(self) -> dict[str, dict]:
        return {c.name: dict(c.result) for c in self.children}

    # -- the master's host ----------------------------------------------------------------------
    def serve_master(self) -> int:
        """Wait for the master's run (the slave's host activates it and shuts it down); its exit code."""
        master = self.children[0]
        _say(self.progress, f"{master.name} started; waiting for the slave's host to start the run "
                            f"(at most {self.wait_s:g} s)")
        limit_s = self.wait_s + self.scenario.duration_s + 60.0
        end = time.monotonic() + limit_s
        while (code := master.exited()) is None:
            if time.monotonic() > end:
                raise RunError(f"the slave's host did not run and end the run within {limit_s:g} s")
            time.sleep(0.05)
        if not master.done.is_set():
            raise RunError(f"node {master.name} exited with code {code}: {master.why()}")
        return code

    # -- the slave's host -------------------------------------------------------------------------
    def coordinate(self, manager: Any) -> int:
        """Configured, the master's scenario checked, armed, activated, started; the start (wall clock, ns)."""
        from pneu_sim.tools import coordination as C

        names = [c.name for c in self.children] + ["pneu_master"]
        deadline = time.monotonic() + self.wait_s
        _say(self.progress, f"waiting for {', '.join(names)} to be configured (the master on the other host)")
        try:
            C.wait_configured(manager, names, deadline, self._check, hint=f" ({self.wait_s:g} s: is the other "
                              "host's command running, with the same --domain-id and --peers?)")
            self._check_master(manager)
            return C.start_together(manager, names, deadline, self._check)
        except C.CoordinationError as exc:
            raise RunError(str(exc)) from None

    def _check_master(self, manager: Any) -> None:
        want = self.expected["pneu_master"]
        got = manager.get_parameters("pneu_master", list(want))
        if got is None:
            raise RunError("the master's parameters cannot be read (GetParameters unanswered)")
        for key, value in want.items():
            if got.get(key) != value:
                raise RunError(f"the master host's {key} is {got.get(key)!r}, this host's {value!r}: give both "
                               "hosts the same scenario and --session")

    def follow_and_end(self, manager: Any, t0: int) -> None:
        """Re-enable at ``--enable-at``, wait for the run's end, shut every node down in order."""
        end = t0 + int(self.scenario.duration_s * 1e9)
        from pneu_sim.tools import coordination as C

        enables = sorted(t0 + int(round(x * 1e9)) for x in self.scenario.enable_at)
        last = 0.0
        slave = next(c for c in self.children if c.name == "pneu_slave")
        while not slave.done.is_set():
            self._check()
            now = time.time_ns()
            while enables and enables[0] <= now:
                enables.pop(0)
                got = C.re_enable(manager, self.session)
                _say(self.progress, f"re-enable: {'accepted' if got and got[0] else 'refused'}"
                                    f"{': ' + got[1] if got and got[1] else ''}")
            if self.progress and time.monotonic() - last > 2.0 and now < end:
                _say(True, f"running {self.scenario.environment} {self.scenario.delay_s:g} s: "
                           f"{100 * max(0.0, now - t0) / max(1, end - t0):5.1f} %")
                last = time.monotonic()
            if now > end + 30e9:
                raise RunError("the slave did not end its run 30 s after its duration")
            time.sleep(0.02)
        from pneu_sim.tools import coordination as C

        time.sleep(0.2)  # the master's last samples and status reach the recorder
        C.shut_down(manager, ("pneu_channel", "pneu_slave", "pneu_master"))
        time.sleep(0.3)  # what was in flight reaches the recorder
        C.shut_down(manager, ("pneu_recorder",))
        for c in self.children:
            limit = time.monotonic() + (EXIT_TIMEOUT_S + 60.0 if c.name == "pneu_recorder" else EXIT_TIMEOUT_S)
            while (code := c.exited()) is None:
                if time.monotonic() > limit:
                    raise RunError(f"node {c.name} did not exit after its shutdown")
                time.sleep(0.02)
            if code != 0:
                raise RunError(f"node {c.name} exited with code {code}: {c.why()}")


def node_parameters_of(scenario: Scenario, params_dir: str, session: str, rt_priority: int) -> dict[str, dict]:
    """The scenario's values of :data:`ON_BOTH_HOSTS` per side (what the two hosts must agree on)."""
    from pneu_sim.config.node_params import node_parameters

    params = node_parameters(scenario, params_dir=params_dir, session=session, start="lifecycle",
                             rt_priority=rt_priority)
    return {n: {k: v for k, v in params[n].items() if k in ON_BOTH_HOSTS} for n in ("pneu_slave", "pneu_master")}


def run_host(role: str, scenario: Scenario, model: Any, *, session: str, interface: str, peers: list[str],
             domain: int, bag: Path | None, rt_priority: int, driver: str, driver_timeout_s: float,
             wait_s: float = WAIT_S, progress: bool = True) -> dict[str, Any]:
    """Run this host's part of ``scenario``; the metrics from the bag (slave's host) or the master's report."""
    from pneu_msgs_py.fastdds import profile_xml

    with tempfile.TemporaryDirectory(prefix="pneu_host_") as tmp:
        profile = Path(tmp) / "fastdds.xml"
        profile.write_text(profile_xml(interface, peers))
        scen_file = Path(tmp) / "scenario.yaml"
        scen_file.write_text(run_record(scenario, model))
        env = host_environment(domain, profile)
        run = HostRun(role, scenario, model.source, session, env, bag, scen_file, rt_priority, driver,
                      driver_timeout_s, wait_s, progress)
        if bag is not None:
            bag.parent.mkdir(parents=True, exist_ok=True)
        manager = None
        ended = False
        try:
            run.start()
            if role == "master":
                code = run.serve_master()
                return {"role": role, "exit_code": code, "nodes": run.results()}
            from pneu_sim.tools.coordination import manager_for

            manager = manager_for(env, "pneu_host")
            t0 = run.coordinate(manager)
            run.follow_and_end(manager, t0)
            ended = True
        finally:
            if manager is not None:
                if not ended:  # a failed or interrupted run: the other host's master is told, not left running
                    from pneu_sim.tools.coordination import shut_down

                    shut_down(manager, ["pneu_master"])
                manager.close()
            run.stop()
    from pneu_sim.analysis import metrics as M
    from pneu_sim.analysis.bagdata import run_data_from_bag

    assert bag is not None
    result = M.compute(run_data_from_bag(bag))
    result.update(role=role, scenario=dataclasses.asdict(scenario), bag=str(bag), domain_id=domain, session=session,
                  nodes=run.results())
    return result


def _addresses(flag: str, text: str) -> list[str]:
    import ipaddress

    out = [a.strip() for a in text.split(",") if a.strip()]
    for a in out:
        try:
            ipaddress.IPv4Address(a)
        except ValueError:
            raise ScenarioError(flag, f"{a!r} is not an IPv4 address") from None
    if not out:
        raise ScenarioError(flag, "no address")
    return out


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.host",
                                     description="Run one host's part of a two-host run (slave's host: slave, "
                                                 "channel, recorder, and the coordination; master's host: master).")
    parser.add_argument("role", metavar="ROLE", help="slave or master")
    add_arguments(parser)
    parser.add_argument("--session", required=True, help="the run's id, the same on both hosts")
    parser.add_argument("--interface", required=True, metavar="ADDR", help="this host's IPv4 address on the link")
    parser.add_argument("--peers", required=True, metavar="A,B", help="the addresses of both hosts")
    parser.add_argument("--domain-id", required=True, metavar="N", help="DDS domain, the same on both hosts")
    parser.add_argument("--out", type=Path, default=None, help="slave's host: bag directory "
                                                               "(default bags/<env>_<delay>_<UTC>)")
    parser.add_argument("--driver", default="sim", metavar="SPEC",
                        help="this side's driver: sim (default) or serial:PORT (pneu_sim.drivers.driver)")
    parser.add_argument("--driver-timeout", default="0.005", metavar="S", help="longest wait for a board's reply, s")
    parser.add_argument("--rt-priority", default=str(DEFAULT_RT_PRIORITY), metavar="N",
                        help=f"SCHED_FIFO priority of this side's loop (default {DEFAULT_RT_PRIORITY}; 0: none)")
    parser.add_argument("--wait", default=str(WAIT_S), metavar="S",
                        help=f"how long to wait for the other host, s (default {WAIT_S:g})")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    args = parser.parse_args(argv)
    if args.role not in ROLES:
        raise ScenarioError("ROLE", f"{args.role!r}: choose slave or master")
    interface = _addresses("--interface", args.interface)
    if len(interface) != 1:
        raise ScenarioError("--interface", "one address")
    peers = _addresses("--peers", args.peers)
    if interface[0] not in peers:
        raise ScenarioError("--peers", f"must include this host's --interface {interface[0]}")
    numbers: dict[str, Any] = {
        "--domain-id": integer_in("--domain-id", args.domain_id, 0, 230),
        "--rt-priority": integer_in("--rt-priority", args.rt_priority, 0, 96),
        "--driver-timeout": number_in("--driver-timeout", args.driver_timeout, 1e-4, 1.0),
        "--wait": number_in("--wait", args.wait, 1.0, 3600.0)}
    if args.driver != "sim" and not (args.driver.startswith("serial:") and len(args.driver) > 7):
        raise ScenarioError("--driver", f"{args.driver!r}: choose sim or serial:PORT")
    if not args.session.strip():
        raise ScenarioError("--session", "must not be empty")
    scenario = scenario_from_args(args)
    model = load_model(args.params_dir)
    run_record(scenario, model)
    from pneu_sim.tools.coordination import check_rmw

    check_rmw()
    bag = None
    if args.role == "slave":
        bag = args.out if args.out is not None else default_bag_dir(scenario)
        if bag.exists():
            raise ScenarioError("--out", f"{bag} exists; choose a new directory")
        if bag.parent.exists():
            check_writable("--out", bag)
    elif args.out is not None:
        raise ScenarioError("--out", "only the slave's host records")

    def on_sigterm(_signum, _frame):  # like Ctrl-C: the finally blocks stop the children
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_sigterm)
    try:
        result = run_host(args.role, scenario, model, session=args.session, interface=interface[0], peers=peers,
                          domain=numbers["--domain-id"], bag=bag, rt_priority=numbers["--rt-priority"],
                          driver=args.driver, driver_timeout_s=numbers["--driver-timeout"],
                          wait_s=numbers["--wait"], progress=not args.json)
    except RunError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result, sort_keys=True))
        return 0
    if args.role == "master":
        m = result["nodes"].get("pneu_master", {})
        print(f"master host: run of session {args.session} done, {m.get('cycles', '?')} periods, "
              f"{m.get('overruns', '?')} overruns, delay from the slave p50 {m.get('delay_p50_ms', float('nan')):.3f} ms")
        return 0
    from pneu_sim.analysis import metrics as M

    print(f"two-host run {scenario.describe()}, session {args.session}, domain {result['domain_id']}")
    print(M.summary(result))
    print(f"bag {result['bag']}")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
