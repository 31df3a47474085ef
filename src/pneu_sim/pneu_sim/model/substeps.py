"""How many RK4 substeps a simulated side needs: every linear mechanical element inside the stability region.

The kernel (:mod:`pneu_sim.model.kernel`) integrates the rod with its hand, the rod on the obstacle and the
obstacle's body alone explicitly, with classical RK4; an element whose fastest rate ``|lambda|`` times the
substep ``h`` leaves RK4's stability region blows up (a light body behind a stiff, damped obstacle did,
silently).  :func:`required_substeps` gives the least count that keeps ``|lambda| h <= RK4_STEP_LIMIT``;
:class:`pneu_sim.drivers.sim_plant.SimulatedCylinder` takes at least that many, and
:func:`pneu_sim.config.loader.load_model` refuses parameter files that would need more than ``MAX_SUBSTEPS``.
"""
from __future__ import annotations

import math

from pneu_sim.model.environment import EnvironmentParams
from pneu_sim.model.friction import FrictionParams
from pneu_sim.model.hand import HandParams
from pneu_sim.model.plant import CylinderParams

RK4_STEP_LIMIT = 2.0
"""The largest ``|lambda| h`` allowed for a mechanical element: classical RK4 is stable up to 2.785 on the
negative real axis and 2.83 on the imaginary one (its stability region); 2 keeps a margin."""
MAX_SUBSTEPS = 1000
"""More substeps per period than this and a scenario is refused (:func:`required_substeps`)."""


def fastest_rate_per_s(mass_kg: float, damping_Ns_per_m: float, stiffness_N_per_m: float) -> float:
    """Largest ``|lambda|`` of ``M x'' + B x' + K x = 0``, 1/s (0 for a massless element).

    Underdamped: ``sqrt(K / M)`` (both roots have that modulus); overdamped: ``B/(2M) + sqrt((B/2M)^2 - K/M)``.
    """
    if not mass_kg > 0.0:
        return 0.0
    a = damping_Ns_per_m / (2.0 * mass_kg)
    w2 = stiffness_N_per_m / mass_kg
    disc = a * a - w2
    return a + math.sqrt(disc) if disc > 0.0 else math.sqrt(w2)


def mechanical_elements(cylinder: CylinderParams, hand: HandParams | None = None,
                        environment: EnvironmentParams | None = None,
                        friction: FrictionParams | None = None) -> list[tuple[str, float]]:
    """``(name, fastest rate in 1/s)`` of each linear mechanical element the kernel integrates explicitly:
    the rod with the hand (master), the rod and the obstacle's body in contact, the body alone after a release,
    and the bare rod on LuGre's bristles (``sigma_0``, ``sigma_1``; the lightest mass they hold)."""
    m, b = cylinder.mass_kg, cylinder.viscous_friction_Ns_per_m
    out = []
    if friction is not None and friction.is_lugre:
        out.append(("the rod on its friction's bristles",
                    fastest_rate_per_s(m, b + friction.bristle_damping_Ns_per_m + friction.viscous_Ns_per_m,
                                       friction.bristle_stiffness_N_per_m)))
    if hand is not None:
        out.append(("the hand on the rod", fastest_rate_per_s(m + hand.mass_kg, b + hand.damping_Ns_per_m,
                                                              hand.stiffness_N_per_m)))
    if environment is not None and not environment.is_free:
        e = environment
        out.append(("the rod on the obstacle", fastest_rate_per_s(m + e.mass_kg, b + e.damping_Ns_per_m,
                                                                  e.stiffness_N_per_m)))
        out.append(("the obstacle's body alone", fastest_rate_per_s(e.mass_kg, e.damping_Ns_per_m,
                                                                    e.stiffness_N_per_m)))
    return out


def required_substeps(period_s: float, cylinder: CylinderParams, hand: HandParams | None = None,
                      environment: EnvironmentParams | None = None,
                      friction: FrictionParams | None = None) -> tuple[int, str]:
    """The least RK4 substeps per ``period_s`` that keep every mechanical element stable
    (``|lambda| h <= RK4_STEP_LIMIT``), and the element that sets it (``""`` when none needs more than one)."""
    n, which = 1, ""
    for name, rate in mechanical_elements(cylinder, hand, environment, friction):
        k = max(1, math.ceil(period_s * rate / RK4_STEP_LIMIT))
        if k > n:
            n, which = k, name
    return n, which
