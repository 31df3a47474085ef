"""Closed, leaking chambers: the kernel's RK4 on Eq. (1) with the leakage alone, and the exact solutions it
is checked against (:mod:`pneu_sim.model.leakage`), used only by the tests.
"""
from __future__ import annotations

import numpy as np

from pneu_sim.base.jit import _jit
from pneu_sim.model.leakage import leak_flows
from pneu_sim.model.plant import CylinderParams


@_jit
def _closed_rhs(leak, krt, v_p, v_n, p_p, p_n):
    q_p, q_n = leak_flows(leak, p_p, p_n)
    return krt * q_p / v_p, krt * q_n / v_n


@_jit
def simulate_closed_chambers(leak, krt, volume_p_m3, volume_n_m3, p_p0, p_n0, substep_s, out):
    """Both chambers closed (valves shut, piston held) and leaking, with the kernel's RK4.

    Eq. (1) with ``q`` the leakage only and ``v = 0``.  Writes ``[P_p, P_n]``
    at ``t = k h`` into ``out`` (shape ``(steps + 1, 2)``).
    """
    pp = p_p0
    pn = p_n0
    out[0, 0] = pp
    out[0, 1] = pn
    h = substep_s
    for k in range(out.shape[0] - 1):
        a1, b1 = _closed_rhs(leak, krt, volume_p_m3, volume_n_m3, pp, pn)
        a2, b2 = _closed_rhs(leak, krt, volume_p_m3, volume_n_m3, pp + 0.5 * h * a1, pn + 0.5 * h * b1)
        a3, b3 = _closed_rhs(leak, krt, volume_p_m3, volume_n_m3, pp + 0.5 * h * a2, pn + 0.5 * h * b2)
        a4, b4 = _closed_rhs(leak, krt, volume_p_m3, volume_n_m3, pp + h * a3, pn + h * b3)
        pp += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        pn += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        out[k + 1, 0] = pp
        out[k + 1, 1] = pn


def drain_time_constant_s(g: float, cylinder: CylinderParams, volume_m3: float) -> float:
    """tau = V / (2 k r T g P_a) of a closed chamber leaking to atmosphere, s."""
    return volume_m3 / (2.0 * cylinder.krT * g * cylinder.exhaust_pressure_Pa)


def drain_exact_Pa(t_s: np.ndarray, g: float, cylinder: CylinderParams, volume_m3: float,
                   p0_Pa: float) -> np.ndarray:
    """Exact pressure of a closed chamber leaking to atmosphere (module docstring), Pa."""
    pa = cylinder.exhaust_pressure_Pa
    e = (p0_Pa - pa) / (p0_Pa + pa) * np.exp(-np.asarray(t_s) / drain_time_constant_s(g, cylinder, volume_m3))
    return pa * (1.0 + e) / (1.0 - e)


def equalization_time_constant_s(g: float, cylinder: CylinderParams, volume_m3: float,
                                 mean_pressure_Pa: float) -> float:
    """tau = V / (4 k r T g P_mean) of two equal closed chambers leaking into each other, s."""
    return volume_m3 / (4.0 * cylinder.krT * g * mean_pressure_Pa)
