"""A mass under friction, integrated as the kernel integrates it (RK4, then the stick test or the bristle
update): the harness of :mod:`pneu_sim.model.friction`'s tests, used only by them.
"""
from __future__ import annotations

import numpy as np

from pneu_sim.base.jit import _jit
from pneu_sim.model.friction import (
    LUGRE,
    bristle_deflection,
    bristle_update,
    friction_force,
    lugre_force,
    stick_velocity,
)


@_jit
def _mass_rhs(fr, x, f_applied, damping, mass, out):
    f = f_applied - damping * x[1]
    out[0] = x[1]
    if fr[6] == LUGRE:
        out[1] = (f - lugre_force(fr, bristle_deflection(fr, x[2], x[0] - x[3], x[1]), x[1])) / mass
    else:
        out[1] = (f - friction_force(fr, x[1], f)) / mass
    out[2] = 0.0
    out[3] = 0.0


@_jit
def simulate_mass(fr, force_N, mass_kg, damping_Ns_per_m, substep_s, y0, v0, out):
    """A mass under friction, a plant damper and a sampled external force, as the kernel integrates it.

    ``M a = f(t) - b v - F_f``; the force is linear between its samples
    ``force_N[k]`` at ``t = k h`` (``h = substep_s``); RK4, and after every
    substep the stick test (Karnopp) or the bristle update (LuGre, bristles
    relaxed at the start).  Writes ``[y, v, F_f, z]`` at every sample into
    ``out`` (shape ``(len(force_N), 4)``; ``z`` is 0 with Karnopp), ``F_f``
    the friction force at the sample, N.
    """
    x = np.zeros(4)
    tmp = np.empty(4)
    k1 = np.empty(4)
    k2 = np.empty(4)
    k3 = np.empty(4)
    k4 = np.empty(4)
    x[0] = y0
    x[1] = v0
    x[3] = y0
    lugre = fr[6] == LUGRE
    h = substep_s
    for k in range(force_N.shape[0]):
        if k > 0:
            f0 = force_N[k - 1]
            f1 = force_N[k]
            fm = 0.5 * (f0 + f1)
            _mass_rhs(fr, x, f0, damping_Ns_per_m, mass_kg, k1)
            for i in range(4):
                tmp[i] = x[i] + 0.5 * h * k1[i]
            _mass_rhs(fr, tmp, fm, damping_Ns_per_m, mass_kg, k2)
            for i in range(4):
                tmp[i] = x[i] + 0.5 * h * k2[i]
            _mass_rhs(fr, tmp, fm, damping_Ns_per_m, mass_kg, k3)
            for i in range(4):
                tmp[i] = x[i] + h * k3[i]
            _mass_rhs(fr, tmp, f1, damping_Ns_per_m, mass_kg, k4)
            for i in range(4):
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if lugre:
                bristle_update(fr, x, 2, x[0], x[1])
            else:
                x[1] = stick_velocity(fr, x[1], f1 - damping_Ns_per_m * x[1])
        out[k, 0] = x[0]
        out[k, 1] = x[1]
        if lugre:
            out[k, 2] = lugre_force(fr, x[2], x[1])
            out[k, 3] = x[2]
        else:
            f = force_N[k] - damping_Ns_per_m * x[1]
            out[k, 2] = friction_force(fr, x[1], f)
            out[k, 3] = 0.0
