"""LuGre friction as the kernel integrates it, against the LuGre ODE solved independently.

The kernel never integrates the bristle equation ``dz/dt = v - sigma_0 |v| z / g(v)`` with RK4 (it is stiff
while sliding); it takes the exact solution over each substep's displacement
(:func:`pneu_sim.model.friction.bristle_deflection`).  The reference here is the original ODE system
``[y, v, z]`` integrated by SciPy's implicit Radau method at tight tolerances (rtol 1e-10), a different
method on the model as published (Canudas de Wit, Olsson, Astrom, Lischinsky, IEEE TAC 40(3), 1995).

A 0.5 kg piston with the rig's friction values (``params/rig.yaml``, with ``model: lugre``: sigma_0 = 3.3e4 N/m,
F_S = 0.33 N, F_C = 0.3 N),
at the kernel's 0.5 ms substep.  Tests: pre-sliding (the rod creeps elastically below breakaway: a spring
``sigma_0``, with the hysteresis loop of force against displacement), breakaway under a force ramp,
stick-slip at low speed, steady sliding on the Stribeck curve, and the energy dissipated per cycle >= 0
(hypothesis over amplitudes and frequencies).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from friction_reference import simulate_mass
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from pneu_sim.model import kernel
from pneu_sim.model.friction import FrictionParams, bristle_deflection, lugre_force
from pneu_sim.model.params import InvalidField, load, params_dir

SUBSTEP_S = 0.5e-3
MASS_KG = 0.5


@pytest.fixture(scope="module")
def lugre() -> FrictionParams:
    return dataclasses.replace(load(FrictionParams, params_dir() / "rig.yaml", "friction"), model="lugre")


def _run(fr: FrictionParams, force: np.ndarray, b: float, mass: float = MASS_KG) -> np.ndarray:
    """``[y, v, F_f, z]`` at each force sample (0.5 ms apart), from rest at 0."""
    out = np.empty((len(force), 4))
    simulate_mass(fr.packed(), np.asarray(force, dtype=np.float64), mass, b, SUBSTEP_S, 0.0, 0.0, out)
    return out


def _g(fr: FrictionParams, v: float) -> float:
    return fr.coulomb_N + (fr.breakaway_N - fr.coulomb_N) * math.exp(
        -(abs(v) / fr.stribeck_velocity_m_per_s) ** fr.stribeck_exponent)


def _reference(fr: FrictionParams, force, t_end: float, b: float, mass: float = MASS_KG,
               spring=None) -> tuple[np.ndarray, np.ndarray]:
    """Radau solution of ``M v' = f(t) - b v - F(z, v)``, ``z' = v - sigma_0 |v| z / g(v)``, sampled every 0.5 ms.

    ``spring(t, y)``, if given, is added to ``f``.  Returns ``(t, [y, v, z, F_f])``.
    """
    s0, s1, s2 = fr.bristle_stiffness_N_per_m, fr.bristle_damping_Ns_per_m, fr.viscous_Ns_per_m

    def friction(z, v):
        zdot = v - s0 * abs(v) * z / _g(fr, v)
        return s0 * z + s1 * math.exp(-(v / fr.stribeck_velocity_m_per_s) ** 2) * zdot + s2 * v, zdot

    def rhs(t, x):
        y, v, z = x
        ff, zdot = friction(z, v)
        f = force(t) + (spring(t, y) if spring is not None else 0.0)
        return [v, (f - b * v - ff) / mass, zdot]

    t = np.arange(int(round(t_end / SUBSTEP_S)) + 1) * SUBSTEP_S
    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0, 0.0], method="Radau", t_eval=t, rtol=1e-10, atol=1e-13,
                    max_step=SUBSTEP_S)
    assert sol.success
    ff = np.array([friction(z, v)[0] for v, z in zip(sol.y[1], sol.y[2])])
    return t, np.vstack([sol.y, ff]).T


def test_parameters_and_their_rules(lugre, model) -> None:
    # pre-sliding displacement F_S / sigma_0 = 10 um (rig.yaml's estimate)
    assert lugre.presliding_displacement_m == pytest.approx(10e-6, rel=0.01)
    # bristle damping ratio 0.5 on the piston
    assert lugre.bristle_damping_Ns_per_m / (2 * math.sqrt(lugre.bristle_stiffness_N_per_m * model.cylinder.mass_kg)) \
        == pytest.approx(0.5, rel=0.01)
    with pytest.raises(InvalidField, match="bristle_stiffness_N_per_m"):
        FrictionParams(0.3, 0.33, 5e-3, 2.0, 0.0, 1e-3, model="lugre")
    with pytest.raises(InvalidField, match="model"):
        FrictionParams(0.3, 0.33, 5e-3, 2.0, 0.0, 1e-3, model="dahl")
    # scaling keeps the pre-sliding displacement; at 0 there is no friction left, not even bristle damping
    for k in (0.1, 3.0, 10.0):
        assert lugre.scaled(k).presliding_displacement_m == pytest.approx(lugre.presliding_displacement_m, rel=1e-12)
    none = lugre.scaled(0.0)
    fr = none.packed()
    for v in (-0.1, -1e-4, 0.0, 2e-3, 0.3):
        assert lugre_force(fr, bristle_deflection(fr, 0.0, 1e-3, v), v) == 0.0


def test_bristle_deflection_is_the_exact_solution(lugre) -> None:
    """Against the closed form integrated by quadrature: dz/dy = 1 - sign sigma_0 z / g at fixed g; bounded by g/sigma_0."""
    fr = lugre.packed()
    s0 = lugre.bristle_stiffness_N_per_m
    for v in (1e-4, 5e-3, 0.2):
        g = _g(lugre, v)
        for z0 in (-g / s0, 0.0, 0.5 * g / s0):
            for dy in (1e-7, 3e-6, 2e-5, 1e-3):
                sol = solve_ivp(lambda _y, z, g=g: [1.0 - s0 * z[0] / g], (0.0, dy), [z0], rtol=1e-12, atol=1e-16)
                np.testing.assert_allclose(bristle_deflection(fr, z0, dy, v), sol.y[0, -1], rtol=1e-8, atol=1e-15)
                back = bristle_deflection(fr, z0, -dy, v)
                assert -g / s0 - 1e-18 <= back <= g / s0 + 1e-18
    assert bristle_deflection(fr, 3e-6, 0.0, 0.0) == 3e-6


def test_presliding_is_a_spring_with_a_hysteresis_loop(lugre) -> None:
    """Force cycled at +-0.8 F_S (below breakaway): the rod moves a few micrometres, returns, and the loop
    of friction force against displacement has the reference's shape (Radau, within 2 % of the stroke).

    From rest it follows the virgin curve (slope sigma_0 at first).  The loop encloses a positive area."""
    amp, period = 0.8 * lugre.breakaway_N, 2.0
    force = lambda t: amp * math.sin(2 * math.pi * t / period)  # noqa: E731
    t_end = 2 * period
    b = 1.0  # a light damper: the bristles, not b, shape the loop
    t, ref = _reference(lugre, force, t_end, b)
    out = _run(lugre, np.array([force(x) for x in t]), b)
    stroke = np.ptp(ref[:, 0])
    assert 1e-6 < stroke < 4 * lugre.presliding_displacement_m     # micrometres, not a slide
    np.testing.assert_allclose(out[:, 0], ref[:, 0], atol=0.02 * stroke)
    np.testing.assert_allclose(out[:, 2], ref[:, 3], atol=0.02 * amp)
    # the virgin curve, loading from rest (the first quarter period, v << v_S so g = F_S): quasi-statically
    # F = F_S (1 - exp(-sigma_0 y / F_S)), initial slope sigma_0; within 3 % of the push (the sigma_1 term)
    first = t <= period / 4
    virgin = lugre.breakaway_N * (1.0 - np.exp(-lugre.bristle_stiffness_N_per_m * out[first, 0] / lugre.breakaway_N))
    np.testing.assert_allclose(out[first, 2], virgin, atol=0.03 * amp)
    last = t >= period                                                # the second cycle, closed loop
    area = np.trapezoid(out[last, 2], out[last, 0])
    ref_area = np.trapezoid(ref[last, 3], ref[last, 0])
    assert area > 0.0 and ref_area > 0.0
    assert area == pytest.approx(ref_area, rel=0.1)


def test_breakaway_under_a_force_ramp(lugre) -> None:
    """Force ramped at 0.5 N/s: the rod breaks away (v > 1 mm/s) when the reference does, within 5 ms,
    at a force between F_C and F_S + 5 %."""
    rate = 0.5
    t_end = 1.2
    b = 1.0
    t, ref = _reference(lugre, lambda t: rate * t, t_end, b)
    out = _run(lugre, rate * t, b)
    fast = 1e-3

    def onset(v):
        idx = np.nonzero(np.abs(v) > fast)[0]
        assert idx.size, "never broke away"
        return t[idx[0]]

    t_sim, t_ref = onset(out[:, 1]), onset(ref[:, 1])
    assert abs(t_sim - t_ref) <= 0.005
    assert lugre.coulomb_N <= rate * t_sim <= 1.05 * lugre.breakaway_N
    before = t < 0.5 * t_ref
    assert np.max(np.abs(out[before, 0])) < lugre.presliding_displacement_m  # creeping, not sliding


def test_stick_slip_at_low_speed() -> None:
    """The classic test of the 1995 paper (its example: 1 kg, sigma_0 = 1e5 N/m, sigma_1 = sqrt(1e5) N s/m,
    sigma_2 = 0.4 N s/m, F_C = 1 N, F_S = 1.5 N, v_S = 1 mm/s; pulled through a 2 N/m spring whose end moves at
    0.1 m/s): it sticks and slips, with the reference's period and amplitude within 3 %, and is at rest
    (|v| < 5 mm/s) part of each cycle.  The rig's own friction (F_S = 1.1 F_C, graphite in glass) has too small a
    Stribeck drop to stick-slip against the plant's damping; that is the point of that cylinder."""
    fr = FrictionParams(1.0, 1.5, 1e-3, 2.0, 0.4, 1e-3, model="lugre", bristle_stiffness_N_per_m=1e5,
                        bristle_damping_Ns_per_m=math.sqrt(1e5))
    mass, k, v_drive, t_end, b = 1.0, 2.0, 0.1, 30.0, 0.0
    t, ref = _reference(fr, lambda t: 0.0, t_end, b, mass=mass, spring=lambda t, y: k * (v_drive * t - y))
    out = _spring_run(fr.packed(), k, v_drive, b, len(t), mass=mass)

    def cycles(y, v):
        slips = np.nonzero((v[1:] > 2 * v_drive) & (v[:-1] <= 2 * v_drive))[0]
        assert slips.size >= 3, "no stick-slip"
        return np.diff(t[slips]).mean(), slips

    p_sim, slips = cycles(out[:, 0], out[:, 1])
    p_ref, _ = cycles(ref[:, 0], ref[:, 1])
    assert p_sim == pytest.approx(p_ref, rel=0.03)
    late = t > t[slips[1]]
    jump_sim = np.ptp(out[late, 0] - v_drive * t[late])
    jump_ref = np.ptp(ref[late, 0] - v_drive * t[late])
    assert jump_sim == pytest.approx(jump_ref, rel=0.03)
    one = (t >= t[slips[1]]) & (t < t[slips[2]])
    assert np.mean(np.abs(out[one, 1]) < 5e-3) > 0.3


def _spring_run(fr: np.ndarray, k: float, v_drive: float, b: float, n: int, mass: float = MASS_KG) -> np.ndarray:
    """``[y, v]`` of the rod pulled through spring ``k`` whose end moves at ``v_drive``, with the kernel's scheme:
    RK4 on ``[y, v]`` with the bristles held (:func:`friction_reference._mass_rhs`, the spring force at each
    stage's own state), then :func:`pneu_sim.model.friction.bristle_update` after each 0.5 ms substep."""
    from friction_reference import _mass_rhs

    from pneu_sim.model.friction import bristle_update

    h = SUBSTEP_S
    x = np.zeros(4)
    out = np.zeros((n, 2))
    d = [np.empty(4) for _ in range(4)]
    for i in range(1, n):
        t0 = (i - 1) * h
        stage = x
        for j, (dt, frac) in enumerate(((0.0, 0.5), (0.5, 0.5), (0.5, 1.0), (1.0, None))):
            _mass_rhs(fr, stage, k * (v_drive * (t0 + dt * h) - stage[0]), b, mass, d[j])
            if frac is not None:
                stage = x + frac * h * d[j]
        x = x + h / 6.0 * (d[0] + 2 * d[1] + 2 * d[2] + d[3])
        bristle_update(fr, x, 2, x[0], x[1])
        out[i] = x[0], x[1]
    return out


@pytest.mark.parametrize("force_N", [0.4, 1.5, -3.0])
def test_steady_sliding_is_the_stribeck_curve(lugre, model, force_N: float) -> None:
    """A constant push beyond F_S with the plant's b: the steady velocity solves f = b v + g(v) sign v (z at
    g / sigma_0 exactly: sliding LuGre is the static curve)."""
    from scipy.optimize import brentq

    b = model.cylinder.viscous_friction_Ns_per_m
    out = _run(lugre, np.full(int(0.5 / SUBSTEP_S) + 1, force_N), b)
    v_expected = brentq(lambda v: b * v + math.copysign(_g(lugre, v), v) - force_N, math.copysign(1e-9, force_N),
                        force_N / b, xtol=1e-15)
    np.testing.assert_allclose(out[-1, 1], v_expected, rtol=1e-6)
    np.testing.assert_allclose(out[-1, 3], math.copysign(_g(lugre, v_expected), force_N)
                               / lugre.bristle_stiffness_N_per_m, rtol=1e-6)


@settings(max_examples=40, deadline=None)
@given(amplitude_N=st.floats(0.05, 5.0), frequency_Hz=st.floats(0.2, 40.0), b=st.sampled_from([0.0, 1.0, 50.0]))
def test_energy_dissipated_per_cycle_is_not_negative(lugre, amplitude_N: float, frequency_Hz: float,
                                                      b: float) -> None:
    """Over whole cycles of a sinusoidal push, what the friction took (its force times the rod's displacement,
    less the energy left in the bristles' spring) is >= 0, in pre-sliding (small pushes) and sliding (large):
    the model never gives energy back that it did not store."""
    cycles = 3
    n = int(round(cycles / frequency_Hz / SUBSTEP_S)) + 1
    t = np.arange(n) * SUBSTEP_S
    out = _run(lugre, amplitude_N * np.sin(2 * math.pi * frequency_Hz * t), b)
    y, f, z = out[:, 0], out[:, 2], out[:, 3]
    work = np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(y))
    stored = 0.5 * lugre.bristle_stiffness_N_per_m * z[-1] ** 2
    scale = lugre.breakaway_N * (np.ptp(y) + lugre.presliding_displacement_m)
    assert work - stored >= -1e-3 * scale


def test_the_rig_cylinder_creeps_in_presliding_instead_of_freezing(model) -> None:
    """In the kernel: a rod held by friction (no load, valve slightly open) deflects its bristles, so its
    position follows the pressure force (F / sigma_0), which Karnopp's model would freeze at exactly 0."""
    from pneu_sim.drivers.sim_plant import SimulatedCylinder

    fr = dataclasses.replace(load(FrictionParams, params_dir() / "rig.yaml", "friction"), model="lugre")
    big = fr.scaled(100.0)  # breakaway 33 N: the gas force below it, the rod stays in pre-sliding
    rest = []
    for friction in (big, dataclasses.replace(big, model="karnopp")):
        cyl = SimulatedCylinder(model.cylinder, model.valve, 0.05, substeps=model.substeps, friction=friction,
                                period_s=model.period_ns / 1e9)
        t = 0
        cyl.write(0.05)
        for _ in range(500):
            cyl.advance(t, t + model.period_ns)
            t += model.period_ns
        x = cyl.state
        assert np.all(np.isfinite(x))
        rest.append((x[kernel.Y] - 0.05, model.cylinder.piston_area_m2 * (x[kernel.PP] - x[kernel.PN])))
    (dy_lugre, force_lugre), (dy_karnopp, _f) = rest
    assert dy_karnopp == 0.0
    assert 0.0 < abs(force_lugre) < big.breakaway_N
    # the bristles hold the gas force less the plant damper's (at rest): dy = F / sigma_0 within 5 %
    assert dy_lugre == pytest.approx(force_lugre / big.bristle_stiffness_N_per_m, rel=0.05)


@pytest.mark.skipif(not kernel.JIT, reason="numba not active")
def test_compiled_matches_python(lugre) -> None:
    fr = lugre.packed()
    for z0, dy, v in [(0.0, 1e-6, 0.0), (3e-6, -2e-5, -1e-3), (-5e-6, 1e-3, 0.2)]:
        assert bristle_deflection(fr, z0, dy, v) == bristle_deflection.py_func(fr, z0, dy, v)
        assert lugre_force(fr, z0, v) == lugre_force.py_func(fr, z0, v)
