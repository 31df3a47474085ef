"""Hybrid-matrix identification (pneu_sim.studies.transparency): a known linear two-port, the simulator, the predictions."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

from pneu_sim.config.loader import load_model
from pneu_sim.control.law import linear_gains
from pneu_sim.studies.transparency import (
    Experiment,
    Multisine,
    Rig,
    compare,
    ideal_hybrid,
    identify_hybrid,
    multisine,
    predicted_hybrid,
)

DT = 0.002


@pytest.fixture(scope="module")
def model():
    return load_model()


def _filters(delay_samples: int):
    """Known discrete two-port: (b, a) of h11, h12, h21, h22; the delay on h12 and h21."""
    # h11: a mass-spring-damper impedance 0.5 s^2 + 5 s + 300 N/m, made proper by a 30 Hz low-pass
    h11 = signal.cont2discrete(([0.5, 5.0, 300.0], np.polymul([1 / (2 * math.pi * 30), 1.0],
                                                                [1 / (2 * math.pi * 30), 1.0])), DT, "bilinear")
    h12 = signal.cont2discrete(([1.0], [1 / (2 * math.pi * 8), 1.0]), DT, "bilinear")
    w5 = 2 * math.pi * 5  # -1 through a 5 Hz second-order low-pass, damping ratio 0.3
    h21 = signal.cont2discrete(([-1.0], [1 / w5 ** 2, 2 * 0.3 / w5, 1.0]), DT, "bilinear")
    h22 = signal.cont2discrete(([1e-4, 0.0], [1 / (2 * math.pi * 3), 1.0]), DT, "bilinear")
    out = []
    for i, (num, den, _dt) in enumerate((h11, h12, h21, h22)):
        num = np.ravel(num)
        if i in (1, 2):
            num = np.concatenate([np.zeros(delay_samples), num])
        out.append((num, np.ravel(den)))
    return out


def _true_h(filters, freqs_hz):
    h = np.empty((freqs_hz.size, 2, 2), complex)
    for k, (b, a) in enumerate(filters):
        _w, resp = signal.freqz(b, a, worN=freqs_hz, fs=1 / DT)
        h[:, k // 2, k % 2] = resp
    return h


def _two_port(filters, y_m, f_e):
    f11, f12, f21, f22 = (signal.lfilter(b, a, x) for (b, a), x in zip(filters, (y_m, f_e, y_m, f_e)))
    return f11 + f12, -(f21 + f22)


@pytest.mark.parametrize("delay_samples", [0, 5, 50])
@pytest.mark.parametrize("noise", [0.0, 1e-3])
def test_identification_recovers_a_known_linear_two_port(delay_samples, noise):
    exc = multisine(1e-3, period_s=10.0, seed=1)
    other = multisine(1e-3, period_s=10.0, seed=2)  # same lines, other phases: independent inputs
    periods, settle = 3, 1
    t = np.arange(int(round((periods + settle) * exc.period_s / DT))) * DT
    r1, r2 = exc.sample(t), other.sample(t)
    filters = _filters(delay_samples)
    rng = np.random.default_rng(7)
    exps = []
    # slave free (f_e = 0) and master locked (y_m = 0), each with a 5 % leak of the other input
    for y_m, f_e in ((r1, 0.05 * 1000.0 * r2), (0.05 * r2, 1000.0 * r1)):
        f_h, y_s = _two_port(filters, y_m, f_e)
        f_h = f_h + noise * np.std(f_h) * rng.standard_normal(t.size)
        y_s = y_s + noise * np.std(y_s) * rng.standard_normal(t.size)
        exps.append(Experiment(DT, y_m, f_h, y_s, f_e))
    est = identify_hybrid(exps[0], exps[1], exc, periods)
    truth = _true_h(filters, est.frequencies_Hz)
    # tolerance: 2e-9 relative without noise; with 0.1 % noise on the outputs, 3 %
    # of each element's largest value over the band (the noise floor of weak lines)
    scale = np.max(np.abs(truth), axis=0)
    tol = 2e-9 if noise == 0.0 else 0.03
    assert np.all(np.abs(est.H - truth) <= tol * scale), np.max(np.abs(est.H - truth) / scale, axis=0)
    if noise:
        assert np.all(est.std_error > 0)
        assert np.all(np.abs(est.H - truth) <= 6 * est.std_error + 1e-12 * scale)


def test_ideal_f_e_zero_and_y_m_zero_experiments_also_work():
    exc = multisine(1e-3, period_s=4.0, lines=16, seed=3)
    t = np.arange(int(round(3 * exc.period_s / DT))) * DT
    r = exc.sample(t)
    filters = _filters(10)
    z = np.zeros_like(r)
    f_h, y_s = _two_port(filters, r, z)
    e1 = Experiment(DT, r, f_h, y_s, z)
    f_h, y_s = _two_port(filters, z, 500.0 * r)
    e2 = Experiment(DT, z, f_h, y_s, 500.0 * r)
    est = identify_hybrid(e1, e2, exc, 2)
    assert_allclose(est.H, _true_h(filters, est.frequencies_Hz), rtol=0, atol=1e-9 * 1e3)


def test_identification_rejects_inputs_that_do_not_determine_h():
    exc = multisine(1e-3, period_s=4.0, lines=8)
    t = np.arange(int(round(2 * exc.period_s / DT))) * DT
    r = exc.sample(t)
    same = Experiment(DT, r, r, r, 0 * r)
    with pytest.raises(ValueError, match="do not determine H"):
        identify_hybrid(same, same, exc, 1)
    with pytest.raises(ValueError, match="shorter"):
        identify_hybrid(same, same, exc, 5)
    with pytest.raises(ValueError, match="sampled differently"):
        identify_hybrid(same, Experiment(0.001, r, r, r, r), exc, 1)


@pytest.mark.parametrize("bad", [dict(lines=np.array([0, 1])), dict(lines=np.array([2, 2])),
                                 dict(period_s=0.0)])
def test_multisine_checks(bad):
    good = dict(period_s=1.0, lines=np.array([1, 2]), amplitudes=np.ones(2), phases_rad=np.zeros(2))
    good.update(bad)
    with pytest.raises(ValueError):
        Multisine(**good)


def test_multisine_rms_and_derivative():
    ms = multisine(2e-3, period_s=5.0, seed=4)
    t = np.arange(0, 5.0, 1e-3)
    x = ms.sample(t)
    assert_allclose(np.sqrt(np.mean(x ** 2)), 2e-3, rtol=1e-6)
    # derivative against a central difference (tolerance: O(h^2) of the 20 Hz line)
    h = 1e-6
    for tt in (0.3, 1.7, 4.1):
        assert_allclose(ms(tt)[1], (ms(tt + h)[0] - ms(tt - h)[0]) / (2 * h), rtol=1e-5)


def test_linear_prediction_tends_to_eq13_at_low_frequency(model):
    """C_5 = C_6 = C_f - 1/K_F makes the linear model approach Eq. (13) where Q/P ~ 1/K_F."""
    g = linear_gains(model, "4ch", "sim")
    f = np.array([0.1, 0.2, 0.5])
    lin = predicted_hybrid(model, g, 0.0, f)
    ideal = ideal_hybrid(model, model.gain_sets["sim"].force_gain_V_per_N, 0.0, f)
    assert_allclose(lin.H[:, 0, 1], 1.0, atol=2e-3)      # h12
    assert_allclose(lin.H[:, 1, 0], -1.0, atol=2e-3)     # h21
    assert_allclose(np.abs(lin.H[:, 0, 0]), np.abs(ideal.H[:, 0, 0]), rtol=0.02)  # h11 = Z_s/C_f
    assert np.all(np.abs(lin.H[:, 1, 1]) < 1e-4)         # h22 ~ 0 m/N


@pytest.mark.parametrize("delay", [0.01, 0.1])
def test_prediction_with_delay_matches_the_low_frequency_analysis(model, delay):
    """Where Z_s << C_y the 4-channel law with delay T gives h12 = 1/cos(wT) and h11 = Z_s/C_f + j w C_y T/C_f.

    (Solve the two sides' equations with e = e^{-jwT} and Z_s -> 0:
    h12 = 2e/(1 + e^2), C_f h11 = Z_s + C_y (1 - e^2)/(1 + e^2) = Z_s + j C_y tan(wT).)
    Tolerance 2 %: the neglected Z_s/C_y is below 1 % at these frequencies.
    """
    g = linear_gains(model, "4ch", "exp")
    gs = model.gain_sets["exp"]
    f = np.array([0.02, 0.05])
    w = 2 * math.pi * f
    lin = predicted_hybrid(model, g, delay, f)
    ideal = ideal_hybrid(model, gs.force_gain_V_per_N, delay, f)
    assert_allclose(lin.H[:, 0, 1], 1.0 / np.cos(w * delay), rtol=0.02)
    expected_h11 = ideal.H[:, 0, 0] + 1j * gs.position_gain_V_per_m * np.tan(w * delay) / gs.force_gain_V_per_N
    assert_allclose(lin.H[:, 0, 0], expected_h11, rtol=0.02)


@pytest.mark.parametrize("gains", ["exp", "sim"])
def test_simulator_agrees_with_the_linear_model(model, gains):
    """Small excitation of the nonlinear simulator: identified H within 1 % and 1 deg (median) of Eq. (12)."""
    cmp = compare(model, gains, 0.0, rig=Rig(period_s=5.0, periods=1))
    for name, e in cmp.errors().items():
        assert e["median_rel_error"] < 0.01, (name, e)
        assert e["median_phase_error_deg"] < 1.0, (name, e)


def test_cli_plot_and_bad_arguments(tmp_path):
    png = tmp_path / "h.png"
    r = subprocess.run([sys.executable, "-m", "pneu_sim.transparency", "--gains", "exp", "--plot", str(png)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "h12" in r.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    for args, word in ((["--delay", "x"], "--delay"), (["--delay", "3"], "--delay"),
                       (["--gains", "nope"], "--gains"), (["--plot", str(tmp_path / "h.jpg")], "--plot")):
        r = subprocess.run([sys.executable, "-m", "pneu_sim.transparency", *args], capture_output=True,
                           text=True, timeout=60)
        assert r.returncode == 2 and word in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
