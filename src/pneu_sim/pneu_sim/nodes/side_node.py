"""What the master and slave nodes share: parameters, topics, the period's work.

The nodes (:mod:`pneu_master.node`, :mod:`pneu_slave.node`) subclass
:class:`SideNode`; physics and control stay in :mod:`pneu_sim.drivers.sides` and below,
the ROS 2 part in :mod:`pneu_msgs_py.middleware`.  This module only wires them:
each period the node takes the samples that arrived from the other side
(with the middleware's reception times), steps its side (read the driver,
compute the 4-channel law, write the valve), publishes its state, pressures
and applied valve input as pre-serialized CDR, and advances the simulated
plant.  One Python thread does all of it (:func:`pneu_msgs_py.node_runtime.periodic_run`).
"""
from __future__ import annotations

import time
from pathlib import Path

from pneu_msgs_py import cdr
from pneu_msgs_py import topics as T
from pneu_msgs_py.middleware import publish_report
from pneu_msgs_py.node_runtime import (
    DelayStats,
    LatencyTrace,
    LoopClock,
    NodeArgumentError,
    NodeProcess,
    Parameters,
    StartGate,
    diagnostic_level,
    log,
    periodic_run,
    set_priorities,
)
from pneu_msgs_py.parameters import ParamSpec
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.loader import GainSet, load_model
from pneu_sim.config.node_params import declarations, side_scenario
from pneu_sim.control.safety import DEACTIVATED
from pneu_sim.drivers.sides import build_side, open_driver


class SideNode(NodeProcess):
    """One side's process: parameters, driver, controller side and topics.

    Subclasses set :attr:`role` and may add parameters
    (:attr:`PARAMETERS`), publishers and subscriptions
    (:meth:`_setup_extra`), work per period (:meth:`_before_step`,
    :meth:`_publish_extra`) and status values (:meth:`_status_extra`).
    """

    role = "master"
    PARAMETERS: tuple[ParamSpec, ...] = declarations("pneu_master")
    """Every parameter of the node: the scenario's that reach its side and its own
    (:func:`pneu_sim.config.node_params.declarations`); all read-only but the two gains."""

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        cls.PARAMETERS = declarations(f"pneu_{cls.role}")

    def __init__(self, argv: list[str]) -> None:
        super().__init__(f"pneu_{self.role}", argv, self.PARAMETERS)

    def _setup(self, p: Parameters) -> None:
        node = self.node
        model = self._load_model(p.str("params_dir") or None)
        self.duration_s = p.float("duration_s")
        self.period_ns = model.period_ns
        self.session = p.str("session")
        self.start_mode = p.str("start")
        p.str("gains", sorted(model.gain_sets))
        try:
            scenario = side_scenario(p.values, self.role)
        except ScenarioError as exc:
            raise NodeArgumentError(f"{self.name}: parameter {exc.argument}: {exc.reason}") from None
        self.driver, self.side = build_side(
            model, self.role, scenario, expected_delay_ns=int(round(p.float("expected_delay_s") * 1e9)),
            driver=open_driver(p.str("driver"), p.float("driver_timeout_s"), model.valve.rated_input_V))
        gain_set = model.gain_sets[scenario.gains]
        self._gain_ramp_ns = int(round(p.float("gain_ramp_s") * 1e9))
        self._gains = {"position_gain_V_per_m": gain_set.position_gain_V_per_m,
                       "force_gain_V_per_N": gain_set.force_gain_V_per_N}
        for name in self._gains:  # -1: the set's; a value: it, from the start
            if p.float(name) != -1.0:
                if p.float(name) <= 0.0:
                    raise NodeArgumentError(f"{self.name}: parameter {name}: -1 (the gain set's) or a gain > 0, "
                                            f"got {p.float(name)!r}")
                self._gains[name] = p.float(name)
        self.side.supervisor.set_gains(self._law_gains(self._gains), 0, 0)
        for name, value in self._gains.items():  # what is in use, for ros2 param get and dump
            node.set_parameter(name, value)
        self.driver.warm_up()
        self.hardware_id = p.str("driver")
        self.delays = DelayStats()
        names = T.SIDE_TOPICS[self.role]
        self.pub_state = node.publisher(T.TOPICS[names.state])
        self.pub_pp = node.publisher(T.TOPICS[names.pressure_p])
        self.pub_pn = node.publisher(T.TOPICS[names.pressure_n])
        self.pub_u = node.publisher(T.TOPICS[names.valve_cmd])
        self.pub_status = node.publisher(T.TOPICS[names.status])
        self.publishers = [self.pub_state, self.pub_pp, self.pub_pn, self.pub_u, self.pub_status]
        """Every publisher of the node (a subclass adds its own)."""
        self.sub = node.subscription(T.TOPICS[names.remote])
        self.trace = LatencyTrace.from_env(self.name)
        self._pending: list[tuple[bytes, int]] = []
        self._now = 0
        self.gate = StartGate(self.start_mode, self._peers_ready, serve=node.serve, node=self.name,
                              on_start=self.started, lifecycle=self.lifecycle_start)
        self._setup_extra(p)
        # tdpa: the passivity observer's energies travel with each sample, as a second joint
        self._js = self.side.sample_serializer(self.session)
        self._fp = cdr.fluid_pressure_serializer()
        self._f64 = cdr.serialize_float64
        # the loop thread at rt_priority, the middleware's threads (they stamp arrivals) one above
        set_priorities(p.int("rt_priority"), self.name)

    def _declare_late(self, p: Parameters) -> None:
        """The safety limits of ``params_dir``'s ``safety.yaml`` as read-only node parameters (``safety.timeout_s``,
        ...: ``ros2 param get`` shows them, ``-p`` or ``--params-file params/safety.yaml`` sets them; the file's
        values are the defaults)."""
        from pneu_sim.model.params import params_dir as default_dir
        from pneu_sim.model.params import read_parameter_file

        path = Path(p.str("params_dir") or default_dir()) / "safety.yaml"
        limits = read_parameter_file(path).get("safety", {}) if path.is_file() else {}
        self._safety_file = {f"safety.{k}": float(v) for k, v in limits.items()
                             if isinstance(v, (int, float)) and not isinstance(v, bool)}
        self.node.declare(tuple(ParamSpec(name, v, f"safety.yaml: {name[7:]} (read-only: the supervisor's limit)")
                                for name, v in self._safety_file.items()))

    def _load_model(self, params_dir: str | None):
        """The model of ``params_dir``, with the safety limits the node was given over the file's."""
        from pneu_sim.model.params import parameter_overlay

        given = {k: self.node.parameters[k] for k in self._safety_file}
        with parameter_overlay({k: v for k, v in given.items() if v != self._safety_file[k]}):
            return load_model(params_dir)

    def _setup_extra(self, p: Parameters) -> None:
        """Role-specific publishers and subscriptions."""

    def ready(self) -> bool:
        return self._peers_ready()

    def _peers_ready(self) -> bool:
        """Alone (``start:=auto``): its input and one reader of its state.  Orchestrated (``stdin``,
        ``lifecycle``): every publisher matched with all its readers of the graph
        (:data:`pneu_msgs_py.topics.GRAPH_READERS`)."""
        if self.sub.matched() < 1:
            return False
        if self.start_mode == "auto":
            return self.pub_state.matched() > 0
        return all(p.matched() >= T.GRAPH_READERS[p.topic] for p in self.publishers)

    def _receive(self) -> None:
        """Offer the samples that arrived, at their reception times, once they are half a period old.

        A sample the other side took at this very period's instant (the ticks
        are aligned) arrives a fraction of a millisecond after this side's
        own read: depending on who woke first it would be used now or at the
        next period, an effective delay that jitters between 0 and a period.
        So a sample is used from the first period that starts at least half a
        period after it was taken: the transport delay seen by the controller
        is a whole number of periods, the same every time.
        """
        pending = self._pending
        pending += self.sub.take()
        if not pending:
            return
        side, session, delays = self.side, self.session, self.delays
        cutoff = self._now - self.period_ns // 2
        keep = []
        for item in pending:
            data, received_ns = item
            stamp = cdr.header_stamp_ns(data)  # None: malformed, the side rejects it now
            if stamp is not None and stamp > cutoff:
                keep.append(item)
            elif side.receive_bytes(data, received_ns, session):
                delays.add(received_ns - side.remote.stamp_ns)
                if self.trace:
                    self.trace.mark("rx", side.remote.stamp_ns, received_ns)
        self._pending = keep

    def run(self) -> int:
        """Wait for the start, run the loop, publish a last status; return the exit code."""
        try:
            return periodic_run(self.name, self.gate, self.stop, self.period_ns, self.duration_s, self._tick,
                                self._status, self._report, mode=lambda: self.side.mode, serve=self.node.serve)
        finally:
            if self.trace:
                self.trace.save()

    def _law_gains(self, gains: dict[str, float]) -> object:
        """The side's law's gains for a gain set of these two values (:meth:`ControlLaw.gains_for`)."""
        return self.side.supervisor.law.gains_for(GainSet(gains["position_gain_V_per_m"], gains["force_gain_V_per_N"]))

    def _set_live(self, name: str, value) -> str | None:
        """``ros2 param set`` of a gain while running: ramped in from the next period (None), or why not."""
        if name not in self._gains:
            return "read-only while running"
        if not value > 0.0:
            return "a gain must be > 0 (-1 is only a start value: the gain set's)"
        wanted = {**self._gains, name: float(value)}
        try:
            gains = self._law_gains(wanted)
            self.side.supervisor.set_gains(gains, time.time_ns(), self._gain_ramp_ns)
        except ValueError as exc:
            return str(exc)
        self._gains = wanted
        log(self.name, f"{name} := {value!r}, ramped in over {self._gain_ramp_ns / 1e9:g} s")
        return None

    def _deactivate(self) -> str | None:
        """A lifecycle client's ``deactivate``: safe hold, at once (the slave where it is, the master's valve at
        null), as on a fault but without one."""
        self.side.supervisor.hold(time.time_ns(), self.side.last_position_m, DEACTIVATED)
        log(self.name, "deactivated: safe hold", "warning")
        return None

    def _activate(self) -> str | None:
        """``activate`` after a ``deactivate``: as a re-enable (the slave: refused without fresh samples)."""
        sup = self.side.supervisor
        if sup.release(time.time_ns()):
            log(self.name, "activated: leaving the hold")
            return None
        return f"no re-enable in mode {sup.mode} ({sup.state.reason}): it needs fresh samples from the other side"

    def _report(self) -> dict:
        return {"received": self.side.received, "lost": self.sub.lost, **self.delays.summary_ms(),
                **publish_report(self.publishers), **self.node.info}

    def _before_step(self, k: int, now: int) -> None:
        """Role-specific work at the start of a period, after the samples were taken."""

    def _publish_extra(self, s) -> None:
        """Role-specific topics of a period with a reading ``s``."""

    def _tick(self, k: int, now: int) -> None:
        """One control period.

        Read the sensors, publish the state at once (stamped ``now``, the wake
        time: the latency to the other side starts here), take the samples that
        arrived from the other side, command and write the valve, publish the
        rest, advance the simulated plant.
        """
        self._now = now
        self._before_step(k, now)
        sim_t = k * self.period_ns
        s, applied = self.side.step(self.driver, now, sim_t, self._after_read)
        if s is None:  # a driver fault: safe hold, nothing read; the other side's samples are still taken
            self._receive()
        else:
            self.pub_pp.publish(self._fp(now, s.pressure_p_Pa))
            self.pub_pn.publish(self._fp(now, s.pressure_n_Pa))
            self._publish_extra(s)
        if applied is not None:
            self.pub_u.publish(self._f64(applied))
        self.driver.advance(sim_t, sim_t + self.period_ns)

    def _after_read(self, s) -> None:
        side, trace = self.side, self.trace
        if trace:
            trace.mark("read", self._now, time.time_ns())
        self.pub_state.publish(self._js(side.sample(self._now, s)))
        if trace:
            trace.mark("sent", self._now, time.time_ns())
        self._receive()

    def _status_extra(self) -> dict[str, str]:
        return {}

    def _status(self, now: int, clock: LoopClock, mode: str) -> None:
        """``mode``: the supervisor's (``running``, ``safe_hold``, ...), or ``stopped`` at the end.

        The delay this side experienced (its middleware's reception time minus
        the stamp of every sample from the other side it used): the last 500
        samples' in a running status, the whole run's in the last one
        (``stopped``), which is what the analysis of the bag reports.
        """
        reason = self.side.supervisor.state.reason if mode != "stopped" else ""
        delays = {k: repr(v) if isinstance(v, float) else str(v)
                  for k, v in self.delays.summary_ms(recent=mode != "stopped").items()}
        self.publish_status(self.pub_status, now, mode, {
            **self.side.status_values(), "cycles": str(clock.k), "overruns": str(clock.overruns),
            "lost": str(self.sub.lost), **delays, **self._status_extra(), **self.node.info,
            **{k: repr(v) for k, v in self._gains.items()}, "gain_ramping": str(self.side.supervisor.ramping).lower(),
            "publish_max_ms": f"{max(p.max_ns for p in self.publishers) / 1e6:.3f}",
            **{k: f"{v:.3f}" for k, v in clock.stats_ms(recent=True).items()}},
            reason=reason, level=diagnostic_level(mode, held_by_operator=reason == DEACTIVATED))
