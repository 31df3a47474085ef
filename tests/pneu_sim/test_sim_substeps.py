"""Enough RK4 substeps for any mechanical element (pneu_sim.model.substeps.required_substeps): the rates against
the characteristic polynomial's roots, the paper's scenarios untouched, a light stiff obstacle finite, a
hopeless one refused with one line."""
from __future__ import annotations

import dataclasses
import shutil
import subprocess
import sys

import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose

from pneu_sim.base.errors import ParameterError
from pneu_sim.config.loader import load_model
from pneu_sim.config.scenario import Scenario
from pneu_sim.model import substeps as P
from pneu_sim.model.params import params_dir
from pneu_sim.studies.simulate import Simulation


@pytest.mark.parametrize("m,b,k", [(1.0, 0.0, 100.0), (0.05, 1e4, 2e5), (0.55, 1e4, 2e5), (1000.0, 1e4, 2e5),
                                   (1.2, 50.0, 2000.0), (0.3, 5.0, 0.0), (2.0, 0.0, 0.0)])
def test_fastest_rate_is_the_largest_root_of_the_characteristic_polynomial(m, b, k) -> None:
    assert_allclose(P.fastest_rate_per_s(m, b, k), np.max(np.abs(np.roots([m, b, k]))) if (b or k) else 0.0,
                    rtol=1e-9, atol=1e-12)


def test_the_parameter_files_scenarios_need_no_more_than_their_substeps(model) -> None:
    """With params/: every element needs 1 substep per period, so the kernel runs the files' 4 as before
    (the paper plant's results are unchanged, bit for bit)."""
    period = 1.0 / model.rate_Hz
    assert P.required_substeps(period, model.cylinder, hand=model.hand)[0] == 1
    for env in model.environments.values():
        assert P.required_substeps(period, model.cylinder, environment=env)[0] == 1


def test_a_light_stiff_obstacle_runs_finite(model) -> None:
    """A 50 g body behind 2e5 N/m and 1e4 N s/m: released, it relaxes at 2e5 1/s, 200 substeps of a 2 ms
    period; with the files' 4 its state went NaN without a word. Now every state is finite and the run is
    not diverged."""
    env = dataclasses.replace(model.environments["stiff"], mass_kg=0.05)
    m = dataclasses.replace(model, environments={**model.environments, "stiff": env})
    n, which = P.required_substeps(1.0 / m.rate_Hz, m.cylinder, environment=env)
    assert (n, which) == (200, "the obstacle's body alone")
    sim = Simulation(Scenario("stiff", 0.1), m)
    run = sim.run()
    assert np.all(np.isfinite(sim.slave.state)) and np.all(np.isfinite(run.slave.position_m))
    assert run.contact.any() and not run.contact[-1]  # it touched and was released: the body relaxed alone
    from pneu_sim.analysis.metrics import compute

    assert compute(run)["stability"]["verdict"] != "diverged"


def test_a_hopeless_obstacle_is_refused_with_one_line(tmp_path) -> None:
    d = tmp_path / "params"
    shutil.copytree(params_dir(), d)
    doc = yaml.safe_load((d / "environment.yaml").read_text())
    doc["/**"]["ros__parameters"]["environment"]["stiff"]["mass_kg"] = 1e-6
    (d / "environment.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(ParameterError, match="environment.stiff.mass_kg"):
        load_model(str(d))
    r = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "stiff", "0.1", "--params-dir", str(d),
                        "--no-bag"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "environment.stiff.mass_kg" in r.stderr and "substeps" in r.stderr


def test_lugre_bristles_count_as_an_element(model) -> None:
    """LuGre's bristle spring on the bare rod is an element: the rig's (3.3e4 N/m on 0.5 kg, 36 Hz) needs one
    substep; bristles a thousand times stiffer need more, and the cylinder takes them (a finite run)."""
    from pneu_sim.drivers.sim_plant import SimulatedCylinder

    lugre = dataclasses.replace(model.rig.friction, model="lugre")
    period = model.period_ns / 1e9
    names = [n for n, _r in P.mechanical_elements(model.cylinder, friction=lugre)]
    assert names == ["the rod on its friction's bristles"]
    assert P.required_substeps(period, model.cylinder, friction=lugre)[0] == 1
    stiff = dataclasses.replace(lugre, bristle_stiffness_N_per_m=3.3e7)
    n, which = P.required_substeps(period, model.cylinder, friction=stiff)
    rate = P.fastest_rate_per_s(model.cylinder.mass_kg, model.cylinder.viscous_friction_Ns_per_m
                                + stiff.bristle_damping_Ns_per_m, 3.3e7)
    assert which == "the rod on its friction's bristles" and n == int(np.ceil(period * rate / P.RK4_STEP_LIMIT)) > 4
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.05, friction=stiff, period_s=period)
    cyl.write(2.0)
    for k in range(200):
        cyl.advance(k * model.period_ns, (k + 1) * model.period_ns)
    assert np.all(np.isfinite(cyl.state))
