"""Pneumatic cylinder model, Eq. (1)-(2) of the paper.

State ``x = [P_p, P_n, v, y]`` (Pa, Pa, m/s, m); input the servovalve voltage
``u`` (V, ``u_p = u``, ``u_n = -u``) and the external force ``f_ext`` (N)
that the environment exerts *against* +y (Eq. 1 sign).  Sign convention of
the whole project: +y extends the rod, ``u > 0`` fills chamber P and empties
chamber N.

:func:`cylinder_rhs` is the plain reference dynamics ``f(t, x, u, params)`` in
the style of python-control; the simulator uses the compiled kernel in
:mod:`pneu_sim.model.kernel`, which implements the same equations and is tested
against this function.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pneu_sim.model.params import InvalidField, non_negative, positive


@dataclass(frozen=True)
class CylinderParams:
    """Gas, cylinder and load parameters (paper's table).

    Attributes
    ----------
    gas_constant_J_per_kgK : float
        r, specific gas constant of air, J/(kg K).
    polytropic_index : float
        k, polytropic coefficient (1 = isothermal, 1.4 = adiabatic).
    temperature_K : float
        T, supply temperature, K.
    mass_kg : float
        M, moving mass of piston, rod and load, kg.
    piston_area_m2 : float
        S, effective piston area (bore minus rod), m^2.
    dead_volume_m3 : float
        V_0, dead volume of each chamber, m^3.
    stroke_m : float
        l, stroke; the piston lives in [0, l], m.
    viscous_friction_Ns_per_m : float
        b, viscous friction coefficient, N s/m.
    supply_pressure_Pa : float
        P_s, absolute supply pressure, Pa.
    exhaust_pressure_Pa : float
        P_e, absolute exhaust pressure, Pa.
    """

    gas_constant_J_per_kgK: float
    polytropic_index: float
    temperature_K: float
    mass_kg: float
    piston_area_m2: float
    dead_volume_m3: float
    stroke_m: float
    viscous_friction_Ns_per_m: float
    supply_pressure_Pa: float
    exhaust_pressure_Pa: float

    def __post_init__(self) -> None:
        positive(self, "gas_constant_J_per_kgK", "polytropic_index", "temperature_K", "mass_kg",
                 "piston_area_m2", "dead_volume_m3", "stroke_m", "supply_pressure_Pa",
                 "exhaust_pressure_Pa")
        non_negative(self, "viscous_friction_Ns_per_m")
        if self.supply_pressure_Pa <= self.exhaust_pressure_Pa:
            raise InvalidField("supply_pressure_Pa", "must exceed exhaust_pressure_Pa")

    @property
    def krT(self) -> float:
        """k r T, J/kg."""
        return self.polytropic_index * self.gas_constant_J_per_kgK * self.temperature_K

    def volumes(self, y: float) -> tuple[float, float]:
        """Chamber volumes ``(V_p, V_n)`` at position ``y`` (Eq. 2), m^3."""
        s = self.piston_area_m2
        return self.dead_volume_m3 + y * s, self.dead_volume_m3 + (self.stroke_m - y) * s


FlowFunction = Callable[[float, float], float]
"""``q(u, P)``: mass flow rate (kg/s) into a chamber at pressure P (Pa) for input u (V)."""


def cylinder_rhs(t: float, x: np.ndarray, u: float, f_ext: float,
                 params: CylinderParams, flow: FlowFunction) -> np.ndarray:
    """Right-hand side of Eq. (1) without end stops.

    Parameters
    ----------
    t : float
        Time, s (unused: the model is autonomous).
    x : array_like, shape (4,)
        ``[P_p, P_n, v, y]`` in Pa, Pa, m/s, m.
    u : float
        Servovalve input, V, already saturated; ``u_p = u``, ``u_n = -u``.
    f_ext : float
        External force opposing +y, N.
    params : CylinderParams
    flow : callable
        The valve stage characteristic ``q(u, P)``, kg/s.

    Returns
    -------
    numpy.ndarray, shape (4,)
        ``[dP_p/dt, dP_n/dt, dv/dt, dy/dt]``.
    """
    p_p, p_n, v, y = (float(c) for c in x)
    s = params.piston_area_m2
    k = params.polytropic_index
    krt = params.krT
    v_p, v_n = params.volumes(y)
    q_p = flow(u, p_p)
    q_n = flow(-u, p_n)
    dp_p = (krt * q_p - k * s * p_p * v) / v_p
    dp_n = (krt * q_n + k * s * p_n * v) / v_n
    a = (s * (p_p - p_n) - params.viscous_friction_Ns_per_m * v - f_ext) / params.mass_kg
    return np.array([dp_p, dp_n, a, v])
