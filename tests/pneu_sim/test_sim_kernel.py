"""The integration kernel: accuracy, compiled vs pure Python, contact and end stops."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from reference import integrator_error_m

from pneu_sim.drivers.sim_plant import SimulatedCylinder
from pneu_sim.model import kernel
from pneu_sim.model.environment import EnvironmentParams


@pytest.mark.slow
def test_integrator_against_a_tight_reference() -> None:
    # 1 rad/s validation input, 10 s, LSODA rtol 1e-10 reference (tests/pneu_sim/reference.py)
    assert integrator_error_m(10.0) <= 1e-6


def test_compiled_and_pure_python_agree() -> None:
    code = ("import json; from pneu_sim.config.scenario import Scenario; from pneu_sim.config.loader import load_model; "
            "from pneu_sim.studies.simulate import Simulation; import pneu_sim.model.kernel as k; "
            "s = Simulation(Scenario('stiff', 0.01, duration_s=2.0), load_model()); r = s.run(); "
            "print(json.dumps([k.JIT, r.slave.position_m.tolist(), r.master.force_N.tolist()]))")
    runs = {}
    for flag in ("0", "1"):
        out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PNEU_NO_JIT=flag),
                             capture_output=True, text=True, check=True)
        runs[flag] = json.loads(out.stdout)
    assert runs["0"][0] is True and runs["1"][0] is False
    np.testing.assert_allclose(runs["1"][1], runs["0"][1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs["1"][2], runs["0"][2], rtol=0, atol=1e-9)


def test_end_stop_is_not_penetrated(model) -> None:
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.05)
    cyl.write(10.0)  # full extension
    ys = []
    for k in range(500):
        cyl.advance(k * 2_000_000, (k + 1) * 2_000_000)
        ys.append(cyl.state[3])
    assert max(ys) == model.cylinder.stroke_m
    assert cyl.state[2] == 0.0  # at rest against the stop
    s = cyl.read(500 * 2_000_000)
    assert s.position_m == model.cylinder.stroke_m


@pytest.mark.parametrize("env_mass", [10.0, 1000.0])
def test_impact_conserves_momentum(model, env_mass: float) -> None:
    """Inelastic impact located inside a substep: common velocity m_s v / (m_s + M_e)."""
    env = EnvironmentParams(0.06, env_mass, 0.0, 0.0)  # a free body, no spring
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.05, environment=env)
    x = kernel.new_state(4e5, 4e5, 0.06 - 1e-6, 0.06)
    x[2] = 0.1  # 1 um from the body at 0.1 m/s: impact after ~10 us
    impacts = kernel.advance(x, 0.0, 2e-5, 1, np.zeros(4), cyl._cyl, model.valve.packed(), np.zeros(3),
                             env.packed(), kernel.new_work())
    m_s = model.cylinder.mass_kg
    assert impacts == 1
    # the free body (no spring, no damper) keeps the common velocity of the inelastic impact,
    # whether or not the piston, pulled back by its gas springs, leaves it afterwards
    assert x[5] == pytest.approx(m_s * 0.1 / (m_s + env_mass), rel=5e-3)  # forces act for 20 us
    assert x[3] <= x[4] + 1e-10  # no penetration


@pytest.mark.parametrize("env", ["soft", "stiff"])
def test_pressures_stay_physical_in_contact_runs(model, env: str) -> None:
    from pneu_sim.config.scenario import Scenario
    from pneu_sim.studies.simulate import Simulation

    sim = Simulation(Scenario(env, 0.01, duration_s=5.0), model)
    sim.run()
    lo, hi = model.cylinder.exhaust_pressure_Pa, model.cylinder.supply_pressure_Pa
    # within [P_e, P_s] up to the few-percent overshoot of the cubic valve fit
    assert 0.9 * lo < sim.pressures.min() and sim.pressures.max() < 1.05 * hi


def test_free_oscillation_decays_with_valve_at_null(model) -> None:
    """Passivity: with u = 0 a displaced piston rings down (pneumatic spring + friction + leakage)."""
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.05)
    cyl._x[2] = 0.2  # kick
    speeds = []
    for k in range(1000):
        cyl.advance(k * 2_000_000, (k + 1) * 2_000_000)
        speeds.append(abs(cyl.state[2]))
    speeds = np.array(speeds)
    assert speeds[-100:].max() < 1e-3 * speeds[:50].max()
