"""Contact physics of the kernel: impact location, separation, the sensed force, energy."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pneu_sim.drivers.sim_plant import SimulatedCylinder, pack_cylinder
from pneu_sim.model import kernel
from pneu_sim.model.environment import EnvironmentParams
from pneu_sim.model.valve import ValvePolynomial

STIFF = EnvironmentParams(0.075, 1000.0, 1e4, 2e5)
SOFT = EnvironmentParams(0.075, 10.0, 100.0, 200.0)


def _advance(model, x, u, period, n_sub, env, poly=None, load=None):
    return kernel.advance(x, u, period, n_sub, np.zeros(4), pack_cylinder(model.cylinder),
                          (poly or model.valve).packed(), np.zeros(3) if load is None else load, env.packed(), kernel.new_work())


def test_hermite_reproduces_a_cubic() -> None:
    a, b, c, d = 0.3, -0.2, 0.05, 0.04
    r = lambda t: a * t ** 3 + b * t ** 2 + c * t + d  # noqa: E731
    dr = lambda t: 3 * a * t ** 2 + 2 * b * t + c  # noqa: E731
    t0, T = 0.7, 0.002
    ref = np.array([r(t0), dr(t0), r(t0 + T), dr(t0 + T)])
    for tau in (0.0, 0.25, 0.5, 0.9, 1.0):
        rr, ddr = kernel._hermite(ref, tau, T)
        assert rr == pytest.approx(r(t0 + tau * T), abs=1e-15)
        assert ddr == pytest.approx(dr(t0 + tau * T), rel=1e-9)


def test_impact_inside_a_substep_is_located(model) -> None:
    """One substep with an impact half-way agrees with a finely stepped reference."""
    def run(n_sub: int) -> np.ndarray:
        x = kernel.new_state(4e5, 4e5, 0.075 - 1e-4, 0.075)
        x[2] = 0.1  # impact after ~1 ms of a 2 ms period
        _advance(model, x, 0.0, 0.002, n_sub, STIFF)
        return x

    coarse, fine = run(1), run(512)
    assert coarse[6] == fine[6]
    assert coarse[3] == pytest.approx(fine[3], abs=2e-7)
    assert coarse[2] == pytest.approx(fine[2], abs=2e-5)


def test_bodies_separate_instead_of_pulling(model) -> None:
    """A slave in contact and pulled back (u = -10 V) leaves the body; f_e is never negative."""
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.07, environment=SOFT)
    cyl.write(10.0)
    t, T = 0, 2_000_000
    for _ in range(300):  # push into the soft body
        cyl.advance(t, t + T)
        t += T
    assert cyl.read(t).contact
    cyl.write(-10.0)
    seen_free = False
    for _ in range(500):
        cyl.advance(t, t + T)
        t += T
        s = cyl.read(t)
        assert not (s.contact and s.force_N < -1e-9)
        seen_free |= not s.contact
    assert seen_free and cyl.state[3] < 0.075


@pytest.mark.parametrize("env", [SOFT, STIFF])
def test_sensed_contact_force_is_the_body_equation(model, env) -> None:
    """f_e = M_e a + B_e v + K_e (y - y_c), with a from Eq. (1) of the merged bodies."""
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.07, environment=env)
    cyl.write(6.0)
    t, T = 0, 2_000_000
    checked = 0
    for _ in range(600):
        cyl.advance(t, t + T)
        t += T
        s = cyl.read(t)
        if s.contact:
            c = model.cylinder
            y, v = s.position_m, s.velocity_m_per_s
            a = (c.piston_area_m2 * (s.pressure_p_Pa - s.pressure_n_Pa) - c.viscous_friction_Ns_per_m * v
                 - env.damping_Ns_per_m * v - env.stiffness_N_per_m * (y - env.contact_position_m)) / (
                c.mass_kg + env.mass_kg)
            expected = env.mass_kg * a + env.damping_Ns_per_m * v + env.stiffness_N_per_m * (y - env.contact_position_m)
            if y < c.stroke_m:
                assert s.force_N == pytest.approx(expected, rel=1e-9, abs=1e-9)
                checked += 1
    assert checked > 50


@pytest.mark.parametrize("env", [SOFT, STIFF, EnvironmentParams(0.075, 0.2, 0.0, 500.0)])
def test_no_energy_is_created_with_closed_valves(model, env) -> None:
    """Zero valve flow: kinetic + gas + spring energy never grows (impacts and friction only dissipate)."""
    closed = ValvePolynomial(0, 0, 10.0, 3e5, 2e5, (0.0,), 10.0)
    c = model.cylinder
    k = c.polytropic_index
    x = kernel.new_state(4e5, 2e5, 0.070, 0.075)  # 36 N of gas force towards the body, 5 mm away

    def energy(x: np.ndarray) -> float:
        v_p, v_n = c.volumes(x[3])
        gas = (x[0] * v_p + x[1] * v_n) / (k - 1.0)
        body = 0.5 * env.mass_kg * x[5] ** 2 + 0.5 * env.stiffness_N_per_m * (x[4] - env.contact_position_m) ** 2
        return 0.5 * c.mass_kg * x[2] ** 2 + gas + body

    e0 = energy(x)
    energies = [e0]
    impacts = 0
    for _ in range(1000):
        impacts += _advance(model, x, 0.0, 0.002, 4, env, poly=closed)
        energies.append(energy(x))
    assert impacts >= 1
    assert max(energies) <= e0 * (1 + 1e-9)
    assert np.all(np.diff(energies) <= 1e-9 * e0)


@pytest.mark.parametrize("env", ["stiff", "soft"])
def test_contact_runs_converge_in_the_substeps(model, env: str) -> None:
    from pneu_sim.analysis import metrics as M
    from pneu_sim.config.scenario import Scenario
    from pneu_sim.studies.simulate import Simulation

    runs = {}
    for n in (4, 16):
        sim = Simulation(Scenario(env, 0.1), dataclasses.replace(model, substeps=n))
        runs[n] = sim.run()
    dy = np.max(np.abs(runs[4].slave.position_m - runs[16].slave.position_m))
    assert dy < 2e-4  # 0.16 mm (stiff) and 0.03 mm (soft) measured
    m4, m16 = M.compute(runs[4]), M.compute(runs[16])
    for key in ("contact_force_rms_N", "contact_force_peak_N", "contact_tracking_rms_mm", "free_tracking_rms_mm"):
        assert m4[key] == pytest.approx(m16[key], rel=0.02), key
