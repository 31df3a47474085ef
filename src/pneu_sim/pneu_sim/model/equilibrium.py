"""Equilibria of the valve-driven cylinder, Eq. (1) with Eq. (4): set points and K_F.

At a set point ``(y^e, u^e)`` each chamber rests at the valve's balance
pressure (zero flow), ``P_p^e = P_bal(u^e)``, ``P_n^e = P_bal(-u^e)``, and the
piston is held by the external force ``S (P_p^e - P_n^e)``.
:func:`static_force_gain` is the force per volt of the blocked actuator there,
the ``K_F`` of the 4-channel law (:mod:`pneu_sim.control.four_channel`).

Model layer: the parameter loader (:mod:`pneu_sim.config.scenario`) needs ``K_F`` and
the tangent linearization (:mod:`pneu_sim.analysis.linearize`) builds on the set point,
so both import this module rather than each other.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pneu_sim.model.plant import CylinderParams
from pneu_sim.model.valve import ValvePolynomial, balance_pressure


@dataclass(frozen=True)
class SetPoint:
    """An equilibrium of Eq. (1).

    Attributes
    ----------
    position_m, input_V : float
        ``y^e`` and ``u^e``.
    pressure_p_Pa, pressure_n_Pa : float
        Balance pressures of the chambers.
    external_force_N : float
        Force that holds the piston there, ``S (P_p - P_n)``.
    """

    position_m: float
    input_V: float
    pressure_p_Pa: float
    pressure_n_Pa: float
    external_force_N: float

    @property
    def state(self) -> np.ndarray:
        return np.array([self.pressure_p_Pa, self.pressure_n_Pa, 0.0, self.position_m])


def set_point(cyl: CylinderParams, valve: ValvePolynomial, y_m: float, u_V: float = 0.0) -> SetPoint:
    """The equilibrium at position ``y_m`` with input ``u_V``."""
    if not 0.0 < y_m < cyl.stroke_m:
        raise ValueError(f"set point {y_m} m outside the open stroke (0, {cyl.stroke_m})")
    if abs(u_V) > valve.rated_input_V:
        raise ValueError(f"set-point input {u_V} V beyond the rated {valve.rated_input_V} V")
    lo, hi = 0.5 * cyl.exhaust_pressure_Pa, 1.5 * cyl.supply_pressure_Pa
    p_p = balance_pressure(valve, u_V, lo, hi)
    p_n = balance_pressure(valve, -u_V, lo, hi)
    return SetPoint(y_m, u_V, p_p, p_n, cyl.piston_area_m2 * (p_p - p_n))


def static_force_gain(cyl: CylinderParams, valve: ValvePolynomial, y_m: float, u_V: float = 0.0) -> float:
    """K_F: force per volt of the blocked actuator at ``(y_m, u_V)``, ``S (G_p/C_p + G_n/C_n)``, N/V.

    At rest each chamber sits at its balance pressure, so a small input step
    ``du`` moves it by ``(G/C) du``; the piston force changes by
    ``S (G_p/C_p + G_n/C_n) du``.
    """
    point = set_point(cyl, valve, y_m, u_V)
    g_p, dq_p = valve.derivatives(u_V, point.pressure_p_Pa)
    g_n, dq_n = valve.derivatives(-u_V, point.pressure_n_Pa)
    return float(cyl.piston_area_m2 * (g_p / -dq_p + g_n / -dq_n))
