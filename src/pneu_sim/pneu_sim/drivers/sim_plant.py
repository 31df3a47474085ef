"""Simulated cylinder driver: the plant model behind the hardware-driver interface.

A node (or the in-process simulator) talks to its cylinder through four
calls: :meth:`read` the sensors, :meth:`write` a valve voltage, and, for a
simulation only, :meth:`advance` time.  :class:`SimulatedCylinder` implements
them with :mod:`pneu_sim.model.kernel`: the master's simulated cylinder carries the
hand (Eq. 17) on its rod, the slave's touches the environment (Eq. 18).

The real rig's additions are options of the same class: hoses
between the valve ports and the chambers (:mod:`pneu_sim.model.lines`), friction
with stiction (:mod:`pneu_sim.model.friction`), leakage (:mod:`pneu_sim.model.leakage`)
and the servovalve's spool lag (:mod:`pneu_sim.model.spool`) in the kernel, the
board's one-period I/O delay here, and the rig's sensor chain on the read side
(:mod:`pneu_sim.model.rig_sensors`: the controller then sees a noisy, quantized
LVDT position, a velocity from filtered differentiation and a force with
noise and offset, never the model's exact state).  Without them it is the
paper's model, bit for bit.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from pneu_sim.drivers.driver import Sensors
from pneu_sim.drivers.plants import plant_for
from pneu_sim.model import kernel
from pneu_sim.model.environment import EnvironmentParams
from pneu_sim.model.friction import FrictionParams
from pneu_sim.model.hand import HandParams
from pneu_sim.model.leakage import LeakageParams, pack_leakage
from pneu_sim.model.lines import Lines, line_initial_state, line_state_size, pack_line
from pneu_sim.model.plant import CylinderParams
from pneu_sim.model.rig_sensors import RigSensors, SensorParams
from pneu_sim.model.spool import ValveDynamics
from pneu_sim.model.substeps import RK4_STEP_LIMIT, mechanical_elements, required_substeps
from pneu_sim.model.valve import ValvePolynomial, balance_pressure

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model
    from pneu_sim.config.scenario import Scenario

NS_PER_S = 1_000_000_000


def pack_cylinder(p: CylinderParams) -> np.ndarray:
    """``[krT, k, S, V0, l, b, M]`` for the kernel."""
    return np.array([p.krT, p.polytropic_index, p.piston_area_m2, p.dead_volume_m3, p.stroke_m,
                     p.viscous_friction_Ns_per_m, p.mass_kg], dtype=np.float64)


Reference = Callable[[float], tuple[float, float]]
"""``r(t_s) -> (position_m, velocity_m_per_s)`` of the load's reference."""


class SimulatedCylinder:
    """A cylinder with its servovalve and, optionally, a hand or an environment.

    Parameters
    ----------
    cylinder : CylinderParams
    valve : ValvePolynomial
        Eq. (4) fit used for both chambers.
    start_m : float
        Initial position (at rest, chambers at the valve's balance pressure).
    hand : HandParams, optional
        Hand on the rod (master).
    reference : callable, optional
        Intended motion ``y_h(t)`` of the hand; required with ``hand``.
    environment : EnvironmentParams, optional
        Environment in front of the rod (slave); None or a free one: nothing.
    substeps : int
        RK4 substeps per :meth:`advance` call.
    load_reaction : bool
        With a load on a slave: the force sensor reads the rod's force on the
        load (the ``f_e`` convention) instead of the load's force on the rod.
        Used by the transparency rig, where the environment is a shaker
        coupled to the rod through ``hand``'s spring and damper.
    friction : FrictionParams, optional
        Friction of the moving body, LuGre or Stribeck + Karnopp (on top of the plant's ``b``).
    leakage : LeakageParams, optional
        Clearance leakage across the piston and to atmosphere.
    lines : Lines, optional
        Hoses between the valve ports and the chambers (length 0: none).
    sensors : SensorParams, optional
        The rig's sensor chain: :meth:`read` gives its readings instead of the state.
    valve_dynamics : ValveDynamics, optional
        The spool's lag (in the kernel) and the board's I/O delay (with one period, the voltage
        written before an :meth:`advance` reaches the valve in the next one: one advance is one
        control period for the in-process simulator and the nodes' simulated drivers; a driver that
        advances in smaller steps delays by one of those); None: the paper's static valve.
    seed : int or numpy.random.SeedSequence, optional
        Seed of the sensor noise (required with ``sensors``).
    period_s : float, optional
        The period :meth:`advance` is called with, s: the hoses' RK4 substep
        (``period_s / substeps``) and the sensors' sample period; required
        with a hose or sensors.
    """

    def __init__(self, cylinder: CylinderParams, valve: ValvePolynomial, start_m: float, *,
                 hand: HandParams | None = None, reference: Reference | None = None,
                 environment: EnvironmentParams | None = None, substeps: int = 4,
                 load_reaction: bool = False, friction: FrictionParams | None = None,
                 leakage: LeakageParams | None = None, lines: Lines | None = None,
                 sensors: SensorParams | None = None, seed: int | np.random.SeedSequence | None = None,
                 period_s: float | None = None, valve_dynamics: ValveDynamics | None = None) -> None:
        if hand is not None and reference is None:
            raise ValueError("a hand needs its intended motion (reference)")
        if load_reaction and hand is None:
            raise ValueError("load_reaction needs a load (hand)")
        if not 0.0 <= start_m <= cylinder.stroke_m:
            raise ValueError(f"start position {start_m} m outside the stroke [0, {cylinder.stroke_m}]")
        if substeps < 1:
            raise ValueError("substeps must be >= 1")
        hosed = lines is not None and (lines.p.length_m > 0.0 or lines.n.length_m > 0.0)
        if (hosed or sensors is not None) and not (period_s is not None and period_s > 0.0):
            raise ValueError("a hose or the rig's sensors need the period (period_s > 0)")
        if sensors is not None and seed is None:
            raise ValueError("the rig's sensors need a seed")
        self._cyl = pack_cylinder(cylinder)
        self._poly = valve.packed()
        self._saturation = valve.rated_input_V
        self._has_hand = hand is not None
        self._load_sign = -1.0 if load_reaction else 1.0
        self._load = np.array([hand.mass_kg, hand.damping_Ns_per_m, hand.stiffness_N_per_m]
                              if hand is not None else [0.0, 0.0, 0.0], dtype=np.float64)
        env = environment if environment is not None else EnvironmentParams(1.0, 0.0, 0.0, 0.0)
        self._env = env.packed()
        if not env.is_free and start_m > env.contact_position_m:
            raise ValueError("start position is inside the environment")
        self._reference = reference if reference is not None else (lambda t: (0.0, 0.0))
        self._substeps = substeps
        self._fastest_per_s = max([r for _n, r in mechanical_elements(cylinder, hand, environment, friction)],
                                  default=0.0)
        """The fastest mechanical rate, 1/s: :meth:`advance` takes more substeps than ``substeps`` where an
        interval needs them (:func:`required_substeps`), so a light, stiff obstacle never blows up."""
        if period_s is not None:
            substeps = max(substeps, required_substeps(period_s, cylinder, hand, environment, friction)[0])
        p0 = balance_pressure(valve, 0.0, cylinder.exhaust_pressure_Pa * 0.5,
                              cylinder.supply_pressure_Pa * 1.5)
        line_p = line_n = None
        if lines is not None:
            h = period_s / substeps if period_s is not None else None
            line_p = pack_line(lines.p, lines.gas, cylinder, h)
            line_n = pack_line(lines.n, lines.gas, cylinder, h)
        self._rig = kernel.pack_rig(friction.packed() if friction is not None else None,
                                    pack_leakage(leakage, cylinder) if leakage is not None else None,
                                    line_p, line_n,
                                    valve_dynamics.packed() if valve_dynamics is not None else None)
        self.line_segments = (int(self._rig[kernel.R_LINE_P]), int(self._rig[kernel.R_LINE_N]))
        """Segments of the hoses of chambers P and N (0: no hose, or reduced to its volume)."""
        self._x = kernel.new_state(p0, p0, start_m, env.contact_position_m, kernel.rig_state_size(self._rig))
        base = kernel.STATE_SIZE
        if line_p is not None and line_n is not None:
            np_ = line_state_size(line_p)
            nn = line_state_size(line_n)
            self._x[base:base + np_] = line_initial_state(line_p, p0)
            self._x[base + np_:base + np_ + nn] = line_initial_state(line_n, p0)
        if kernel.has_bristles(self._rig):  # bristles relaxed, anchored where the rod starts
            self._x[kernel.friction_offset(self._rig) + 1] = start_m
        self._work = kernel.new_work(self._x.size)
        self._sensors = None
        if sensors is not None and period_s is not None and seed is not None:  # both checked above
            self._sensors = RigSensors(sensors, period_s, seed)
        self._last_read: Sensors | None = None
        self._ref = np.zeros(4)
        self._u = 0.0
        self._io_delay = valve_dynamics is not None and valve_dynamics.io_delay_periods == 1
        self._u_valve = 0.0
        """The voltage the valve receives during the next :meth:`advance`: ``_u``, or with the I/O delay the one
        written before the previous advance."""
        self._enabled = True
        self.impacts = 0

    def warm_up(self) -> None:
        """Compile (or load from cache) the kernel now, on a scratch copy of the state.

        Nodes call it before their real-time loop starts, so that the first
        control period does not pay the JIT's start-up.
        """
        x = self._x.copy()
        kernel.sensed_force(x, 0.0, 0.0, self._cyl, self._load, self._env, self._rig)
        kernel.advance_rig(x, 0.0, 1e-4, 1, np.zeros(4), self._cyl, self._poly, self._load, self._env,
                           self._rig, kernel.new_work(x.size))

    @property
    def state(self) -> np.ndarray:
        """Copy of the kernel state ``[P_p, P_n, v, y, y_e, v_e, contact, hose states..., (z_0, y_0), (s)]``."""
        return self._x.copy()

    def write(self, u_V: float) -> float:
        """Set the valve input; returns the voltage actually applied (saturated; 0 while disabled), V."""
        lim = self._saturation
        if not self._enabled:
            self._u = 0.0
            return 0.0
        self._u = lim if u_V > lim else (-lim if u_V < -lim else float(u_V))
        return self._u

    @property
    def applied_V(self) -> float:
        """The valve input written (saturated; 0 while disabled), V.  With the I/O delay the valve receives it
        one period later."""
        return self._u

    def enable(self) -> None:
        """Valve amplifier on (the default)."""
        self._enabled = True

    def disable(self) -> None:
        """Valve amplifier off: the valve sits at 0 V (null) whatever is written."""
        self._enabled = False
        self._u = 0.0
        self._u_valve = 0.0

    def read(self, t_ns: int) -> Sensors:
        """Sensor sample at time ``t_ns`` (the state must be at that time).

        With the rig's sensors, position, velocity and force are their
        readings (one sample of the chain per distinct ``t_ns``: reading the
        same instant again gives the same sample); the chamber pressures and
        the contact flag are the model's.
        """
        last = self._last_read
        if self._sensors is not None and last is not None and last.stamp_ns == t_ns:
            return last
        r, dr = self._reference(t_ns / NS_PER_S)
        f_load, f_env = kernel.sensed_force(self._x, r, dr, self._cyl, self._load, self._env, self._rig)
        x = self._x
        force = self._load_sign * f_load if self._has_hand else f_env
        if self._sensors is None:
            return Sensors(t_ns, float(x[3]), float(x[2]), float(force), float(x[0]), float(x[1]),
                           bool(x[6] > 0.5))
        m = self._sensors.measure(float(x[3]), float(force))
        self._last_read = Sensors(t_ns, m.position_m, m.velocity_m_per_s, m.force_N, float(x[0]),
                                  float(x[1]), bool(x[6] > 0.5))
        return self._last_read

    def advance(self, t0_ns: int, t1_ns: int) -> None:
        """Integrate from ``t0_ns`` to ``t1_ns`` with the input held."""
        t0, t1 = t0_ns / NS_PER_S, t1_ns / NS_PER_S
        ref = self._ref
        ref[0], ref[1] = self._reference(t0)
        ref[2], ref[3] = self._reference(t1)
        dt = t1 - t0
        n = self._substeps
        if dt * self._fastest_per_s > n * RK4_STEP_LIMIT:
            n = math.ceil(dt * self._fastest_per_s / RK4_STEP_LIMIT)
        u = self._u
        if self._io_delay:
            u, self._u_valve = self._u_valve, self._u
        self.impacts += kernel.advance_rig(self._x, u, dt, n, ref, self._cyl,
                                           self._poly, self._load, self._env, self._rig, self._work)


def simulated_cylinder(model: Model, role: str, start_m: float, scenario: Scenario, *,
                       hand: HandParams | None = None, reference: Reference | None = None,
                       environment: EnvironmentParams | None = None) -> SimulatedCylinder:
    """The simulated cylinder of ``role`` in ``scenario``: the one place one is assembled from a model.

    The model's cylinder and valve characteristic at the scenario's supply
    (:meth:`pneu_sim.config.loader.Model.plant_parts`), its substeps, the scenario's plant's options for
    ``role`` (its hoses, and for ``rig`` friction, leakage, valve dynamics and sensors drawing from the
    scenario's seed: :meth:`pneu_sim.drivers.plants.Plant.cylinder_options`), and its load:
    ``hand`` and ``reference``, or ``environment`` (as :class:`SimulatedCylinder`).
    (Test rigs with their own loads, the transparency experiment's for one,
    construct :class:`SimulatedCylinder` themselves.)
    """
    return SimulatedCylinder(*model.plant_parts(scenario.supply_Pa), start_m, substeps=model.substeps,
                             hand=hand, reference=reference, environment=environment,
                             **plant_for(model, scenario).cylinder_options(role))

