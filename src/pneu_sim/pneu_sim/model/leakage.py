"""Leakage of the cylinder: across the piston and from each chamber to atmosphere.

The paper neglects leakage (its hypotheses list) and then names it, with
friction, as a likely cause of the real rig's instability: "air leakage in
the cylinder (typical of ultra low friction cylinders)".  An Airpel
anti-stiction cylinder has no seals: a graphite piston runs in a glass bore
on a small clearance, so air leaks across the piston (chamber to chamber)
and, through the rod bushing, to atmosphere.

Model
-----
Each leak path is an annular clearance of diameter ``D``, radial gap ``h``
and length ``l`` (concentric; fully eccentric leaks 2.5 times more, HAWE
fluid lexicon, "Circular sealing gap", hawe.com).  Laminar, isothermal,
compressible Poiseuille flow in the gap (the slot form of Hagen-Poiseuille,
``dm/dt = -(W h^3 / (12 mu)) rho dp/dx`` with ``rho = p / (r T)``,
integrated along the gap) gives::

    q = g (p_up^2 - p_down^2),        g = pi D h^3 / (24 mu l r T)   (kg/(s Pa^2))

Valid while the gap Reynolds number stays small (``Re ~ 1`` here) and the gap
is long compared with ``h``.

Validation reference (``tests/pneu_sim/test_sim_leakage.py``): a closed
chamber (valve closed, piston held) leaking to atmosphere ``P_a`` follows
Eq. (1), ``dP/dt = -(k r T g / V)(P^2 - P_a^2)``, a Riccati equation with
the exact solution::

    (P - P_a) / (P + P_a) = (P0 - P_a) / (P0 + P_a) exp(-t / tau),
    tau = V / (2 k r T g P_a)

which is also the time constant of the linearized decay near ``P_a``.  Two
equal closed chambers leaking into each other equalize exactly
exponentially with ``tau = V / (4 k r T g P_mean)``.

:func:`iso6358_leak` is the alternative law for an orifice-like leak
(fitting, worn seal) given by an equivalent sonic conductance; the rig's
parameters use the clearance law.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneu_sim.base.jit import _jit
from pneu_sim.model.params import non_negative, positive
from pneu_sim.model.plant import CylinderParams

# Packed layout (see pack_leakage).
K_PISTON, K_ROD_P, K_ROD_N, K_AMBIENT = range(4)


@dataclass(frozen=True)
class LeakageParams:
    """Clearance-seal geometry of the cylinder.

    Attributes
    ----------
    piston_diameter_m : float
        Bore diameter over which the piston clearance runs, m.
    piston_radial_clearance_m : float
        Radial gap between piston and bore, m (0: no leak across the piston).
    piston_seal_length_m : float
        Length of the piston's sealing land, m.
    rod_diameter_m : float
        Rod diameter, m.
    rod_radial_clearance_p_m, rod_radial_clearance_n_m : float
        Radial gap of the rod bushing on the side of chamber P and of chamber
        N, m (0: that chamber has no rod or a tight seal).
    rod_seal_length_m : float
        Length of a rod bushing, m.
    dynamic_viscosity_Pa_s : float
        mu of air, Pa s.
    """

    piston_diameter_m: float
    piston_radial_clearance_m: float
    piston_seal_length_m: float
    rod_diameter_m: float
    rod_radial_clearance_p_m: float
    rod_radial_clearance_n_m: float
    rod_seal_length_m: float
    dynamic_viscosity_Pa_s: float

    def __post_init__(self) -> None:
        positive(self, "piston_diameter_m", "piston_seal_length_m", "rod_diameter_m",
                 "rod_seal_length_m", "dynamic_viscosity_Pa_s")
        non_negative(self, "piston_radial_clearance_m", "rod_radial_clearance_p_m", "rod_radial_clearance_n_m")


def annular_gap_conductance(diameter_m: float, radial_clearance_m: float, length_m: float,
                            viscosity_Pa_s: float, gas_constant_J_per_kgK: float, temperature_K: float) -> float:
    """g = pi D h^3 / (24 mu l r T) of a concentric annular gap, kg/(s Pa^2)."""
    return (math.pi * diameter_m * radial_clearance_m ** 3
            / (24.0 * viscosity_Pa_s * length_m * gas_constant_J_per_kgK * temperature_K))


def pack_leakage(leak: LeakageParams, cylinder: CylinderParams) -> np.ndarray:
    """``[g_piston, g_P->atm, g_N->atm, P_a]`` for :func:`leak_flows` (ambient = the exhaust pressure)."""
    r, t, mu = cylinder.gas_constant_J_per_kgK, cylinder.temperature_K, leak.dynamic_viscosity_Pa_s
    return np.array([
        annular_gap_conductance(leak.piston_diameter_m, leak.piston_radial_clearance_m,
                                leak.piston_seal_length_m, mu, r, t),
        annular_gap_conductance(leak.rod_diameter_m, leak.rod_radial_clearance_p_m, leak.rod_seal_length_m, mu, r, t),
        annular_gap_conductance(leak.rod_diameter_m, leak.rod_radial_clearance_n_m, leak.rod_seal_length_m, mu, r, t),
        cylinder.exhaust_pressure_Pa,
    ], dtype=np.float64)


def no_leakage(cylinder: CylinderParams) -> np.ndarray:
    """Packed leakage that leaks nothing (today's model)."""
    return np.array([0.0, 0.0, 0.0, cylinder.exhaust_pressure_Pa], dtype=np.float64)


@_jit
def laminar_leak(g, p_up, p_down):
    """Mass flow ``g (p_up^2 - p_down^2)`` through a clearance, kg/s (negative: reverse)."""
    return g * (p_up * p_up - p_down * p_down)


@_jit
def leak_flows(leak, p_p, p_n):
    """Net leakage mass flows into chambers P and N, kg/s.

    Parameters
    ----------
    leak : float64[4]
        :func:`pack_leakage`.
    p_p, p_n : float
        Chamber pressures, Pa.

    Returns
    -------
    (float, float)
        ``(q_p, q_n)``, to be added to the valve (or line) flows of Eq. (1).
    """
    q_pn = laminar_leak(leak[0], p_p, p_n)
    q_p = -q_pn - laminar_leak(leak[1], p_p, leak[3])
    q_n = q_pn - laminar_leak(leak[2], p_n, leak[3])
    return q_p, q_n


@_jit
def iso6358_leak(conductance, critical_ratio, rho0, t0, temperature, p_up, p_down):
    """ISO 6358 mass flow through an orifice-like leak, kg/s, signed (+ from up to down).

    ``conductance`` is the sonic conductance C, m^3/(s Pa); ``critical_ratio``
    b; ``rho0``, ``t0`` the ISO 8778 reference density (kg/m^3) and
    temperature (K).  Same law as :func:`pneu_sim.model.valve.iso6358_flow`.
    """
    sign = 1.0
    if p_up < p_down:
        p_up, p_down = p_down, p_up
        sign = -1.0
    if p_up <= 0.0:
        return 0.0
    r = p_down / p_up
    psi = 1.0
    if r > critical_ratio:
        z = (r - critical_ratio) / (1.0 - critical_ratio)
        psi = math.sqrt(max(0.0, 1.0 - z * z))
    return sign * conductance * rho0 * p_up * math.sqrt(t0 / temperature) * psi
