"""Scenarios: what the user asks for (environment, delay, ...) and the model they run on.

A :class:`Scenario` holds the run's choices, validated with errors that name
the command-line argument; :class:`Model` holds every parameter read from the
parameter files.  Both the in-process simulator and the orchestrator take
their options from :func:`add_arguments`, so the two accept the same ones.
"""
from __future__ import annotations

import argparse
import dataclasses
import functools
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pneu_sim.base.errors import ParameterError, ScenarioError
from pneu_sim.control.delay import ORDER_POLICIES, ChannelParams
from pneu_sim.control.four_channel import ARCHITECTURES, PASSIVITY_ARCHITECTURES, FourChannelGains, GainSet
from pneu_sim.control.safety import SafetyParams
from pneu_sim.control.tdpa import PassivityParams
from pneu_sim.model.environment import ENVIRONMENTS, EnvironmentParams
from pneu_sim.model.equilibrium import static_force_gain
from pneu_sim.model.hand import HandParams, IntendedMotion, PressAndHold
from pneu_sim.model.lines import Lines, load_lines, loss_rate_problem
from pneu_sim.model.params import build_section, load, params_dir, read_parameter_file, section
from pneu_sim.model.plant import CylinderParams
from pneu_sim.model.rig import (
    MAX_HOSE_M,
    PLANTS,
    ROLES,
    SENSOR_SEED_KEYS,
    HoseLengths,
    RigParams,
    check_hose,
    check_supply,
    hoses,
    load_rig,
    side_hose,
    valve_at,
)
from pneu_sim.model.substeps import MAX_SUBSTEPS, required_substeps
from pneu_sim.model.valve import ValvePolynomial

NS_PER_S = 1_000_000_000

MOTIONS = ("cycle", "press-hold")
"""The operator's intended motions: ``cycle`` (``hand.yaml``'s cosine push to the obstacle and back,
Eq. 17) or ``press-hold`` (both sides start at rest ``APPROACH_M`` before the obstacle; the hand presses
until ``PRESS_FORCE_N`` would be held and stays there: the slave stays in contact to the end)."""
APPROACH_M = 0.005
"""A press-hold run starts this far before the obstacle, m."""
PRESS_FORCE_N = 3.0
"""The force a press-hold run's hand holds on the obstacle (through its spring in series with it), N."""
RISE_S = 1.0
"""The press-hold hand's half-cosine rise to its target, s."""


@dataclass(frozen=True)
class Scenario:
    """The user's choices for one run.

    Attributes
    ----------
    environment : str
        ``free``, ``soft`` or ``stiff``.
    delay_s : float
        One-way transmission delay, s.
    jitter_s : float
        Standard deviation of the delay jitter, s.
    loss : float
        Probability of losing a sample, in [0, 1).
    gains : str
        Gain set name in ``params/control.yaml`` (``sim``, ``exp``).
    architecture : str
        ``4ch``, ``peb`` or ``dfr``.
    duration_s : float
        Length of the run, s.
    seed : int
        Seed of the channel's random draws.
    order : str
        Channel order policy (``fifo`` or ``latest``).
    outage : (float, float), optional
        ``(start_s, length_s)``: the channel drops every sample sent in that
        window, both directions (a cut link).
    enable_at : tuple of float
        Times (s from the start) at which the operator asks the slave to leave
        safe hold (``/slave/enable``).
    plant : str
        ``paper`` (the paper's model) or ``rig`` (with the real rig's friction,
        leakage and sensors, ``params/rig.yaml``); see :mod:`pneu_sim.model.rig`.
    hose_m : float, optional
        Length of both sides' hoses between valves and chambers, m; None: the
        lengths of ``params/lines.yaml`` (0 there: no hose).
    hose_master_m, hose_slave_m : float, optional
        One side's hose length, m, instead of ``hose_m`` (the MRI
        installation: hoses on the slave only, ``hose_slave_m=5``,
        ``hose_master_m=0``); None: ``hose_m``.
    supply_Pa : float, optional
        Supply pressure of both sides, Pa absolute, with the valve refitted
        at it (:meth:`Model.plant_parts`; the paper's rig: 3e5);
        None: ``plant.yaml``'s.
    motion : str
        The operator's intended motion, one of :data:`MOTIONS` (``press-hold``
        needs the soft or stiff environment).
    """

    environment: str
    delay_s: float
    jitter_s: float = 0.0
    loss: float = 0.0
    gains: str = "sim"
    architecture: str = "4ch"
    duration_s: float = 10.0
    seed: int = 0
    order: str = "fifo"
    outage: tuple[float, float] | None = None
    enable_at: tuple[float, ...] = ()
    plant: str = "paper"
    hose_m: float | None = None
    hose_master_m: float | None = None
    hose_slave_m: float | None = None
    supply_Pa: float | None = None
    motion: str = "cycle"

    def __post_init__(self) -> None:
        if self.environment not in ENVIRONMENTS:
            raise ScenarioError("ENV", f"unknown environment {self.environment!r}; "
                                f"choose one of {', '.join(ENVIRONMENTS)}")
        _nonneg("DELAY", self.delay_s)
        if self.delay_s > 10.0:
            raise ScenarioError("DELAY", f"{self.delay_s} s is longer than 10 s")
        _nonneg("--jitter", self.jitter_s)
        if not (isinstance(self.loss, (int, float)) and 0.0 <= self.loss < 1.0):
            raise ScenarioError("--loss", f"must be in [0, 1), got {self.loss!r}")
        if self.architecture not in ARCHITECTURES:
            raise ScenarioError("--arch", f"unknown architecture {self.architecture!r}; "
                                f"choose one of {', '.join(ARCHITECTURES)}")
        if not (math.isfinite(self.duration_s) and 0.0 < self.duration_s <= 3600.0):
            raise ScenarioError("--duration", f"must be in (0, 3600] s, got {self.duration_s!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ScenarioError("--seed", f"must be an integer >= 0, got {self.seed!r}")
        if self.order not in ORDER_POLICIES:
            raise ScenarioError("--order", f"choose one of {', '.join(ORDER_POLICIES)}")
        if self.outage is not None:
            start, length = self.outage
            if not (math.isfinite(start) and math.isfinite(length) and start >= 0.0 and length > 0.0):
                raise ScenarioError("--outage", f"START must be >= 0 and LENGTH > 0 s, got {start!r}:{length!r}")
        if not all(math.isfinite(t) and 0.0 <= t <= self.duration_s for t in self.enable_at):
            raise ScenarioError("--enable-at", f"each time must be in [0, duration], got {self.enable_at!r}")
        if self.plant not in PLANTS:
            raise ScenarioError("--plant", f"unknown plant {self.plant!r}; choose one of {', '.join(PLANTS)}")
        for option, value in (("--hose", self.hose_m), ("--hose-master", self.hose_master_m),
                              ("--hose-slave", self.hose_slave_m)):
            problem = check_hose(value)
            if problem:
                raise ScenarioError(option, problem)
        problem = check_supply(self.supply_Pa)
        if problem:
            raise ScenarioError("--supply", problem)
        if self.motion not in MOTIONS:
            raise ScenarioError("--motion", f"unknown motion {self.motion!r}; choose one of {', '.join(MOTIONS)}")
        if self.motion == "press-hold" and self.environment == "free":
            raise ScenarioError("--motion", "press-hold needs an obstacle: soft or stiff")

    @property
    def hoses(self) -> float | HoseLengths | None:
        """The run's ``hose_m`` for the plant: one length for both sides, or :class:`~pneu_sim.model.rig.HoseLengths`."""
        if self.hose_master_m is None and self.hose_slave_m is None:
            return self.hose_m
        return HoseLengths(master_m=self.hose_m if self.hose_master_m is None else self.hose_master_m,
                           slave_m=self.hose_m if self.hose_slave_m is None else self.hose_slave_m)

    def side_hose_m(self, role: str) -> float | None:
        """Side ``role``'s hose length, m (None: ``lines.yaml``'s)."""
        return side_hose(self.hoses, role)

    def _describe_hoses(self) -> str:
        hoses = self.hoses
        if hoses is None:
            return ""
        if not isinstance(hoses, HoseLengths):
            return f", hose {hoses:g} m"
        return "".join(f", {role} hose " + ("lines.yaml's" if hoses.of(role) is None else f"{hoses.of(role):g} m")
                       for role in ROLES)

    def describe(self) -> str:
        """One line naming every choice, for the command-line summaries."""
        return (f"{self.environment}, delay {self.delay_s:g} s, jitter {self.jitter_s:g} s, loss {self.loss:g}, "
                f"order {self.order}, gains {self.gains}, {self.architecture}, {self.duration_s:g} s, seed {self.seed}"
                + ("" if self.outage is None else f", outage {self.outage[0]:g}+{self.outage[1]:g} s")
                + ("" if not self.enable_at else f", enable at {','.join(f'{t:g}' for t in self.enable_at)} s")
                + f", plant {self.plant}" + self._describe_hoses()
                + ("" if self.supply_Pa is None else f", supply {self.supply_Pa:g} Pa")
                + ("" if self.motion == "cycle" else f", motion {self.motion}"))

    @property
    def delay_ns(self) -> int:
        return int(round(self.delay_s * NS_PER_S))

    @property
    def expected_delay_ns(self) -> int:
        """One-way delay the sides expect (the nominal delay plus four jitter deviations), ns."""
        return self.delay_ns + 4 * int(round(self.jitter_s * NS_PER_S))

    @property
    def channel(self) -> ChannelParams:
        """Channel parameters of each direction."""
        start, length = self.outage if self.outage is not None else (0.0, 0.0)
        return ChannelParams(self.delay_ns, int(round(self.jitter_s * NS_PER_S)), float(self.loss),
                             self.order, int(round(start * NS_PER_S)), int(round(length * NS_PER_S)))


def press_points(model: Model, environment: str) -> tuple[float, float, float]:
    """Where a press-hold run starts and where the hand presses to: ``(y0, target, compliance)``.

    ``y0`` is :data:`APPROACH_M` before ``y_c`` (m); ``target`` is where the hand's spring (Eq. 17) in series
    with the environment's holds :data:`PRESS_FORCE_N` (m); ``compliance`` is that series compliance, m/N.

    Raises
    ------
    ScenarioError
        ``environment`` is free (naming ``--env``).
    """
    env = model.environments[environment]
    if env.is_free:
        raise ScenarioError("--env", "the contact analysis needs soft or stiff")
    compliance = 1.0 / env.stiffness_N_per_m + 1.0 / model.hand.stiffness_N_per_m
    return env.contact_position_m - APPROACH_M, env.contact_position_m + PRESS_FORCE_N * compliance, compliance


def hand_motion(model: Model, environment: str | None, motion: str = "cycle"):
    """The sides' common start position (m) and the hand's intended motion ``t -> (m, m/s)`` of ``motion``.

    ``cycle``: ``hand.yaml``'s start and :class:`~pneu_sim.model.hand.IntendedMotion` (``environment`` unused);
    ``press-hold``: :func:`press_points`'s start and a :class:`~pneu_sim.model.hand.PressAndHold` to its target
    in :data:`RISE_S`.

    Raises
    ------
    ScenarioError
        An unknown motion, or press-hold without an obstacle (naming ``--motion``).
    """
    if motion == "cycle":
        return model.hand.start_m, IntendedMotion(model.hand)
    if motion != "press-hold":
        raise ScenarioError("--motion", f"unknown motion {motion!r}; choose one of {', '.join(MOTIONS)}")
    if environment is None or model.environments[environment].is_free:
        raise ScenarioError("--motion", "press-hold needs an obstacle: soft or stiff")
    y0, target, _compliance = press_points(model, environment)
    return y0, PressAndHold(y0, target, RISE_S)


def _nonneg(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
        raise ScenarioError(name, f"must be a finite number of seconds >= 0, got {value!r}")


@dataclass(frozen=True)
class Model:
    """Everything read from the parameter files.

    Attributes
    ----------
    cylinder : CylinderParams
    valve : ValvePolynomial
    hand : HandParams
    environments : dict
        Name -> EnvironmentParams.
    gain_sets : dict
        Name -> GainSet.
    rate_Hz : float
        Control rate.
    substeps : int
        RK4 substeps per control period of the simulated plants.
    source : str
        The parameter directory.
    safety : SafetyParams
        Sample checks, watchdog and safe hold (``safety.yaml``).
    lines : Lines
        Hoses between the valve ports and the chambers (``lines.yaml``).
    rig : RigParams
        The real rig's friction, leakage and sensors (``rig.yaml``), used with ``--plant rig``.
    passivity : PassivityParams
        Limits of the ``tdpa`` passivity controller (``control.yaml``, ``passivity``).
    """

    cylinder: CylinderParams
    valve: ValvePolynomial
    hand: HandParams
    environments: dict[str, EnvironmentParams]
    gain_sets: dict[str, GainSet]
    rate_Hz: float
    substeps: int
    source: str
    safety: SafetyParams
    lines: Lines
    rig: RigParams
    passivity: PassivityParams

    @property
    def period_ns(self) -> int:
        return int(round(NS_PER_S / self.rate_Hz))

    def controller(self, scenario: Scenario) -> FourChannelGains:
        """Controller gains of a scenario."""
        if scenario.gains not in self.gain_sets:
            raise ScenarioError("--gains", f"unknown gain set {scenario.gains!r}; choose one of "
                                f"{', '.join(sorted(self.gain_sets))}")
        return FourChannelGains.preset(scenario.architecture, self.gain_sets[scenario.gains],
                                       self.valve.rated_input_V, self.force_gain_N_per_V)

    def plant_parts(self, supply_Pa: float | None = None) -> tuple[CylinderParams, ValvePolynomial]:
        """The cylinder and valve characteristic a side runs with: ``plant.yaml``'s and ``valve_fit.yaml``'s, or,
        at another supply, the cylinder with that ``P_s`` and :func:`pneu_sim.model.rig.valve_at`'s characteristic."""
        if supply_Pa is None or supply_Pa == self.cylinder.supply_pressure_Pa:
            return self.cylinder, self.valve
        return (dataclasses.replace(self.cylinder, supply_pressure_Pa=float(supply_Pa)),
                valve_at(str(self.source), float(supply_Pa)))

    def cylinder_options(self, plant: str, hose_m: float | HoseLengths | None, role: str,
                         seed: int) -> dict[str, Any]:
        """Keyword arguments of :class:`pneu_sim.drivers.sim_plant.SimulatedCylinder` for a plant.

        Parameters
        ----------
        plant : str
            ``paper`` or ``rig`` (:data:`pneu_sim.model.rig.PLANTS`).
        hose_m : float or HoseLengths, optional
            The hoses' length, m, on both sides or per side (None: ``lines.yaml``'s).
        role : str
            ``master`` or ``slave``: which noise stream the sensors draw from.
        seed : int
            The scenario's seed.
        """
        if plant not in PLANTS:
            raise ValueError(f"plant must be one of {PLANTS}, got {plant!r}")
        opts: dict[str, Any] = {"lines": hoses(self.lines, side_hose(hose_m, role)), "period_s": self.period_ns / 1e9}
        if plant == "rig":
            opts.update(friction=self.rig.friction, leakage=self.rig.leakage, sensors=self.rig.sensors,
                        valve_dynamics=self.rig.valve,
                        seed=np.random.SeedSequence(seed, spawn_key=(SENSOR_SEED_KEYS[role],)))
        return opts

    @functools.cached_property
    def force_gain_N_per_V(self) -> float:
        """K_F of the actuator at mid-stroke null (see :mod:`pneu_sim.control.four_channel`), N/V."""
        return static_force_gain(self.cylinder, self.valve, 0.5 * self.cylinder.stroke_m, 0.0)


def load_model(directory: str | Path | None = None) -> Model:
    """Read and validate every parameter file of ``directory`` (default :func:`params_dir`)."""
    base = Path(directory) if directory is not None else params_dir()
    if not base.is_dir():
        raise ParameterError(str(base), "", "parameter directory not found")
    cylinder = load(CylinderParams, base / "plant.yaml", "plant")
    valve = load(ValvePolynomial, base / "valve_fit.yaml", "valve_fit")
    problem = valve_problem(valve, cylinder)
    if problem:
        raise ParameterError(str(base / "valve_fit.yaml"), "valve_fit.coefficients", problem)
    hand = load(HandParams, base / "hand.yaml", "hand")
    env_file = base / "environment.yaml"
    env_params = read_parameter_file(env_file)
    envs = {}
    for name in ENVIRONMENTS:
        envs[name] = build_section(EnvironmentParams, env_params, f"environment.{name}", str(env_file))
        if not 0.0 < envs[name].contact_position_m <= cylinder.stroke_m:
            raise ParameterError(str(env_file), f"environment.{name}.contact_position_m",
                                 "must lie inside the stroke")
    if not 0.0 <= hand.start_m < envs["stiff"].contact_position_m:
        raise ParameterError(str(base / "hand.yaml"), "hand.start_m",
                             "must lie in [0, contact position)")
    ctl_file = base / "control.yaml"
    ctl = read_parameter_file(ctl_file)
    control = section(ctl, "control", str(ctl_file))
    rate = control.get("rate_Hz")
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 1.0 <= rate <= 20000.0:
        raise ParameterError(str(ctl_file), "control.rate_Hz", f"must be a number in [1, 20000], got {rate!r}")
    substeps = control.get("substeps")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or not 1 <= substeps <= 1000:
        raise ParameterError(str(ctl_file), "control.substeps", f"must be an integer in [1, 1000], got {substeps!r}")
    period_s = 1.0 / rate
    elements = [(env_file, f"environment.{name}.mass_kg", required_substeps(period_s, cylinder, environment=env))
                for name, env in envs.items()]
    elements.append((base / "hand.yaml", "hand.mass_kg", required_substeps(period_s, cylinder, hand=hand)))
    for file, key, (need, which) in elements:
        if need > MAX_SUBSTEPS:  # an explicit integrator would blow up; this many substeps would crawl
            raise ParameterError(str(file), key, f"{which} needs {need} RK4 substeps per {1e3 * period_s:g} ms "
                                                 f"period (at most {MAX_SUBSTEPS}): too light for its stiffness "
                                                 "and damping")
    gains_section = section(ctl, "gains", str(ctl_file))
    gain_sets = {name: build_section(GainSet, ctl, f"gains.{name}", str(ctl_file)) for name in gains_section}
    if not gain_sets:
        raise ParameterError(str(ctl_file), "gains", "no gain set")
    passivity = build_section(PassivityParams, ctl, "passivity", str(ctl_file))
    safety = load(SafetyParams, base / "safety.yaml", "safety")
    lines = load_lines(base / "lines.yaml")
    for side in ("p", "n"):  # a hose of the file's length; a length from the command line: build_side
        hose = getattr(lines, side)
        problem = loss_rate_problem(hose, lines.gas, cylinder, period_s / int(substeps)) if hose.length_m > 0 else None
        if problem:
            raise ParameterError(str(base / "lines.yaml"), f"lines.{side}.inner_diameter_m", problem)
    rig = load_rig(base / "rig.yaml")
    return Model(cylinder, valve, hand, envs, gain_sets, float(rate), int(substeps), str(base), safety,
                 lines, rig, passivity)


def valve_problem(valve: ValvePolynomial, cylinder: CylinderParams) -> str | None:
    """Why an Eq. (4) characteristic cannot drive a cylinder, or None if it can.

    It must have a balance pressure (zero flow) inside ``[P_e/2, 1.5 P_s]``
    at null and at full input either way, give more flow for more input and
    less flow at higher chamber pressure at the null balance point (flow
    measured *into* the chamber).
    """
    from pneu_sim.model.valve import balance_pressure

    lo, hi = 0.5 * cylinder.exhaust_pressure_Pa, 1.5 * cylinder.supply_pressure_Pa
    for u in (-valve.rated_input_V, 0.0, valve.rated_input_V):
        try:
            p_bal = balance_pressure(valve, u, lo, hi)
        except ValueError:
            return f"no zero flow between {lo:g} and {hi:g} Pa at u = {u:g} V"
        if u == 0.0:
            dq_du, dq_dp = valve.derivatives(0.0, p_bal)
            if not dq_du > 0.0:
                return "flow does not grow with the input at the null balance (is q measured into the chamber?)"
            if not dq_dp < 0.0:
                return "flow does not fall with the chamber pressure at the null balance"
    return None


def default_bag_dir(scenario: Scenario, prefix: str = "") -> Path:
    """``bags/<prefix><env>_<delay>_<UTC time>/`` under the current directory."""
    import datetime as _dt

    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    return Path("bags") / f"{prefix}{scenario.environment}_{scenario.delay_s:g}_{stamp}"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The scenario arguments shared by ``simulate`` and ``orchestrate``."""
    parser.add_argument("env", metavar="ENV", help=f"environment: {', '.join(ENVIRONMENTS)}")
    parser.add_argument("delay", metavar="DELAY", help="one-way delay, s (e.g. 0.1)")
    parser.add_argument("--jitter", default="0", metavar="S", help="delay jitter (std. dev.), s")
    parser.add_argument("--loss", default="0", metavar="P", help="sample loss probability in [0, 1)")
    parser.add_argument("--gains", default="sim", help="gain set in params/control.yaml (sim, exp)")
    parser.add_argument("--arch", default="4ch", help=f"architecture: {', '.join(ARCHITECTURES)}")
    parser.add_argument("--duration", default="10", metavar="S", help="run length, s")
    parser.add_argument("--seed", default="0", metavar="N", help="seed of the channel's draws")
    parser.add_argument("--order", default="fifo", help=f"channel order policy: {', '.join(ORDER_POLICIES)}")
    parser.add_argument("--outage", default=None, metavar="START:LENGTH",
                        help="cut the link: the channel drops everything sent in [START, START+LENGTH) s")
    parser.add_argument("--enable-at", default=None, metavar="S[,S...]",
                        help="times (s) at which the operator re-enables the slave after a safe hold")
    parser.add_argument("--plant", default="paper",
                        help=f"plant model: {', '.join(PLANTS)} (rig: friction, leakage and sensors of params/rig.yaml)")
    parser.add_argument("--hose", default=None, metavar="L_M",
                        help=f"length of the hoses valve-chamber on both sides, m, in [0, {MAX_HOSE_M:g}] "
                             "(default: params/lines.yaml's)")
    parser.add_argument("--hose-master", default=None, metavar="L_M",
                        help="the master's hoses only, m (default: --hose)")
    parser.add_argument("--hose-slave", default=None, metavar="L_M",
                        help="the slave's hoses only, m (default: --hose; beside an MRI room: "
                             "--hose-slave 5, the master's valves on its cylinder)")
    parser.add_argument("--supply", default=None, metavar="P_PA",
                        help="supply pressure of both sides, Pa absolute, the valve refitted at it "
                             "(default: params/plant.yaml's; the paper's rig: 3e5)")
    parser.add_argument("--motion", default="cycle",
                        help=f"the operator's intended motion: {', '.join(MOTIONS)} (press-hold: from rest "
                             f"{APPROACH_M * 1e3:g} mm before the obstacle, press with {PRESS_FORCE_N:g} N and hold)")
    parser.add_argument("--params-dir", default=None, metavar="DIR",
                        help="parameter directory (default: the project's params/)")


def _number(name: str, text: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ScenarioError(name, f"not a number: {text!r}") from None
    return value


def scenario_from_args(ns: argparse.Namespace) -> Scenario:
    """Validated :class:`Scenario` from parsed arguments."""
    try:
        seed = int(ns.seed)
    except ValueError:
        raise ScenarioError("--seed", f"not an integer: {ns.seed!r}") from None
    return Scenario(environment=ns.env, delay_s=_number("DELAY", ns.delay),
                    jitter_s=_number("--jitter", ns.jitter), loss=_number("--loss", ns.loss),
                    gains=ns.gains, architecture=ns.arch, duration_s=_number("--duration", ns.duration),
                    seed=seed, order=ns.order, outage=parse_outage(ns.outage),
                    enable_at=tuple(_number("--enable-at", x) for x in ns.enable_at.split(","))
                    if ns.enable_at else (), plant=ns.plant,
                    hose_m=None if ns.hose is None else _number("--hose", ns.hose),
                    hose_master_m=None if ns.hose_master is None else _number("--hose-master", ns.hose_master),
                    hose_slave_m=None if ns.hose_slave is None else _number("--hose-slave", ns.hose_slave),
                    supply_Pa=None if ns.supply is None else _number("--supply", ns.supply),
                    motion=ns.motion)


def parse_outage(text: str | None) -> tuple[float, float] | None:
    """``"START:LENGTH"`` (s) as a tuple, None for None; a ScenarioError naming ``--outage`` otherwise."""
    if text is None:
        return None
    parts = text.split(":")
    if len(parts) != 2:
        raise ScenarioError("--outage", f"expected START:LENGTH in seconds, got {text!r}")
    return _number("--outage", parts[0]), _number("--outage", parts[1])


def scenario_yaml(scenario: Scenario, model: Model) -> str:
    """The scenario and every parameter, as the YAML published on ``/scenario``."""
    cylinder, valve = model.plant_parts(scenario.supply_Pa)
    doc: dict[str, Any] = {
        "scenario": asdict(scenario),
        "model": {
            "plant": asdict(cylinder),
            "valve_fit": {**asdict(valve), "coefficients": list(valve.coefficients)},
            "hand": asdict(model.hand),
            "environment": asdict(model.environments[scenario.environment]),
            "controller": asdict(model.controller(scenario)),
            "rate_Hz": model.rate_Hz,
            "substeps": model.substeps,
            "safety": asdict(model.safety),
            "lines": {role: asdict(hoses(model.lines, scenario.side_hose_m(role))) for role in ROLES},
            **({"passivity": asdict(model.passivity)} if scenario.architecture in PASSIVITY_ARCHITECTURES else {}),
            **({"rig": asdict(model.rig)} if scenario.plant == "rig" else {}),
        },
    }
    return yaml.safe_dump(doc, sort_keys=True)
