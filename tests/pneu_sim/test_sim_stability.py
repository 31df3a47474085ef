"""Sampled-data stability in contact: the linear prediction against what the simulator does."""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from pneu_sim.config.scenario import Scenario
from pneu_sim.studies.simulate import Simulation
from pneu_sim.studies.stability import closed_loop, continuous_rhp_roots, dominant_mode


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


# --- Eq. (14)/(16): margins, largest stable delay, Padé cross-check ---------------------------

@pytest.mark.parametrize("env, gains", [("stiff", "sim"), ("soft", "exp")])
def test_largest_stable_delay_of_eq16_and_its_pade_cross_check(model, env, gains) -> None:
    from pneu_sim.studies.stability import largest_stable_delay_continuous

    exact = largest_stable_delay_continuous(model, env, gains)
    pade = largest_stable_delay_continuous(model, env, gains, pade_order=6)
    assert exact is not None and 0.0 < exact < 1e-3  # microseconds: no realistic delay is stable
    assert pade == pytest.approx(exact, rel=0.02)
    assert continuous_rhp_roots(model, env, gains, 0.9 * exact) == 0
    assert continuous_rhp_roots(model, env, gains, 1.5 * exact) > 0


def test_loop_gain_is_eq14_without_delay(model) -> None:
    from pneu_sim.analysis.linearize import linearize
    from pneu_sim.studies.stability import loop_gain

    h, e = model.hand, model.environments["stiff"]
    low = loop_gain(model, "stiff", "sim", 0.0, np.array([0.0]))[0]
    assert low == pytest.approx(e.stiffness_N_per_m / h.stiffness_N_per_m)  # L(0) = K_e / K_h
    # at 3 Hz, against Eq. (16) written out from the parameters (Z_m from Eq. 8)
    lin = linearize(model.cylinder, model.valve, 0.5 * model.cylinder.stroke_m, 0.0)
    s = 2j * np.pi * 3.0
    z_m = s * (s * s + 2 * lin.xi * lin.omega0_rad_s * s + lin.omega0_rad_s ** 2) / lin.lam
    z_h = h.mass_kg * s * s + h.damping_Ns_per_m * s + h.stiffness_N_per_m
    z_e = e.mass_kg * s * s + e.damping_Ns_per_m * s + e.stiffness_N_per_m
    expected = (z_e * np.exp(-2 * s * 0.1) + z_m / model.gain_sets["sim"].force_gain_V_per_N) / z_h
    assert loop_gain(model, "stiff", "sim", 0.1, np.array([2 * np.pi * 3.0]))[0] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("env, gains, delay", [("stiff", "sim", 0.01), ("soft", "exp", 0.1)])
def test_rhp_root_count_follows_the_crossover_estimate(model, env, gains, delay) -> None:
    """Independent check of the counting: about 2 T_d w_c / pi roots (one per turn of the delay factor
    below the crossover w_c), and the in-band roots found by Newton are true roots."""
    import math

    from pneu_sim.studies.stability import _crossover_rad_s, _impedances, rhp_roots_in_band

    wc = _crossover_rad_s(*_impedances(model, env, gains))
    n = continuous_rhp_roots(model, env, gains, delay)
    assert n == pytest.approx(2 * delay * wc / math.pi, rel=0.03)
    roots = rhp_roots_in_band(model, env, gains, 0.1)
    assert roots and all(r.real > 0 for r in roots)


def test_margins(model) -> None:
    from pneu_sim.studies.stability import margins

    stiff = margins(model, "stiff", "sim", 0.0)
    assert stiff["min_abs_L"] > 1 and stiff["phase_margin_deg"] is None  # |L| > 1 everywhere
    soft = margins(model, "soft", "exp", 0.0)
    assert soft["phase_margin_deg"] > 30 and soft["gain_margin"] is None
    delayed = margins(model, "soft", "exp", 0.1)
    assert delayed["phase_margin_deg"] < soft["phase_margin_deg"]


# --- the prediction against the simulator ----------------------------------------------------

def test_delay_sweep_stiff_sim_gains_agrees_with_the_simulator(model) -> None:
    """The issue's must-show: predicted and observed boundary within one sweep step (stiff, sim gains)."""
    from pneu_sim.studies.stability import delay_sweep

    sw = delay_sweep(model, "stiff", "sim", [0.0, 0.01, 0.1])
    assert sw["agree_within_one_step"]
    assert sw["predicted_boundary_s"] == 0.0 and sw["observed_boundary_s"] == 0.0
    for r in sw["rows"]:
        assert r["mode_Hz"] == pytest.approx(250.0)
        # the limit cycle has the mode's frequency, on some signal (at 0.1 s the positions carry a second,
        # slow mode besides: one round trip per period)
        found = [o["frequency_Hz"] for o in r["oscillations"].values() if o["verdict"] == "oscillating"]
        assert any(f == pytest.approx(250.0, abs=45.0) for f in found), r["oscillations"]


def test_exp_gains_observed_stable_in_persistent_contact(model) -> None:
    from pneu_sim.studies.stability import observe

    o = observe(model, "stiff", "exp", 0.1)
    assert o["observed"] == "stable" and o["contact_fraction_last_s"] == 1.0


def test_force_gain_boundary_predicted_within_one_step(model) -> None:
    from pneu_sim.studies.stability import force_gain_sweep

    sw = force_gain_sweep(model, "stiff", 0.1, 800.0, [3.0, 3.1, 3.2, 3.3, 3.4])
    assert 3.1 < sw["predicted_critical_V_per_N"] < 3.2
    assert sw["agree_within_one_step"], sw
    assert [r["predicted"] for r in sw["rows"]][:2] == ["stable", "stable"]


def test_press_and_hold() -> None:
    from pneu_sim.model.hand import PressAndHold

    p = PressAndHold(0.07, 0.08, 1.0)
    assert p(-1.0) == (0.07, 0.0) and p(2.0) == (0.08, 0.0)
    assert p(0.5)[0] == pytest.approx(0.075)
    h = 1e-6
    assert p(0.3)[1] == pytest.approx((p(0.3 + h)[0] - p(0.3 - h)[0]) / (2 * h), rel=1e-6)
    with pytest.raises(ValueError):
        PressAndHold(0.07, 0.08, 0.0)


def test_stability_command_plots_and_errors(tmp_path) -> None:
    ny, st = tmp_path / "ny.png", tmp_path / "st.png"
    res = subprocess.run([sys.executable, "-m", "pneu_sim.stability", "--gains", "exp", "--delays", "0,0.1",
                          "--sweep", "--nyquist", str(ny), "--plot", str(st)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "boundary: predicted None, observed None -> agree" in res.stdout
    # the sweep's progress, on stderr
    assert res.stderr.splitlines() == ["simulated  50.0 % of the sweep", "simulated 100.0 % of the sweep"], res.stderr
    for png in (ny, st):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    for args, word in ((["--plot", str(st)], "--plot"), (["--delays", "0.1,0"], "--delays"),
                       (["--delays", "a"], "--delays"), (["--env", "free"], "--env"),
                       (["--nyquist", str(tmp_path / "x.svg")], "--nyquist")):
        res = subprocess.run([sys.executable, "-m", "pneu_sim.stability", *args], capture_output=True, text=True)
        assert res.returncode == 2 and word in res.stderr and len(res.stderr.strip().splitlines()) == 1, res.stderr


# --- the rig model: the kernel's own equations linearized ----------------------------

@pytest.mark.parametrize("env", ["stiff", "soft"])
@pytest.mark.parametrize("delay", [0.0, 0.1])
def test_kernel_linearization_reproduces_eq5_without_rig(model, env: str, delay: float) -> None:
    """The numerical Jacobian of the kernel (a hose of 0.1 mm: no line states) gives Eq. (5)'s radius."""
    analytic = dominant_mode(model, env, "exp", "4ch", delay)
    kernel = dominant_mode(model, env, "exp", "4ch", delay, hose_m=1e-4)
    assert kernel["spectral_radius"] == pytest.approx(analytic["spectral_radius"], abs=2e-5)
    assert kernel["mode_Hz"] == pytest.approx(analytic["mode_Hz"], rel=0.02, abs=0.05)


def test_kernel_linearization_matches_the_analytic_side(model) -> None:
    from pneu_sim.analysis.linearize import linearize_kernel
    from pneu_sim.drivers.sim_plant import SimulatedCylinder
    from pneu_sim.studies.stability import _side

    h, y = model.hand, model.environments["stiff"].contact_position_m
    a, b, _, force = _side(model, y, (h.mass_kg, h.damping_Ns_per_m, h.stiffness_N_per_m), "hand")
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.04, hand=h, reference=lambda t: (y, 0.0))
    k = linearize_kernel(cyl, y, sensor="load")
    scale = np.abs(a).max(axis=1, keepdims=True)
    np.testing.assert_allclose(k.A / scale, a / scale, atol=1e-6)
    np.testing.assert_allclose(k.B, b, rtol=1e-6)
    np.testing.assert_allclose(k.force_row, force, rtol=1e-5, atol=1e-9)


def test_hoses_ring_the_local_force_loop_as_predicted(model) -> None:
    """5 m hoses, paper plant, 0 s.  With the sim gains (C_f = 5 V/N) the linear model's growing mode (~28 Hz) is
    the oscillation the simulator shows held in contact (within 15 %).  With the exp gains (C_f = 0.5 V/N)
    both say stable: the ring they showed came from the quasi-steady hose model's 1.8-3.4x too little damping;
    on that model both see it again, and of the rig's friction models Karnopp's stick band (a stuck rod rigid)
    holds it while LuGre's pre-sliding does not, as the linear model (no friction in it) predicts."""
    from pneu_sim.studies.stability import observe

    pred = dominant_mode(model, "stiff", "sim", "4ch", 0.0, hose_m=5.0)
    obs = observe(model, "stiff", "sim", 0.0, hose_m=5.0)
    assert pred["predicted"] == "unstable" and obs["observed"] == "unstable"
    assert obs["frequency_Hz"] == pytest.approx(pred["mode_Hz"], rel=0.15)
    assert dominant_mode(model, "stiff", "exp", "4ch", 0.0, hose_m=5.0)["predicted"] == "stable"
    assert observe(model, "stiff", "exp", 0.0, hose_m=5.0)["observed"] == "stable"

    def variant(friction: str):
        gas = dataclasses.replace(model.lines.gas, losses="quasi-steady")
        rig = dataclasses.replace(model.rig, friction=dataclasses.replace(model.rig.friction, model=friction))
        return dataclasses.replace(model, lines=dataclasses.replace(model.lines, gas=gas), rig=rig)

    quasi = variant("lugre")
    pred = dominant_mode(quasi, "stiff", "exp", "4ch", 0.0, hose_m=5.0)
    assert pred["predicted"] == "unstable"
    for plant in ("paper", "rig"):  # no friction, and LuGre's
        ring = observe(quasi, "stiff", "exp", 0.0, plant=plant, hose_m=5.0)
        assert ring["observed"] == "unstable"
        assert ring["frequency_Hz"] == pytest.approx(pred["mode_Hz"], rel=0.15)
    assert observe(variant("karnopp"), "stiff", "exp", 0.0, plant="rig", hose_m=5.0)["observed"] == "stable"


def test_stability_command_with_the_rig_and_tdpa() -> None:
    res = subprocess.run([sys.executable, "-m", "pneu_sim.stability", "--gains", "exp", "--delays", "0,0.1",
                          "--plant", "rig", "--hose", "2", "--arch", "tdpa", "--sweep", "--json"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["plant"] == "rig" and out["hose_m"] == 2.0
    assert all(r["predicted_for"] == "4ch" and r["observed"] == "stable" for r in out["rows"])
    for args, needle in ((["--plant", "lab"], "argument --plant"), (["--hose", "x"], "argument --hose")):
        bad = subprocess.run([sys.executable, "-m", "pneu_sim.stability", *args], capture_output=True, text=True)
        assert bad.returncode == 2 and needle in bad.stderr


def test_tdpa_has_no_linear_model(model) -> None:
    from pneu_sim.base.errors import ScenarioError

    with pytest.raises(ScenarioError, match="--arch"):
        closed_loop(model, "stiff", "exp", "tdpa", 0)
