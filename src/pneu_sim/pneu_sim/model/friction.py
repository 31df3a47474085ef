"""Cylinder friction: LuGre (pre-sliding bristles, Stribeck) or Stribeck plus Karnopp's stick model.

The paper ignores stiction because its Airpel cylinders have none to speak
of (graphite piston in a glass bore); its authors then blame "some
additional friction" (and leakage) for the real rig's instability in contact
at 100 ms delay.  This module gives the kernel a friction force ``F_f`` for
Eq. (1), ``M a = S (P_p - P_n) - F_f - f_ext``, that can hold the rod.

Both models share the static Stribeck curve (Armstrong-Helouvry, Dupont,
Canudas de Wit, "A survey of models, analysis tools and compensation methods
for the control of machines with friction", Automatica 30(7), 1083-1138,
1994)::

    g(v) = F_C + (F_S - F_C) exp(-|v / v_S|^delta),    F_f(v) = sign(v) g(v) + sigma_2 v   (steady sliding)

LuGre (``model: lugre``, the default of ``rig.yaml``)
-----------------------------------------------------
Canudas de Wit, Olsson, Astrom, Lischinsky, "A new model for control of
systems with friction", IEEE TAC 40(3), 419-425, 1995: the contact's
asperities are bristles of mean deflection ``z``::

    dz/dt = v - sigma_0 |v| z / g(v)
    F_f   = sigma_0 z + sigma_1(v) dz/dt + sigma_2 v,     sigma_1(v) = sigma_1 exp(-(v / v_S)^2)

Under a force below breakaway the rod does not stick dead: it deflects the
bristles, ``F_f ~ sigma_0 x`` for a displacement ``x`` much smaller than
``F_S / sigma_0`` (pre-sliding; the hysteresis of the force against the
displacement), and a force held a while above ``F_C`` makes it slide.  So a
pressure change in stick still reaches the force sensor through the bristles
(a stuck rod is a spring, not a wall).  ``sigma_1`` decays with speed, as the
authors propose, so that the bristle damping does not add friction in sliding
and the map ``v -> F_f`` stays dissipative (tests: energy per cycle >= 0).

Integration.  The bristle equation is stiff while sliding (its relaxation
rate ``sigma_0 |v| / g`` is ``1e4 1/s`` at 0.1 m/s with ``sigma_0 = 3e4 N/m``,
``g = 0.3 N``: ``lambda h = 5`` at the kernel's 0.5 ms substep, beyond the
explicit RK4's limit).  It is integrated exactly instead: written in the
displacement, ``dz/dy = 1 - sign(dy) sigma_0 z / g``, it is linear, and over
a displacement ``dy`` with ``g`` held::

    z(dy) = z_s + (z_0 - z_s) exp(-sigma_0 |dy| / g),      z_s = sign(dy) g / sigma_0

(:func:`bristle_deflection`).  The kernel keeps two friction states, the
deflection ``z_0`` and the rod's position ``y_0`` when it was taken; they do
not change inside a substep (derivative 0), every evaluation of the forces
uses ``z(y - y_0)`` at its own state, and after each substep ``z_0`` and
``y_0`` move to the substep's end (:func:`bristle_update`).  ``|z| <=
g / sigma_0`` always (no overshoot at any step), and only the bristle
spring ``sigma_0`` on the moving mass is left to the explicit integrator
(a 36 Hz element on 0.5 kg, far inside its limit;
:func:`pneu_sim.model.substeps.mechanical_elements` counts it).

Karnopp (``model: karnopp``)
----------------------------
Sliding (``|v| >= dv``): the Stribeck curve.  Sticking (``|v| < dv``):
Karnopp's zero-velocity band (D. Karnopp, "Computer simulation of stick-slip
friction in mechanical dynamic systems", ASME J. Dyn. Syst. Meas. Control
107(1), 100-103, 1985): the friction balances the applied force ``f_a``
(every other force on the moving body) up to the breakaway force,
``F_f = sat(f_a, F_S)``; :func:`stick_velocity` zeroes the velocity at the
end of each RK4 substep while ``|f_a| <= F_S``, so a held rod does not creep
at all.  It has no state and no compliance: a stuck rod is rigid, its sensed
force frozen with the body it holds.  It is kept for comparison (the rig
study's "friction holds the ring" came from it).  The band must be wider than
the velocity a sticking body gains in one substep, ``dv >= (F_S + F_C) h / M``.

Kernel use: in ``rhs``, after the other forces ``f_a`` on the piston are
summed, ``a = (f_a - F_f) / M_total`` with ``F_f`` from :func:`lugre_force`
or :func:`friction_force`; after each substep :func:`bristle_update` (LuGre)
or :func:`stick_velocity` (Karnopp).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from pneu_sim.base.jit import _jit
from pneu_sim.model.params import InvalidField, non_negative, positive

# Packed layout (see FrictionParams.packed).
F_COULOMB, F_BREAKAWAY, F_STRIBECK_V, F_STRIBECK_EXP, F_VISCOUS, F_STICK_V, F_MODEL, F_BRISTLE_K, F_BRISTLE_B = \
    range(9)
FRICTION_PACK_SIZE = 9
"""Length of :meth:`FrictionParams.packed`."""
MODELS = ("karnopp", "lugre")
"""Friction models; the packed ``F_MODEL`` is the index."""
LUGRE = 1.0
"""Packed ``F_MODEL`` of LuGre."""
FRICTION_STATES = 2
"""States LuGre adds to the kernel: the bristle deflection ``z_0`` (m) and the rod position ``y_0`` (m) it was
taken at."""


@dataclass(frozen=True)
class FrictionParams:
    """Friction of the piston and what moves with it: LuGre or Stribeck + Karnopp (module docstring).

    Attributes
    ----------
    coulomb_N : float
        F_C, sliding friction at high speed, N.
    breakaway_N : float
        F_S, static (breakaway) friction, N; ``>= coulomb_N``.
    stribeck_velocity_m_per_s : float
        v_S, velocity scale of the fall from F_S to F_C, m/s.
    stribeck_exponent : float
        delta, shape of that fall (2: Gaussian, 1: exponential), dimensionless.
    viscous_Ns_per_m : float
        sigma_2, viscous friction on top of the plant's own ``b``, N s/m.
    stick_velocity_m_per_s : float
        dv, half-width of Karnopp's zero-velocity band, m/s (Karnopp only).
    model : str
        ``lugre`` or ``karnopp`` (:data:`MODELS`).
    bristle_stiffness_N_per_m : float
        sigma_0, LuGre's pre-sliding stiffness, N/m (> 0 with LuGre).
    bristle_damping_Ns_per_m : float
        sigma_1, LuGre's bristle damping at rest, N s/m.
    """

    coulomb_N: float
    breakaway_N: float
    stribeck_velocity_m_per_s: float
    stribeck_exponent: float
    viscous_Ns_per_m: float
    stick_velocity_m_per_s: float
    model: str = "karnopp"
    bristle_stiffness_N_per_m: float = 0.0
    bristle_damping_Ns_per_m: float = 0.0

    def __post_init__(self) -> None:
        non_negative(self, "coulomb_N", "breakaway_N", "viscous_Ns_per_m", "bristle_stiffness_N_per_m",
                     "bristle_damping_Ns_per_m")
        positive(self, "stribeck_velocity_m_per_s", "stribeck_exponent", "stick_velocity_m_per_s")
        if self.breakaway_N < self.coulomb_N:
            raise InvalidField("breakaway_N", "must be >= coulomb_N")
        if self.model not in MODELS:
            raise InvalidField("model", f"must be one of {', '.join(MODELS)}, got {self.model!r}")
        if self.model == "lugre" and not self.bristle_stiffness_N_per_m > 0.0:
            raise InvalidField("bristle_stiffness_N_per_m", "must be > 0 with model lugre")

    @property
    def is_lugre(self) -> bool:
        return self.model == "lugre"

    @property
    def presliding_displacement_m(self) -> float:
        """``F_S / sigma_0``: the bristles' deflection at breakaway (LuGre), m."""
        return self.breakaway_N / self.bristle_stiffness_N_per_m if self.is_lugre else 0.0

    def scaled(self, factor: float) -> FrictionParams:
        """This friction with ``F_C`` and ``F_S`` times ``factor`` (>= 0).

        LuGre keeps its pre-sliding displacement (``sigma_0`` times ``factor``) and its bristle damping
        ratio on a given mass (``sigma_1`` times ``sqrt(factor)``); at 0 the bristles neither push nor
        damp.  Karnopp's band widens with a larger friction (``dv >= (F_S + F_C) h / M``).
        """
        if not factor >= 0.0:
            raise ValueError(f"friction factor must be >= 0, got {factor!r}")
        stiffness = self.bristle_stiffness_N_per_m * factor if factor > 0.0 else self.bristle_stiffness_N_per_m
        return dataclasses.replace(
            self, coulomb_N=self.coulomb_N * factor, breakaway_N=self.breakaway_N * factor,
            stick_velocity_m_per_s=self.stick_velocity_m_per_s * max(1.0, factor),
            bristle_stiffness_N_per_m=stiffness, bristle_damping_Ns_per_m=self.bristle_damping_Ns_per_m * math.sqrt(factor))

    def packed(self) -> np.ndarray:
        """``[F_C, F_S, v_S, delta, sigma_2, dv, model, sigma_0, sigma_1]`` for the kernel functions."""
        return np.array([self.coulomb_N, self.breakaway_N, self.stribeck_velocity_m_per_s,
                         self.stribeck_exponent, self.viscous_Ns_per_m, self.stick_velocity_m_per_s,
                         float(MODELS.index(self.model)), self.bristle_stiffness_N_per_m,
                         self.bristle_damping_Ns_per_m], dtype=np.float64)

    def min_mass_kg(self, substep_s: float) -> float:
        """Smallest moving mass for which ``dv`` catches a sticking body within one substep, kg."""
        return (self.breakaway_N + self.coulomb_N) * substep_s / self.stick_velocity_m_per_s


@_jit
def stribeck_force(fr, v):
    """Sliding friction ``F_f(v)`` of the Stribeck curve, N (odd in v, 0 at v = 0).

    Parameters
    ----------
    fr : float64[FRICTION_PACK_SIZE]
        :meth:`FrictionParams.packed`.
    v : float
        Sliding velocity, m/s.
    """
    if v == 0.0:
        return 0.0
    fc = fr[0]
    level = fc + (fr[1] - fc) * np.exp(-(abs(v) / fr[2]) ** fr[3])
    if v < 0.0:
        level = -level
    return level + fr[4] * v


@_jit
def friction_force(fr, v, f_applied):
    """Friction force ``F_f`` of Eq. (1) (opposes motion: ``M a = f_applied - F_f``), N.

    Parameters
    ----------
    fr : float64[FRICTION_PACK_SIZE]
        :meth:`FrictionParams.packed`.
    v : float
        Piston velocity, m/s.
    f_applied : float
        Sum of every other force on the moving body along +y (pressure
        force, plant damping, load, environment), N.

    Returns
    -------
    float
        Inside the band ``|v| < dv``: ``f_applied`` clipped to ``+-F_S`` (the
        body holds, or breaks away with ``F_S``); outside, the Stribeck curve.
    """
    if abs(v) < fr[5]:
        fs = fr[1]
        if f_applied > fs:
            return fs
        if f_applied < -fs:
            return -fs
        return f_applied
    return stribeck_force(fr, v)


@_jit
def stribeck_level(fr, v):
    """``g(v) = F_C + (F_S - F_C) exp(-|v / v_S|^delta)``, N (>= 0, even in v)."""
    fc = fr[0]
    return fc + (fr[1] - fc) * np.exp(-(abs(v) / fr[2]) ** fr[3])


@_jit
def bristle_deflection(fr, z0, dy, v):
    """LuGre's bristle deflection after the rod moved ``dy`` from where it was ``z0``, m.

    Exact solution of ``dz/dy = 1 - sign(dy) sigma_0 z / g`` with ``g = g(v)``
    held (module docstring); ``z0`` itself for ``dy = 0``, and 0 without friction
    (``g = 0``).
    """
    g = stribeck_level(fr, v)
    if not g > 0.0:
        return 0.0
    if dy == 0.0:
        return z0
    k = fr[7]
    zs = g / k if dy > 0.0 else -g / k
    return zs + (z0 - zs) * np.exp(-k * abs(dy) / g)


@_jit
def lugre_force(fr, z, v):
    """LuGre's friction force at deflection ``z`` (m) and velocity ``v`` (m/s), N (opposes motion)."""
    g = stribeck_level(fr, v)
    k = fr[7]
    zdot = v - k * abs(v) * z / g if g > 0.0 else v
    return k * z + fr[8] * np.exp(-(v / fr[2]) ** 2) * zdot + fr[4] * v


@_jit
def bristle_update(fr, x, offset, y, v):
    """After a substep: ``x[offset] = z(y - x[offset + 1])`` and ``x[offset + 1] = y`` (the new anchor)."""
    x[offset] = bristle_deflection(fr, x[offset], y - x[offset + 1], v)
    x[offset + 1] = y


@_jit
def stick_velocity(fr, v, f_applied):
    """Velocity after Karnopp's stick test at the end of a substep, m/s.

    0 when the body is inside the band and the applied force does not
    exceed the breakaway force (it sticks), else ``v`` unchanged.
    """
    if abs(v) < fr[5] and abs(f_applied) <= fr[1]:
        return 0.0
    return v
