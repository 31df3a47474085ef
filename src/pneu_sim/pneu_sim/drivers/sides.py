"""One side of the teleoperator: its driver and its half of the 4-channel law.

Used unchanged by the in-process simulator and by the master and slave nodes,
so both run the same model and controller code.  A *driver* is anything with
``read(t_ns) -> Sensors``, ``write(u_V) -> applied_V`` and, for simulated
plants, ``advance(t0_ns, t1_ns)`` (:class:`~pneu_sim.drivers.sim_plant.SimulatedCylinder`).
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

from pneu_msgs_py import cdr
from pneu_msgs_py.msg import JointState
from pneu_sim.config.loader import Model
from pneu_sim.config.record import scenario_yaml
from pneu_sim.config.scenario import Scenario, hand_motion
from pneu_sim.control.law import Remote, SampleLayout, build_law, law_record
from pneu_sim.control.safety import Supervisor, remote_from_joint_state, supervisor_for
from pneu_sim.drivers.driver import DriverFault, Sensors
from pneu_sim.drivers.plants import plant_for
from pneu_sim.drivers.sim_plant import SimulatedCylinder, simulated_cylinder
from pneu_sim.model.rig import (
    ROLES,
)

DRIVER_RETRY_S = 0.1
"""After a driver fault, the driver is tried again at most this often, s."""


class ControlSide:
    """Latest accepted sample from the other side, the supervisor, and the local valve command.

    Parameters
    ----------
    role : str
        ``master`` or ``slave``.
    supervisor : pneu_sim.control.safety.Supervisor
        Sample checks, watchdog, modes and the law of each mode.
    rest_position_m : float
        Until the first sample arrives the other side is taken at rest there
        (both devices start at rest at the same position).
    attempt_clock_ns : callable, optional
        Clock (ns) that times a failed driver attempt, whose duration is added
        to the retry interval: the wall clock in a node; the in-process
        simulator passes a constant, so that its runs stay deterministic.
    """

    def __init__(self, role: str, supervisor: Supervisor, rest_position_m: float, *,
                 attempt_clock_ns: Callable[[], int] = time.monotonic_ns) -> None:
        if role not in ROLES:
            raise ValueError(f"role must be one of {ROLES}")
        self.role = role
        self.supervisor = supervisor
        self.layout = supervisor.law.layout
        """What the law's samples carry beyond the device's (:class:`pneu_sim.control.law.SampleLayout`)."""
        self._extras = (0.0,) * len(self.layout.values)
        self.remote = Remote(0, rest_position_m, 0.0, 0.0, self._extras)
        self.received = 0
        self.last_position_m = rest_position_m
        self._driver_retry_ns: int | None = None
        self._clock_ns = attempt_clock_ns
        self._began_ns = 0
        self._applied_after_fault: float | None = None
        self._reader_session: str | None = None
        self._reader: Callable[[bytes], Remote | None] | None = None

    @property
    def mode(self) -> str:
        return self.supervisor.mode

    @property
    def gains(self):
        """The controller gains (the supervisor's)."""
        return self.supervisor.gains

    def status_values(self) -> dict[str, str]:
        """The supervisor's status values (its ``mode`` goes in the status's own field) and the samples received."""
        values = self.supervisor.status_values()
        del values["mode"]
        return {**values, "received": str(self.received)}

    def receive(self, remote: Remote, now_ns: int) -> bool:
        """Offer a sample from the other side at local time ``now_ns``; True if accepted.

        Only a sample newer than the one in use is accepted (see :mod:`pneu_sim.control.safety`).
        """
        if not self.supervisor.accept(remote.position_m, remote.velocity_m_per_s, remote.force_N,
                                      remote.stamp_ns, now_ns):
            return False
        self.remote = remote
        self.received += 1
        return True

    @property
    def peer(self) -> str:
        """The other side's role: the joint name of its samples."""
        return "slave" if self.role == "master" else "master"

    def receive_bytes(self, data: bytes, now_ns: int, session: str) -> bool:
        """Offer the CDR bytes of a JointState as the middleware delivered them (the nodes' input path).

        Bytes laid out exactly as the peer's serializer makes them (its joints, this session) are read in one
        ``struct.unpack`` (:func:`sample_reader`); anything else goes through the general decoder, which names
        what is wrong.
        """
        reader = self._reader
        if reader is None or session != self._reader_session:
            reader = self._reader = sample_reader(self.layout, self.peer, session)
            self._reader_session = session
        got = reader(data)
        if got is not None:
            return self.receive(got, now_ns)
        try:
            msg = cdr.deserialize(data, JointState.ROS_TYPE)
        except (cdr.CdrError, ValueError, OverflowError):
            self.supervisor.reject("malformed")
            return False
        return self.receive_joint_state(msg, now_ns, session)

    def receive_joint_state(self, msg, now_ns: int, session: str) -> bool:
        """Offer a decoded JointState from the other side (checked for its length and peer first)."""
        got = remote_from_joint_state(msg, self.peer, session, self.layout)
        if isinstance(got, str):
            self.supervisor.reject(got)
            return False
        return self.receive(got, now_ns)

    def command(self, local: Sensors, now_ns: int) -> float:
        """Valve input (V, saturated) from the local sensors and the latest accepted remote sample."""
        self.last_position_m = local.position_m
        return self.supervisor.command(now_ns, local.position_m, local.force_N, self.remote, local.velocity_m_per_s)

    def sample(self, stamp_ns: int, s: Sensors) -> Remote:
        """The state sample this side publishes for the reading ``s``, stamped ``stamp_ns``, with the values its
        law adds (:meth:`pneu_sim.control.law.ControlLaw.outgoing`, ``tdpa``: its energies) as they are when it
        is taken (before the period's command)."""
        return Remote(stamp_ns, s.position_m, s.velocity_m_per_s, s.force_N, self.supervisor.law.outgoing())

    def sample_serializer(self, session: str = "") -> Callable[[Remote], bytes]:
        """The CDR of this side's samples (``/<role>/state``, and the other side's ``/<peer>/<role>_state``):
        :func:`sample_serializer` of the law's layout.  The one choice of serializer, for the nodes and the
        in-process simulator."""
        return sample_serializer(self.layout, self.role, session)

    def step(self, driver, now_ns: int, sim_t_ns: int,
             after_read: Callable[[Sensors], None] | None = None) -> tuple[Sensors | None, float | None]:
        """One control period of a node: read the driver, command, write; ``(sensors, applied_V)``.

        :meth:`read`, then ``after_read(sensors)`` if given and the reading
        came, then :meth:`act`.  A node publishes its state in ``after_read``
        (the sample goes out before the command is computed) and takes the
        other side's samples; the in-process simulator calls :meth:`read` and
        :meth:`act` itself, both sides' reads before both sides' commands,
        with its delay lines in between.
        """
        s = self.read(driver, now_ns, sim_t_ns)
        if s is not None and after_read is not None:
            after_read(s)
        return s, self.act(driver, s, now_ns)

    def read(self, driver, now_ns: int, sim_t_ns: int) -> Sensors | None:
        """The period's first half: the driver's reading at ``sim_t_ns``, or None.

        A :class:`pneu_sim.drivers.driver.DriverFault` (or a non-finite reading) puts
        the side in safe hold (reason ``driver: ...``) and, best effort, the
        valve at 0 V; the reading is None.  After a fault the driver is tried
        again only every ``DRIVER_RETRY_S`` (a dead board would otherwise cost
        its timeout every period); in between nothing is read or written (the
        board's own watchdog holds its valve at null) and the reading is None.
        """
        self._applied_after_fault = None
        if self._driver_retry_ns is not None and now_ns < self._driver_retry_ns:
            return None
        self._driver_retry_ns = None
        self._began_ns = self._clock_ns()  # a failed attempt's own duration is added to the retry time
        try:
            s = driver.read(sim_t_ns)
            if not (math.isfinite(s.position_m) and math.isfinite(s.velocity_m_per_s) and math.isfinite(s.force_N)):
                raise DriverFault("garbage: non-finite reading")
        except DriverFault as exc:
            self.supervisor.fault(now_ns, self.last_position_m, f"driver: {exc}")
            try:
                self._applied_after_fault = driver.write(0.0)
            except DriverFault:
                pass
            finally:
                self._retry_after_fault(now_ns)
            return None
        return s

    def act(self, driver, s: Sensors | None, now_ns: int) -> float | None:
        """The period's second half: command from the reading ``s`` and the latest remote sample, and write it.

        Returns the input the driver applied (V), or None when nothing was
        written; without a reading (``s`` None) the 0 V written after a read
        fault, if that write succeeded.  A fault on the write puts the side in
        safe hold as in :meth:`read`.
        """
        if s is None:
            return self._applied_after_fault
        u = self.command(s, now_ns)
        try:
            return driver.write(u)
        except DriverFault as exc:
            self.supervisor.fault(now_ns, s.position_m, f"driver: {exc}")
            self._retry_after_fault(now_ns)
            return None

    def _retry_after_fault(self, now_ns: int) -> None:
        self._driver_retry_ns = now_ns + (self._clock_ns() - self._began_ns) + int(DRIVER_RETRY_S * 1e9)


def sample_serializer(layout: SampleLayout, role: str, session: str = "") -> Callable[[Remote], bytes]:
    """The CDR bytes of ``role``'s samples under a law's ``layout``: one joint, the device's
    (:func:`pneu_msgs_py.cdr.joint_state_serializer`); with extra joints (``tdpa``) every joint, each extra one
    carrying the law's values in the slots the layout names, 0 elsewhere
    (:func:`pneu_msgs_py.cdr.joint_states_serializer`)."""
    if not layout.joints:
        one = cdr.joint_state_serializer(role, session)

        def one_joint(r: Remote) -> bytes:
            return one(r.stamp_ns, r.position_m, r.velocity_m_per_s, r.force_N)

        return one_joint
    many = cdr.joint_states_serializer(layout.names(role), session)
    slots = layout.slots()

    def joints(r: Remote) -> bytes:
        x = r.extras
        arrays = [[r.position_m], [r.velocity_m_per_s], [r.force_N]]
        for joint in slots:
            for array, index in zip(arrays, joint):
                array.append(0.0 if index is None else x[index])
        return many(r.stamp_ns, *arrays)

    return joints


def sample_reader(layout: SampleLayout, peer: str, session: str = "") -> Callable[[bytes], Remote | None]:
    """The fast reader of ``peer``'s samples under ``layout`` (the inverse of :func:`sample_serializer`): a
    :class:`~pneu_sim.control.law.Remote` for bytes laid out exactly so, None for anything else."""
    if not layout.joints:
        one = cdr.joint_state_reader(peer, session)

        def one_joint(data: bytes) -> Remote | None:
            got = one(data)
            return None if got is None else Remote(*got)

        return one_joint
    many = cdr.joint_states_reader(layout.names(peer), session)
    slots = layout.slots()
    size = len(layout.values)

    def joints(data: bytes) -> Remote | None:
        got = many(data)
        if got is None:
            return None
        stamp, positions, velocities, efforts = got
        extras = [0.0] * size
        for k, joint in enumerate(slots, start=1):
            for array, index in zip((positions, velocities, efforts), joint):
                if index is not None:
                    extras[index] = array[k]
        return Remote(stamp, positions[0], velocities[0], efforts[0], tuple(extras))

    return joints


def side_driver(model: Model, role: str, scenario: Scenario) -> SimulatedCylinder:
    """The simulated cylinder of side ``role`` in ``scenario``: the master with the operator's hand on its rod,
    the slave in front of the scenario's environment, both where its motion starts, of its plant (with its hoses,
    supply and, on the rig, the sensors' noise drawn from its seed: :mod:`pneu_sim.drivers.plants`)."""
    start, reference = hand_motion(model, scenario.environment, scenario.motion)
    if role == "master":
        return simulated_cylinder(model, "master", start, scenario, hand=model.hand, reference=reference)
    return simulated_cylinder(model, "slave", start, scenario, environment=model.environments[scenario.environment])


def open_driver(spec: str, timeout_s: float = 0.005, saturation_V: float = 10.0):
    """The driver a node's ``driver`` parameter names: ``sim`` (None: the simulated cylinder) or ``serial:PORT``.

    Raises
    ------
    pneu_sim.base.errors.ScenarioError
        An unknown kind, or a port that cannot be opened (naming ``driver``).
    """
    from pneu_sim.base.errors import ScenarioError

    if spec == "sim":
        return None
    if spec.startswith("serial:") and len(spec) > 7:
        from pneu_sim.drivers.driver import DriverFault, SerialBoardDriver

        try:
            drv = SerialBoardDriver(spec[7:], timeout_s, saturation_V=saturation_V)
            drv.warm_up()
        except (OSError, DriverFault, ValueError) as exc:
            raise ScenarioError("driver", f"{spec}: {exc}") from None
        except Exception as exc:  # serial.SerialException is not an OSError in every pyserial version
            raise ScenarioError("driver", f"{spec}: {exc}") from None
        return drv
    raise ScenarioError("driver", f"{spec!r}: choose sim or serial:PORT")


def run_record(scenario: Scenario, model: Model) -> str:
    """The ``/scenario`` record of a run (:func:`pneu_sim.config.record.scenario_yaml`): the scenario, the model,
    and what its law and its plant record of themselves (the law's gains and parameter section, the rig's
    parameters).  Checks the architecture and the gain set on the way (the commands call it before anything
    starts)."""
    parts = {**law_record(model, scenario.architecture, scenario.gains), **plant_for(model, scenario).record()}
    return scenario_yaml(scenario, model, parts)


def build_side(model: Model, role: str, scenario: Scenario, *, driver: SimulatedCylinder | None = None,
               rest_position_m: float | None = None, expected_delay_ns: int | None = None,
               attempt_clock_ns: Callable[[], int] = time.monotonic_ns) -> tuple[SimulatedCylinder, ControlSide]:
    """The simulated driver and the controller side of ``role`` in ``scenario``, as a node or the simulator runs
    them: the driver :func:`side_driver` makes, the law the scenario names (``architecture``, ``gains``;
    :func:`pneu_sim.control.law.build_law`, with the velocity noise of its plant) under the side's supervisor.

    ``driver`` replaces the scenario's simulated cylinder (a test rig's, with its own load); ``rest_position_m``
    (default: the start of the scenario's motion) is where the controller takes the other side before its first
    sample; ``expected_delay_ns`` (default: the scenario's) the one-way delay the channel is set to (the
    supervisor's stale limit and start-up grace).  ``attempt_clock_ns`` as in :class:`ControlSide`.

    Raises
    ------
    pneu_sim.base.errors.ScenarioError
        An unknown gain set (naming ``--gains``), or a hose too long for the model's integration step (naming
        ``--hose``).
    """
    from pneu_sim.base.errors import ScenarioError
    from pneu_sim.model.lines import loss_rate_problem

    length = scenario.side_hose_m(role)
    if length is not None and length > 0.0:
        line = dataclasses.replace(model.lines.p, length_m=float(length))
        problem = loss_rate_problem(line, model.lines.gas, model.cylinder, model.period_ns / 1e9 / model.substeps)
        if problem:
            raise ScenarioError("--hose", problem)
    period_s = model.period_ns / 1e9
    noise = plant_for(model, scenario).velocity_noise_m_per_s(period_s)
    law = build_law(scenario.architecture, role, model, scenario.gains, velocity_noise_m_per_s=noise)
    if driver is None:
        driver = side_driver(model, role, scenario)
    delay = scenario.expected_delay_ns if expected_delay_ns is None else expected_delay_ns
    sup = supervisor_for(role, law, model.safety, model.cylinder.stroke_m, model.force_gain_N_per_V, delay)
    rest = hand_motion(model, scenario.environment, scenario.motion)[0] if rest_position_m is None else rest_position_m
    return driver, ControlSide(role, sup, rest, attempt_clock_ns=attempt_clock_ns)
