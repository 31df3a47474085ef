"""The model: every parameter read from the parameter files, loaded and checked once.

:func:`load_model` reads ``params/`` (or another directory) into a :class:`Model`: cylinder, valve fit, hand,
environments, the control rate and gain sets, the fault behaviour's limits, the hoses and the rig.  A control
law's own section of ``control.yaml`` (``passivity``) is kept as read and built by the law that declares it
(:meth:`Model.law_params`), so a law with parameters is added without touching this module.
"""
from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, TypeVar

from pneu_sim.base.errors import ParameterError, ScenarioError
from pneu_sim.model.environment import ENVIRONMENTS, EnvironmentParams
from pneu_sim.model.equilibrium import static_force_gain
from pneu_sim.model.hand import HandParams
from pneu_sim.model.lines import Lines, load_lines, loss_rate_problem
from pneu_sim.model.params import build_section, finite, load, params_dir, positive, read_parameter_file, section
from pneu_sim.model.plant import CylinderParams
from pneu_sim.model.rig import RigParams, load_rig, valve_at
from pneu_sim.model.substeps import MAX_SUBSTEPS, required_substeps
from pneu_sim.model.valve import ValvePolynomial

NS_PER_S = 1_000_000_000
CONTROL_SECTIONS = ("control", "gains")
"""The sections of ``control.yaml`` this module reads itself; any other is a law's (:meth:`Model.law_params`)."""
P = TypeVar("P")


@dataclass(frozen=True)
class GainSet:
    """A named pair of tuning gains (``control.yaml``, ``gains``).

    Attributes
    ----------
    position_gain_V_per_m : float
        C_y, V/m.
    force_gain_V_per_N : float
        C_f, V/N.
    """

    position_gain_V_per_m: float
    force_gain_V_per_N: float

    def __post_init__(self) -> None:
        positive(self, "position_gain_V_per_m", "force_gain_V_per_N")


@dataclass(frozen=True)
class SafetyParams:
    """Limits and times of the fault behaviour (``params/safety.yaml``; :mod:`pneu_sim.control.safety`).

    Attributes
    ----------
    timeout_s : float
        Watchdog: longest time without an accepted sample, s.
    stale_margin_s : float
        A sample older than the expected delay plus this is stale, s.
    future_tolerance_s : float
        A sample stamped more than this ahead of the local clock is rejected, s.
    hold_force_limit_N : float
        Static force the slave's actuator may exert in safe hold, N.
    resume_s : float
        Ramp from safe hold back to teleoperation, s.
    fade_s : float
        Master's fade of the force feedback, out and back in, s.
    position_margin_m : float
        Accepted positions are [-margin, stroke + margin], m.
    max_speed_m_per_s : float
        Largest accepted |velocity|, m/s.
    max_force_N : float
        Largest accepted |force|, N.
    """

    timeout_s: float
    stale_margin_s: float
    future_tolerance_s: float
    hold_force_limit_N: float
    resume_s: float
    fade_s: float
    position_margin_m: float
    max_speed_m_per_s: float
    max_force_N: float

    def __post_init__(self) -> None:
        positive(self, "timeout_s", "stale_margin_s", "future_tolerance_s", "hold_force_limit_N", "resume_s",
                 "fade_s", "max_speed_m_per_s", "max_force_N")
        finite(self, "position_margin_m")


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
    law_sections : mapping
        The other sections of ``control.yaml`` (a control law's parameters, ``passivity``), as read;
        :meth:`law_params` builds one.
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
    law_sections: Mapping[str, Any]

    @property
    def period_ns(self) -> int:
        return int(round(NS_PER_S / self.rate_Hz))

    @property
    def control_file(self) -> str:
        return str(Path(self.source) / "control.yaml")

    def law_params(self, cls: type[P], name: str) -> P:
        """The section ``name`` of ``control.yaml`` built as the dataclass ``cls`` (a law's parameters).

        Raises
        ------
        ParameterError
            The section is missing or holds a bad value (naming ``control.yaml`` and the key).
        """
        return build_section(cls, self.law_sections, name, self.control_file)

    def with_law_params(self, name: str, **changes: Any) -> Model:
        """This model with the keys ``changes`` of the law section ``name`` replaced (a tuning candidate)."""
        current = dict(section(self.law_sections, name, self.control_file))
        return dataclasses.replace(self, law_sections=MappingProxyType({**self.law_sections,
                                                                        name: {**current, **changes}}))

    def gain_set(self, name: str) -> GainSet:
        """The gain set ``name``.

        Raises
        ------
        ScenarioError
            No such set (naming ``--gains``).
        """
        if name not in self.gain_sets:
            raise ScenarioError("--gains", f"unknown gain set {name!r}; choose one of {', '.join(sorted(self.gain_sets))}")
        return self.gain_sets[name]

    def plant_parts(self, supply_Pa: float | None = None) -> tuple[CylinderParams, ValvePolynomial]:
        """The cylinder and valve characteristic a side runs with: ``plant.yaml``'s and ``valve_fit.yaml``'s, or,
        at another supply, the cylinder with that ``P_s`` and :func:`pneu_sim.model.rig.valve_at`'s characteristic."""
        if supply_Pa is None or supply_Pa == self.cylinder.supply_pressure_Pa:
            return self.cylinder, self.valve
        return (dataclasses.replace(self.cylinder, supply_pressure_Pa=float(supply_Pa)),
                valve_at(str(self.source), float(supply_Pa)))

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
    law_sections = MappingProxyType({k: v for k, v in ctl.items() if k not in CONTROL_SECTIONS})
    safety = load(SafetyParams, base / "safety.yaml", "safety")
    lines = load_lines(base / "lines.yaml")
    for side in ("p", "n"):  # a hose of the file's length; a length from the command line: the plant's check
        hose = getattr(lines, side)
        problem = loss_rate_problem(hose, lines.gas, cylinder, period_s / int(substeps)) if hose.length_m > 0 else None
        if problem:
            raise ParameterError(str(base / "lines.yaml"), f"lines.{side}.inner_diameter_m", problem)
    rig = load_rig(base / "rig.yaml")
    return Model(cylinder, valve, hand, envs, gain_sets, float(rate), int(substeps), str(base), safety,
                 lines, rig, law_sections)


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
