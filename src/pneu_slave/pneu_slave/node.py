"""Slave node: runs the slave half of the 4-channel law at the control rate.

``pneu_slave [--ros-args -p NAME:=VALUE ...]`` (or ``python -m pneu_slave.node``)

Each period it reads the slave's driver (the simulated cylinder in front of
its environment, :func:`pneu_sim.sides.slave_driver`), publishes
``/slave/state`` (stamped with the time the sample was taken), the chamber
pressures, the valve input actually applied and ``/slave/contact``, and
computes that input from its sensors and the latest ``/slave/master_state``
received.  Physics and control live in :mod:`pneu_sim`.

Parameters: ``environment`` (``free``/``soft``/``stiff``), ``params_dir``,
``gains``, ``arch``, ``duration_s`` (0: until stopped), ``start``
(``auto``/``stdin``), ``expected_delay_s`` (the channel's one-way delay: the
stale limit), ``session`` (the run's id: samples whose ``header.frame_id``
differs are rejected, see :mod:`pneu_sim.safety`).

Faults (:mod:`pneu_sim.safety`): every received sample is checked; without
fresh master samples the slave enters safe hold; it leaves it on a
``/slave/enable`` whose data is the run's session id (or the line ``ENABLE``
on stdin with ``start:=stdin``).
The mode is on ``/slave/status`` (key ``mode``), published at once on a change.
"""
from __future__ import annotations

import sys
import threading

from pneu_msgs_py import cdr, topics as T
from pneu_msgs_py.middleware import create_node
from pneu_msgs_py.node_runtime import DelayStats, LoopClock, Parameters, StartGate, log, node_main, \
    parse_ros_args, periodic_run, set_realtime, status_message

from pneu_sim.control import ARCHITECTURES
from pneu_sim.environment import ENVIRONMENTS
from pneu_sim.errors import PneuError
from pneu_sim.scenario import load_model
from pneu_sim.sides import build_side, open_driver


class SlaveNode:
    """The slave process: parameters, driver, controller side and topics."""

    def __init__(self, argv: list[str]) -> None:
        name, given, _rest = parse_ros_args(argv, "pneu_slave")
        p = Parameters(name, given)
        p.declare({"environment": "stiff", "params_dir": "", "gains": "sim", "arch": "4ch",
                   "duration_s": 0.0, "start": "auto", "rt_priority": 0, "expected_delay_s": 0.0,
                   "session": "", "driver": "sim", "driver_timeout_s": 0.005})
        p.check_unknown()
        rt = p.int("rt_priority", 0, 98)
        # the middleware's threads (created with the node below) run one level above the
        # control loop, so that samples are taken in and stamped on arrival
        set_realtime(rt + 1 if rt else 0, name)
        self.name = name
        model = load_model(p.str("params_dir") or None)
        self.duration_s = p.float("duration_s", 0.0, 1e6)
        self.period_ns = model.period_ns
        self.session = p.str("session")
        self.driver, self.side = build_side(model, "slave", p.str("gains", sorted(model.gain_sets)),
                                            p.str("arch", ARCHITECTURES), p.str("environment", ENVIRONMENTS),
                                            expected_delay_ns=int(round(p.float("expected_delay_s", 0.0, 60.0) * 1e9)),
                                            driver=open_driver(p.str("driver"), p.float("driver_timeout_s", 1e-4, 1.0),
                                                               model.valve.rated_input_V))
        self.driver.warm_up()
        self.stop = threading.Event()
        self.delays = DelayStats()
        node = create_node(name)
        self.node = node
        self.pub_state = node.publisher(T.TOPICS[T.SLAVE_STATE])
        self.pub_pp = node.publisher(T.TOPICS[T.SLAVE_PRESSURE_P])
        self.pub_pn = node.publisher(T.TOPICS[T.SLAVE_PRESSURE_N])
        self.pub_u = node.publisher(T.TOPICS[T.SLAVE_VALVE_CMD])
        self.pub_contact = node.publisher(T.TOPICS[T.SLAVE_CONTACT])
        self.pub_status = node.publisher(T.TOPICS[T.SLAVE_STATUS])
        set_realtime(rt, name)
        self.sub = node.subscribe(T.TOPICS[T.SLAVE_MASTER_STATE], self._on_master_state)
        self.sub_enable = node.subscribe(T.TOPICS[T.SLAVE_ENABLE], self._on_enable)
        self.start_mode = p.str("start", ("auto", "stdin"))
        self.gate = StartGate(self.start_mode, self._peers_ready)
        self._js = cdr.joint_state_serializer("slave", self.session)
        self._enable_requested = threading.Event()
        self._fp = cdr.fluid_pressure_serializer()

    def _peers_ready(self) -> bool:
        return self.sub.matched() > 0 and self.pub_state.matched() > 0

    def _on_master_state(self, data: bytes, received_ns: int) -> None:
        if self.side.receive_bytes(data, received_ns, self.session):
            self.delays.add(received_ns - self.side.remote.stamp_ns)

    def _on_enable(self, data: bytes, received_ns: int) -> None:
        """A re-enable counts only if it names this run's session (another run's operator cannot do it)."""
        try:
            session = cdr.deserialize(data, T.TOPICS[T.SLAVE_ENABLE].ros_type).data
        except cdr.CdrError:
            log(self.name, "malformed /slave/enable ignored")
            return
        if session == self.session:
            self._enable_requested.set()
        else:
            self.side.supervisor.state.enable_refused += 1
            log(self.name, f"/slave/enable for session {session!r} ignored (this run: {self.session!r})")

    def _stdin_commands(self) -> None:
        for line in sys.stdin:
            if line.split()[:1] == ["ENABLE"]:
                self._enable_requested.set()

    def run(self) -> int:
        """Wait for the start, run the loop, publish a last status; return the exit code."""
        return periodic_run(self.name, self.gate, self.stop, self.period_ns, self.duration_s, self._tick,
                            self._status, lambda: {"received": self.side.received, **self.delays.summary_ms()},
                            mode=lambda: self.side.mode)

    def _tick(self, k: int, now: int) -> None:
        """One control period: sample, publish, command the valve, advance the simulated plant."""
        sim_t = k * self.period_ns
        if k == 0 and self.start_mode == "stdin":  # after START the orchestrator may send ENABLE lines
            threading.Thread(target=self._stdin_commands, name="stdin", daemon=True).start()
        if self._enable_requested.is_set():
            self._enable_requested.clear()
            ok = self.side.supervisor.request_enable(now)
            log(self.name, f"re-enable {'accepted' if ok else 'refused'} in mode {self.side.mode}")
        s, applied = self.side.step(self.driver, now, sim_t)  # a driver fault: safe hold, s or applied None
        if s is not None:
            self.pub_state.publish(self._js(now, s.position_m, s.velocity_m_per_s, s.force_N))
            self.pub_pp.publish(self._fp(now, s.pressure_p_Pa))
            self.pub_pn.publish(self._fp(now, s.pressure_n_Pa))
            self.pub_contact.publish(cdr.serialize_bool(s.contact))
        if applied is not None:
            self.pub_u.publish(cdr.serialize_float64(applied))
        self.driver.advance(sim_t, sim_t + self.period_ns)

    def _status(self, now: int, clock: LoopClock, mode: str) -> None:
        """``mode``: the supervisor's (``running``, ``safe_hold``, ...), or ``stopped`` at the end."""
        self.pub_status.publish(status_message(now, self.name, mode, {
            **self.side.status_values(), "cycles": str(clock.k), "overruns": str(clock.overruns),
            "impacts": str(self.driver.impacts),
            **{k: f"{v:.3f}" for k, v in clock.stats_ms().items()}}))


def main(argv: list[str] | None = None) -> None:
    node_main(SlaveNode, "pneu_slave", argv, (PneuError,))


if __name__ == "__main__":
    main()
