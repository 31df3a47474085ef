"""Cylinder leakage: closed chambers drain and equalize at the analytic time constants.

Eq. (1) with the valves closed and the piston held, integrated with the
kernel's RK4 at 0.5 ms, against the exact solutions derived in
:mod:`pneu_sim.model.leakage` (Riccati for the drain, exponential for two equal
chambers), with the rig's clearances of ``params/rig.yaml``.
"""
from __future__ import annotations

import dataclasses
import math

import leakage_reference as LK
import numpy as np
import pytest

from pneu_sim.model import kernel, leakage
from pneu_sim.model.leakage import LeakageParams, pack_leakage
from pneu_sim.model.params import load, params_dir
from pneu_sim.model.valve import iso6358_flow

SUBSTEP_S = 0.5e-3
INITIAL_PA = 3.0e5


@pytest.fixture(scope="module")
def rig_leak() -> LeakageParams:
    return load(LeakageParams, params_dir() / "rig.yaml", "leakage")


def _mid_volume(cyl) -> float:
    return cyl.dead_volume_m3 + cyl.piston_area_m2 * cyl.stroke_m / 2.0


def _closed(packed: np.ndarray, krt: float, v: float, p_p0: float, p_n0: float, duration_s: float) -> np.ndarray:
    out = np.empty((int(round(duration_s / SUBSTEP_S)) + 1, 2))
    LK.simulate_closed_chambers(packed, krt, v, v, p_p0, p_n0, SUBSTEP_S, out)
    return out


def test_closed_chamber_drains_at_the_expected_time_constant(model, rig_leak) -> None:
    """3e5 Pa chamber, valve closed, piston held, leaking through its rod bushing to atmosphere."""
    cyl = model.cylinder
    only_rod = dataclasses.replace(rig_leak, piston_radial_clearance_m=0.0)
    packed = pack_leakage(only_rod, cyl)
    g = packed[leakage.K_ROD_N]
    v = _mid_volume(cyl)
    tau = LK.drain_time_constant_s(g, cyl, v)
    assert 30.0 < tau < 300.0            # the rig's estimate: 93 s (a seal-less, lapped fit)
    out = _closed(packed, cyl.krT, v, INITIAL_PA, INITIAL_PA, 6.0 * tau)
    t = np.arange(out.shape[0]) * SUBSTEP_S
    pa = cyl.exhaust_pressure_Pa

    # the Riccati solution, exactly
    np.testing.assert_allclose(out[:, 1], LK.drain_exact_Pa(t, g, cyl, v, INITIAL_PA), rtol=1e-9)
    np.testing.assert_allclose(out[:, 0], out[:, 1], rtol=0, atol=0)   # P drains like N (same bushing)

    # exponential fitted to (P - P_a) / (P + P_a) over the whole run: tau
    u = (out[:, 1] - pa) / (out[:, 1] + pa)
    slope, _ = np.polyfit(t, np.log(u), 1)
    np.testing.assert_allclose(-1.0 / slope, tau, rtol=1e-6)
    # exponential fitted to the late, linearized decay (P - P_a < 2 % of the start): tau within 2 %
    late = out[:, 1] - pa < 0.02 * (INITIAL_PA - pa)
    slope, _ = np.polyfit(t[late], np.log(out[late, 1] - pa), 1)
    np.testing.assert_allclose(-1.0 / slope, tau, rtol=0.02)   # measured: 0.6 % short (residual nonlinearity)
    # the start is faster: rate k r T g (P0^2 - Pa^2) / V, i.e. tau 2 Pa / (P0 + Pa) = tau / 2 at 3 bar
    start_rate = (out[1, 1] - out[0, 1]) / SUBSTEP_S
    np.testing.assert_allclose(-(INITIAL_PA - pa) / start_rate, tau * 2.0 * pa / (INITIAL_PA + pa), rtol=1e-4)


def test_chambers_equalize_across_the_piston(model, rig_leak) -> None:
    """Two equal closed chambers at 3 and 1 bar: mass conserved, difference decays with V / (4 k r T g P_mean)."""
    cyl = model.cylinder
    only_piston = dataclasses.replace(rig_leak, rod_radial_clearance_p_m=0.0, rod_radial_clearance_n_m=0.0)
    packed = pack_leakage(only_piston, cyl)
    g = packed[leakage.K_PISTON]
    v = _mid_volume(cyl)
    p_low = cyl.exhaust_pressure_Pa
    mean = 0.5 * (INITIAL_PA + p_low)
    tau = LK.equalization_time_constant_s(g, cyl, v, mean)
    assert 1.0 < tau < 60.0              # the rig's estimate: 7 s
    out = _closed(packed, cyl.krT, v, INITIAL_PA, p_low, 4.0 * tau)
    t = np.arange(out.shape[0]) * SUBSTEP_S
    np.testing.assert_allclose(out.sum(axis=1), INITIAL_PA + p_low, rtol=1e-12)   # mass conserved
    np.testing.assert_allclose(out[:, 0] - out[:, 1], (INITIAL_PA - p_low) * np.exp(-t / tau), rtol=1e-8)


def test_rig_leakage_loses_mass_only_to_atmosphere(model, rig_leak) -> None:
    cyl = model.cylinder
    packed = pack_leakage(rig_leak, cyl)
    pa = cyl.exhaust_pressure_Pa
    for p_p, p_n in [(3.0e5, 1.0e5), (1.5e5, 4.0e5), (2.0e5, 2.0e5)]:
        q_p, q_n = leakage.leak_flows(packed, p_p, p_n)
        external = -(packed[1] * (p_p ** 2 - pa ** 2) + packed[2] * (p_n ** 2 - pa ** 2))
        assert q_p + q_n == pytest.approx(external, rel=1e-12)
        if p_p > p_n:
            assert q_p < 0.0 < q_n + packed[2] * (p_n ** 2 - pa ** 2)
    assert leakage.leak_flows(leakage.no_leakage(cyl), 3.0e5, 1.0e5) == (0.0, 0.0)


def test_annular_gap_is_hagen_poiseuille(model) -> None:
    """g (p1^2 - p2^2) = rho_mean pi D h^3 dp / (12 mu l): the incompressible gap law at mean density."""
    cyl = model.cylinder
    d, h, length, mu = 0.016, 5.0e-6, 0.010, 1.81e-5
    g = leakage.annular_gap_conductance(d, h, length, mu, cyl.gas_constant_J_per_kgK, cyl.temperature_K)
    p1, p2 = 3.0e5, 1.0e5
    rho_mean = 0.5 * (p1 + p2) / (cyl.gas_constant_J_per_kgK * cyl.temperature_K)
    volume_flow = math.pi * d * h ** 3 * (p1 - p2) / (12.0 * mu * length)
    assert leakage.laminar_leak(g, p1, p2) == pytest.approx(rho_mean * volume_flow, rel=1e-12)
    assert leakage.laminar_leak(g, p2, p1) == -leakage.laminar_leak(g, p1, p2)


def test_orifice_leak_is_iso6358(model) -> None:
    cyl = model.cylinder
    args = (1.0e-10, 0.3, 1.185, 293.15, cyl.temperature_K)
    for p_up, p_down in [(3.0e5, 1.0e5), (1.2e5, 1.0e5), (1.0e5, 3.0e5), (2.0e5, 2.0e5)]:
        assert leakage.iso6358_leak(*args, p_up, p_down) == pytest.approx(
            iso6358_flow(args[0], p_up, p_down, args[1], args[2], args[3], args[4]), rel=1e-12, abs=0.0)


@pytest.mark.skipif(not kernel.JIT, reason="numba not active")
def test_compiled_matches_python(model, rig_leak) -> None:
    packed = pack_leakage(rig_leak, model.cylinder)
    assert leakage.leak_flows(packed, 2.7e5, 1.3e5) == leakage.leak_flows.py_func(packed, 2.7e5, 1.3e5)
