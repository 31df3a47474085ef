"""Karnopp's stick model (Stribeck + Karnopp) in the kernel's fixed-step RK4.

A 0.5 kg piston (the plant's mass) with the plant's viscous ``b`` and the
rig's friction (``params/rig.yaml``'s values with ``model: karnopp``),
integrated at 0.5 ms substeps with the stick test after each substep, as the
kernel would.  LuGre is tested in ``test_sim_lugre.py``.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from friction_reference import simulate_mass
from scipy.optimize import brentq

from pneu_sim.model import kernel
from pneu_sim.model.friction import FrictionParams, friction_force, stick_velocity, stribeck_force
from pneu_sim.model.params import InvalidField, load, params_dir

SUBSTEP_S = 0.5e-3
HOLD_TOLERANCE_M = 1e-12      # "no motion": nothing but rounding
RAMP_N_PER_S = 0.5            # slow: F_S is reached after 0.66 s, 66 plant time constants M / b


@pytest.fixture(scope="module")
def friction() -> FrictionParams:
    return dataclasses.replace(load(FrictionParams, params_dir() / "rig.yaml", "friction"), model="karnopp")


def _run(fr: FrictionParams, force: np.ndarray, mass: float, b: float, y0: float = 0.0,
         v0: float = 0.0) -> np.ndarray:
    out = np.empty((len(force), 4))
    simulate_mass(fr.packed(), np.asarray(force, dtype=np.float64), mass, b, SUBSTEP_S, y0, v0, out)
    return out[:, :2]


def _stribeck(fr: FrictionParams, v: float) -> float:
    level = fr.coulomb_N + (fr.breakaway_N - fr.coulomb_N) * math.exp(
        -(abs(v) / fr.stribeck_velocity_m_per_s) ** fr.stribeck_exponent)
    return math.copysign(level, v) + fr.viscous_Ns_per_m * v


def test_rig_values_are_consistent(friction, model) -> None:
    """The band catches a sticking piston within one substep (the rule in rig.yaml)."""
    assert friction.min_mass_kg(SUBSTEP_S) <= model.cylinder.mass_kg
    assert friction.coulomb_N <= friction.breakaway_N
    with pytest.raises(InvalidField, match="breakaway_N"):
        FrictionParams(0.3, 0.2, 5e-3, 2.0, 0.0, 1e-3)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_stiction_holds_below_breakaway_then_slides(friction, model, sign: float) -> None:
    m, b = model.cylinder.mass_kg, model.cylinder.viscous_friction_Ns_per_m
    duration = 2.0
    t = np.arange(int(round(duration / SUBSTEP_S)) + 1) * SUBSTEP_S
    force = sign * RAMP_N_PER_S * t
    out = _run(friction, force, m, b)
    y, v = sign * out[:, 0], sign * out[:, 1]
    t_break = friction.breakaway_N / RAMP_N_PER_S

    held = t <= t_break
    assert np.all(np.abs(out[held, 0]) <= HOLD_TOLERANCE_M)   # not a nanometre before F_S
    assert np.all(out[held, 1] == 0.0)
    moving = np.nonzero(np.abs(out[:, 0]) > HOLD_TOLERANCE_M)[0]
    assert t[moving[0]] <= t_break + SUBSTEP_S                # it lets go within one substep of F_S
    assert np.all(np.diff(y[moving[0]:]) >= 0.0)              # and slides on, in the pushed direction
    assert v[-1] > 10.0 * friction.stick_velocity_m_per_s
    # sliding quasi-statically (M / b = 10 ms << ramp): f = b v + F_f(v)
    residual = abs(force[-1] - b * out[-1, 1] - _stribeck(friction, out[-1, 1]))
    assert residual <= m * RAMP_N_PER_S / b * 1.05           # inertia of the ramp: M a = M f' / b


def test_constant_force_below_breakaway_never_moves(friction, model) -> None:
    m, b = model.cylinder.mass_kg, model.cylinder.viscous_friction_Ns_per_m
    n = int(round(1.0 / SUBSTEP_S)) + 1
    for f in (0.99 * friction.breakaway_N, -0.99 * friction.breakaway_N, friction.coulomb_N):
        out = _run(friction, np.full(n, f), m, b)
        assert np.all(np.abs(out[:, 0]) <= HOLD_TOLERANCE_M)
    # a slowly creeping piston (inside the band) is caught at the end of its first substep
    v0 = 0.5 * friction.stick_velocity_m_per_s
    out = _run(friction, np.full(n, 0.9 * friction.breakaway_N), m, b, v0=v0)
    assert np.all(out[1:, 1] == 0.0)
    assert 0.0 < out[-1, 0] <= v0 * SUBSTEP_S


def test_sliding_piston_comes_to_rest_and_stays(friction, model) -> None:
    m, b = model.cylinder.mass_kg, model.cylinder.viscous_friction_Ns_per_m
    n = int(round(0.5 / SUBSTEP_S)) + 1
    out = _run(friction, np.full(n, 0.5 * friction.coulomb_N), m, b, v0=0.05)
    stopped = np.nonzero(out[:, 1] == 0.0)[0]
    assert stopped.size and np.all(out[stopped[0]:, 1] == 0.0)
    assert np.all(out[stopped[0]:, 0] == out[stopped[0], 0])
    # stopping distance of M v' = f - b v - F_C (v stays above v_S only briefly; bounded by F_C and F_S)
    f = 0.5 * friction.coulomb_N
    bound = [m / b * (0.05 - (friction.breakaway_N - f) / b * math.log(1.0 + 0.05 * b / (friction.breakaway_N - f))),
             m / b * (0.05 - (friction.coulomb_N - f) / b * math.log(1.0 + 0.05 * b / (friction.coulomb_N - f)))]
    assert bound[0] - 1e-6 <= out[-1, 0] <= bound[1] + 1e-6


@pytest.mark.parametrize("force_N", [0.4, 0.5, 0.8, 1.5, 3.0, -0.4, -1.5])
def test_steady_sliding_follows_the_stribeck_curve(friction, model, force_N: float) -> None:
    """Constant push beyond F_S: the piston settles where f = b v + F_f(v), F_f the Stribeck curve."""
    m, b = model.cylinder.mass_kg, model.cylinder.viscous_friction_Ns_per_m
    n = int(round(0.5 / SUBSTEP_S)) + 1   # 50 time constants M / b
    out = _run(friction, np.full(n, force_N), m, b)
    v_sim = out[-1, 1]
    v_expected = brentq(lambda v: b * v + _stribeck(friction, v) - force_N,
                        math.copysign(friction.stick_velocity_m_per_s, force_N),
                        force_N / b, xtol=1e-15)
    np.testing.assert_allclose(v_sim, v_expected, rtol=1e-6)
    np.testing.assert_allclose(force_N - b * v_sim, _stribeck(friction, v_sim), atol=1e-6)


def test_friction_force_is_the_stribeck_curve_outside_the_band(friction) -> None:
    fr = friction.packed()
    dv = friction.stick_velocity_m_per_s
    for v in np.concatenate([np.geomspace(dv, 1.0, 40), -np.geomspace(dv, 1.0, 40)]):
        expected = _stribeck(friction, v)
        assert friction_force(fr, v, 123.0) == pytest.approx(expected, rel=1e-12)
        assert stribeck_force(fr, v) == pytest.approx(expected, rel=1e-12)
        assert stick_velocity(fr, v, 0.0) == v
    # limits of the curve: F_S at rest, F_C when fast (v >> v_S)
    assert stribeck_force(fr, 1e-9) == pytest.approx(friction.breakaway_N, rel=1e-9)
    fast = 100.0 * friction.stribeck_velocity_m_per_s
    assert stribeck_force(fr, fast) == pytest.approx(friction.coulomb_N + friction.viscous_Ns_per_m * fast, rel=1e-12)
    # inside the band: balances the applied force up to F_S, then F_S
    assert friction_force(fr, 0.0, 0.2) == 0.2
    assert friction_force(fr, 0.5 * dv, -5.0) == -friction.breakaway_N
    assert stick_velocity(fr, 0.5 * dv, 0.99 * friction.breakaway_N) == 0.0
    assert stick_velocity(fr, 0.5 * dv, 1.01 * friction.breakaway_N) == 0.5 * dv


@pytest.mark.skipif(not kernel.JIT, reason="numba not active")
def test_compiled_matches_python(friction) -> None:
    fr = friction.packed()
    for v, f in [(0.0, 0.1), (3e-4, -1.0), (0.02, 0.0), (-0.3, 2.0)]:
        assert friction_force(fr, v, f) == friction_force.py_func(fr, v, f)
        assert stick_velocity(fr, v, f) == stick_velocity.py_func(fr, v, f)
