"""Master node: runs the master half of the 4-channel law at the control rate.

``pneu_master [--ros-args -p NAME:=VALUE ...]`` (or ``python -m pneu_master.node``)

Each period it reads the master's driver (the simulated cylinder with the
operator's hand, :func:`pneu_sim.sides.master_driver`), publishes
``/master/state`` (stamped with the time the sample was taken), the chamber
pressures and the valve input actually applied, and computes that input from
its sensors and the latest ``/master/slave_state`` received.  Physics and
control live in :mod:`pneu_sim`; this file only wires them to topics.

Parameters: ``params_dir`` (model parameter files, default the project's
``params/``), ``gains`` (``sim``/``exp``), ``arch`` (``4ch``, ...),
``duration_s`` (0: until stopped), ``start`` (``auto``/``stdin``, see
:class:`pneu_msgs_py.node_runtime.StartGate`), ``expected_delay_s`` and
``session`` (as the slave's).  Without fresh slave samples the force feedback
fades out (mode ``remote_lost`` on ``/master/status``) and back in when they
return (:mod:`pneu_sim.safety`).
"""
from __future__ import annotations

import threading

from pneu_msgs_py import cdr, topics as T
from pneu_msgs_py.middleware import create_node
from pneu_msgs_py.node_runtime import DelayStats, LoopClock, Parameters, StartGate, node_main, \
    parse_ros_args, periodic_run, set_realtime, status_message

from pneu_sim.control import ARCHITECTURES
from pneu_sim.errors import PneuError
from pneu_sim.scenario import load_model
from pneu_sim.sides import build_side, open_driver


class MasterNode:
    """The master process: parameters, driver, controller side and topics."""

    def __init__(self, argv: list[str]) -> None:
        name, given, _rest = parse_ros_args(argv, "pneu_master")
        p = Parameters(name, given)
        p.declare({"params_dir": "", "gains": "sim", "arch": "4ch", "duration_s": 0.0, "start": "auto",
                   "rt_priority": 0, "expected_delay_s": 0.0, "session": "", "driver": "sim",
                   "driver_timeout_s": 0.005})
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
        self.driver, self.side = build_side(model, "master", p.str("gains", sorted(model.gain_sets)),
                                            p.str("arch", ARCHITECTURES),
                                            expected_delay_ns=int(round(p.float("expected_delay_s", 0.0, 60.0) * 1e9)),
                                            driver=open_driver(p.str("driver"), p.float("driver_timeout_s", 1e-4, 1.0),
                                                               model.valve.rated_input_V))
        self.driver.warm_up()
        self.stop = threading.Event()
        self.delays = DelayStats()
        node = create_node(name)
        self.node = node
        self.pub_state = node.publisher(T.TOPICS[T.MASTER_STATE])
        self.pub_pp = node.publisher(T.TOPICS[T.MASTER_PRESSURE_P])
        self.pub_pn = node.publisher(T.TOPICS[T.MASTER_PRESSURE_N])
        self.pub_u = node.publisher(T.TOPICS[T.MASTER_VALVE_CMD])
        self.pub_status = node.publisher(T.TOPICS[T.MASTER_STATUS])
        set_realtime(rt, name)
        self.sub = node.subscribe(T.TOPICS[T.MASTER_SLAVE_STATE], self._on_slave_state)
        self.gate = StartGate(p.str("start", ("auto", "stdin")), self._peers_ready)
        self._js = cdr.joint_state_serializer("master", self.session)
        self._fp = cdr.fluid_pressure_serializer()

    def _peers_ready(self) -> bool:
        return self.sub.matched() > 0 and self.pub_state.matched() > 0

    def _on_slave_state(self, data: bytes, received_ns: int) -> None:
        if self.side.receive_bytes(data, received_ns, self.session):
            self.delays.add(received_ns - self.side.remote.stamp_ns)

    def run(self) -> int:
        """Wait for the start, run the loop, publish a last status; return the exit code."""
        return periodic_run(self.name, self.gate, self.stop, self.period_ns, self.duration_s, self._tick,
                            self._status, lambda: {"received": self.side.received, **self.delays.summary_ms()},
                            mode=lambda: self.side.mode)

    def _tick(self, k: int, now: int) -> None:
        """One control period: sample, publish, command the valve, advance the simulated plant."""
        sim_t = k * self.period_ns
        s, applied = self.side.step(self.driver, now, sim_t)  # a driver fault: safe hold, s or applied None
        if s is not None:
            self.pub_state.publish(self._js(now, s.position_m, s.velocity_m_per_s, s.force_N))
            self.pub_pp.publish(self._fp(now, s.pressure_p_Pa))
            self.pub_pn.publish(self._fp(now, s.pressure_n_Pa))
        if applied is not None:
            self.pub_u.publish(cdr.serialize_float64(applied))
        self.driver.advance(sim_t, sim_t + self.period_ns)

    def _status(self, now: int, clock: LoopClock, mode: str) -> None:
        """``mode``: the supervisor's (``running``, ``safe_hold``, ...), or ``stopped`` at the end."""
        self.pub_status.publish(status_message(now, self.name, mode, {
            **self.side.status_values(), "cycles": str(clock.k), "overruns": str(clock.overruns),
            **{k: f"{v:.3f}" for k, v in clock.stats_ms().items()}}))


def main(argv: list[str] | None = None) -> None:
    node_main(MasterNode, "pneu_master", argv, (PneuError,))


if __name__ == "__main__":
    main()
