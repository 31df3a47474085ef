"""Sampled-data stability in contact: the linear prediction against what the simulator does."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from pneu_sim.scenario import Scenario
from pneu_sim.simulate import Simulation
from pneu_sim.stability import closed_loop, continuous_rhp_roots, dominant_mode


def _nyquist_chatter(model, env: str, gains: str, delay: float) -> float:
    """Fraction of contact periods in which the slave valve input changes sign (a 250 Hz mode)."""
    sim = Simulation(Scenario(env, delay, gains=gains), model)
    run = sim.run()
    u = sim.valve_cmd[1]
    c = run.contact
    flips = np.sign(u[1:]) != np.sign(u[:-1])
    return float(np.mean(flips[c[1:] & c[:-1]]))


@pytest.mark.parametrize("env", ["stiff", "soft"])
def test_sim_gains_predicted_unstable_at_nyquist_and_the_simulator_chatters(model, env: str) -> None:
    r = dominant_mode(model, env, "sim", "4ch", 0.0)
    assert r["predicted"] == "unstable" and r["spectral_radius"] > 1.2
    assert r["mode_Hz"] == pytest.approx(250.0)  # period-2 mode of the 500 Hz loop
    assert _nyquist_chatter(model, env, "sim", 0.0) > 0.5  # the valve alternates, bounded by saturation


@pytest.mark.parametrize("env", ["stiff", "soft"])
@pytest.mark.parametrize("delay", [0.0, 0.01, 0.1])
def test_exp_gains_predicted_stable_and_the_simulator_is_quiet(model, env: str, delay: float) -> None:
    r = dominant_mode(model, env, "exp", "4ch", delay)
    assert r["predicted"] == "stable" and r["spectral_radius"] < 1.0
    assert _nyquist_chatter(model, env, "exp", delay) < 0.2


def test_delay_buffer_shape(model) -> None:
    for d in (0, 1, 7):
        m = closed_loop(model, "stiff", "exp", "4ch", d)
        assert m.shape == (8 + 4 * d, 8 + 4 * d)
    with pytest.raises(ValueError):
        closed_loop(model, "stiff", "exp", "4ch", -1)


def test_continuous_eq16_is_stable_only_without_delay(model) -> None:
    assert continuous_rhp_roots(model, "stiff", "sim", 0.0) == 0
    assert continuous_rhp_roots(model, "stiff", "sim", 0.01) > 0


def test_stability_command() -> None:
    res = subprocess.run([sys.executable, "-m", "pneu_sim.stability", "--gains", "exp", "--delays", "0,0.1",
                          "--json"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    rows = json.loads(res.stdout)["rows"]
    assert [r["delay_samples"] for r in rows] == [0, 50] and all(r["predicted"] == "stable" for r in rows)
    bad = subprocess.run([sys.executable, "-m", "pneu_sim.stability", "--env", "free"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--env" in bad.stderr
