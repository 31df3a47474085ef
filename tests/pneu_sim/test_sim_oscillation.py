"""The stability classifier on synthetic signals whose answer is known.

Each signal is the operator's slow motion (a 15 mm, 0.2 Hz push, as in the
scenarios) plus the effect under test, sampled at 500 Hz; the noisy cases add
the rig's position noise (2.5 um RMS) and its 16-bit quantization (1.53 um).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pneu_sim.analysis import oscillation as O

FS_HZ = 500.0
NOISE_M = 2.5e-6
Q_M = 0.1 / 2 ** 16
RES_M = math.sqrt(NOISE_M ** 2 + Q_M ** 2 / 12)


def _t(duration_s: float = 6.0) -> np.ndarray:
    return np.arange(0.0, duration_s, 1.0 / FS_HZ)


def _motion(t: np.ndarray) -> np.ndarray:
    return 0.05 + 0.015 * (1.0 - np.cos(2 * np.pi * 0.2 * t))


def _noisy(x: np.ndarray, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.round((x + rng.normal(0.0, NOISE_M, x.size)) / Q_M) * Q_M


def _judge(x: np.ndarray, t: np.ndarray, contact: np.ndarray | None = None) -> dict:
    c = np.zeros(t.size, bool) if contact is None else contact
    return O.classify(t, {"slave.position": O.Signal(x, "m", RES_M)}, c)


@pytest.mark.parametrize("noisy", [False, True])
def test_a_sustained_ring_of_0_05_mm_at_28_Hz_is_oscillating(noisy: bool) -> None:
    t = _t()
    x = _motion(t) + 5e-5 * np.sin(2 * np.pi * 28.0 * t)
    r = _judge(_noisy(x) if noisy else x, t)
    assert r["verdict"] == "oscillating" and r["sustained"] is True
    assert_allclose(r["frequency_Hz"], 28.0, atol=0.05)   # 1/(8 W) spectral bins, peak interpolated
    assert_allclose(r["amplitude"], 5e-5, rtol=0.02)      # least squares with noise of 1/20 the ring
    assert abs(r["growth_per_s"]) < 0.02                  # constant envelope
    assert all(p["verdict"] == "oscillating" for p in r["phases"].values())


def test_a_growing_oscillation_is_oscillating_with_its_growth_rate() -> None:
    t = _t()
    r = _judge(_noisy(_motion(t) + 1e-5 * np.exp(1.0 * t) * np.sin(2 * np.pi * 3.0 * t)), t)
    assert r["verdict"] == "oscillating"
    assert_allclose(r["growth_per_s"], 1.0, atol=0.05)
    assert_allclose(r["frequency_Hz"], 3.0, atol=0.1)


def test_the_fingertip_failure_mode_at_1_8_Hz_is_resolved() -> None:
    t = _t()
    r = _judge(_motion(t) + 1e-4 * np.exp(0.3 * t) * np.sin(2 * np.pi * 1.8 * t), t)
    assert r["verdict"] == "oscillating"
    assert_allclose(r["frequency_Hz"], 1.8, atol=0.1)
    assert_allclose(r["growth_per_s"], 0.3, atol=0.05)


def test_a_limit_cycle_is_oscillating() -> None:
    t = _t()
    r = _judge(_noisy(_motion(t) + 1e-3 * np.sign(np.sin(2 * np.pi * 5.0 * t))), t)
    assert r["verdict"] == "oscillating"
    assert_allclose(r["frequency_Hz"], 5.0, atol=0.05)
    assert_allclose(r["amplitude"], 4e-3 / np.pi, rtol=0.02)  # a square wave's fundamental


@pytest.mark.parametrize("growth_per_s", [0.0, 0.5])
def test_a_period_2_chatter_at_the_nyquist_frequency_is_oscillating(growth_per_s: float) -> None:
    """The 500 Hz loop's chatter: the valve alternating sign every period (a sampled loop's eigenvalue
    near -1), a spectral peak at the upper edge, 250 Hz."""
    t = _t()
    n = np.arange(t.size)
    x = 0.1 + 9.9 * np.exp(growth_per_s * (t - t[-1])) * (-1.0) ** n
    r = O.classify(t, {"slave.valve": O.Signal(x, "V", 1e-4)}, np.zeros(t.size, bool))
    assert r["verdict"] == "oscillating" and r["signal"] == "slave.valve"
    assert_allclose(r["frequency_Hz"], FS_HZ / 2, atol=0.01)
    # the last window's least-squares amplitude: the envelope's mean over that window (W = 1.5 s)
    g, w = growth_per_s, 1.5
    mean_envelope = 1.0 if g == 0 else np.exp(-g * w) * np.expm1(g * w) / (g * w)
    assert_allclose(r["amplitude"], 9.9 * mean_envelope, rtol=1e-3)
    assert_allclose(r["growth_per_s"], growth_per_s, atol=0.01)


def test_a_decaying_ring_is_settling_while_above_the_floor_and_stable_once_in_it() -> None:
    t = _t()
    slow = _judge(_noisy(_motion(t) + 1e-3 * np.exp(-1.0 * t) * np.sin(2 * np.pi * 10.0 * t)), t)
    assert slow["verdict"] == "settling" and slow["sustained"] is False
    assert_allclose(slow["growth_per_s"], -1.0, atol=0.05)
    fast = _judge(_noisy(_motion(t) + 1e-3 * np.exp(-4.0 * t) * np.sin(2 * np.pi * 10.0 * t)), t)
    assert fast["verdict"] == "stable" and fast["sustained"] is False


@pytest.mark.parametrize("seed", range(5))
def test_noise_alone_is_stable(seed: int) -> None:
    t = _t()
    r = _judge(_noisy(_motion(t), seed), t)
    assert r["verdict"] == "stable", r


@pytest.mark.parametrize("noisy", [False, True])
def test_a_step_is_stable(noisy: bool) -> None:
    t = _t()
    x = _motion(t) + 2e-3 * (t > 3.6)
    r = _judge(_noisy(x) if noisy else x, t)
    assert r["verdict"] == "stable", r


def test_a_step_response_without_overshoot_is_stable() -> None:
    t = _t()
    x = _motion(t) + 2e-3 * np.where(t > 2.0, 1.0 - (1.0 + 20.0 * (t - 2.0)) * np.exp(-20.0 * (t - 2.0)), 0.0)
    assert _judge(_noisy(x), t)["verdict"] == "stable"


def test_a_ring_only_in_contact_is_found_in_the_contact_phase() -> None:
    t = _t(10.0)
    contact = (t >= 1.6) & (t < 3.4)
    x = _motion(t) + np.where(contact, 1e-4 * np.sin(2 * np.pi * 28.0 * t), 0.0)
    r = _judge(_noisy(x), t, contact)
    assert r["verdict"] == "oscillating" and r["phase"] == "contact"
    assert r["phases"]["free"]["verdict"] == "stable"
    assert r["phases"]["end"]["verdict"] == "stable"
    assert_allclose(r["phases"]["contact"]["frequency_Hz"], 28.0, atol=0.05)


def test_both_sides_and_every_signal_are_judged_and_the_carriers_named() -> None:
    t = _t()
    ring = np.sin(2 * np.pi * 12.0 * t)
    signals = {
        "master.position": O.Signal(_noisy(_motion(t), 2), "m", RES_M),
        "slave.position": O.Signal(_noisy(_motion(t), 3), "m", RES_M),
        "slave.pressure_p": O.Signal(3e5 + 2e3 * ring, "Pa", 25.0),
        "slave.valve": O.Signal(0.4 * ring, "V", 8.8e-5),
    }
    r = O.classify(t, signals, np.zeros(t.size, bool))
    assert r["verdict"] == "oscillating"
    assert set(r["carriers"]) == {"slave.pressure_p", "slave.valve"}
    assert r["signal"] in r["carriers"]


def test_a_value_not_finite_is_diverged_with_its_time() -> None:
    t = _t()
    x = _motion(t)
    x[t >= 4.0] = np.inf
    r = _judge(x, t)
    assert r["verdict"] == "diverged" and r["sustained"] is True
    assert_allclose(r["phases"]["free"]["diverged_at_s"], 4.0, atol=1.0 / FS_HZ)


def test_sustained_never_disagrees_with_the_verdict() -> None:
    t = _t()
    for x in (_motion(t), _motion(t) + 1e-4 * np.sin(2 * np.pi * 9.0 * t),
              _motion(t) + 1e-3 * np.exp(-1.0 * t) * np.sin(2 * np.pi * 9.0 * t)):
        r = _judge(_noisy(x), t)
        assert r["sustained"] is (r["verdict"] in ("oscillating", "diverged"))


def test_a_phase_too_short_is_not_judged() -> None:
    """Under MIN_PHASE_S (1 s) a phase has no verdict, and a run without any judged phase says so: no verdict,
    never a guess."""
    t = _t(0.8)
    r = _judge(_motion(t) + 1e-3 * np.sin(2 * np.pi * 28.0 * t), t)
    assert r["verdict"] is None and r["sustained"] is None and "no phase of 1 s" in r["reason"]
    assert all(p["verdict"] is None for p in r["phases"].values())


def test_irregular_motion_is_oscillating_and_a_kink_is_not() -> None:
    """Broadband motion well above the sensor's noise (a bounce: random 0.2 mm impacts) that does not
    decay is ``oscillating`` with no frequency; the start of a motion from rest (a kink a polynomial
    cannot fit) and the sensor's noise alone are not."""
    t = _t()
    rng = np.random.default_rng(3)
    bounce = np.convolve(rng.normal(0.0, 2e-4, t.size), np.exp(-np.arange(20) / 4.0), mode="same")
    r = _judge(_noisy(_motion(t) + bounce), t)
    assert r["verdict"] == "oscillating" and r["kind"] == "irregular" and r["frequency_Hz"] is None, r
    start = 0.05 + 0.02 * np.clip(t - 3.0, 0.0, None) ** 2  # at rest, then accelerating from 3 s
    assert _judge(_noisy(start), t)["verdict"] == "stable"
    # one transient is no sustained motion: a 2 N force step 1 s before the end, on the force sensor's noise
    f = 3.0 + 2.0 * (t > t[-1] - 1.0) + np.random.default_rng(4).normal(0.0, 0.01, t.size)
    r = O.classify(t, {"slave.force": O.Signal(f, "N", 0.01)}, np.zeros(t.size, bool))
    assert r["verdict"] == "stable", r
    # a ramp sampled at 1 kHz (an even moving average would leave half a sample of its slope)
    t1 = np.arange(0.0, 6.0, 0.001)
    ramp = 0.02 + 0.06 * t1 + np.random.default_rng(5).normal(0.0, NOISE_M, t1.size)
    assert O.classify(t1, {"slave.position": O.Signal(ramp, "m", RES_M)}, np.zeros(t1.size, bool))["verdict"] == "stable"


def test_the_rig_resolution_comes_from_the_parameter_files() -> None:
    r = O.rig_resolution()
    assert_allclose(r.position_m, RES_M, rtol=1e-12)
    assert_allclose(r.valve_V, 20.0 / 2 ** 16 / math.sqrt(12.0), rtol=1e-12)
    assert r.force_N > 0.01 and r.pressure_Pa == 25.0


def test_a_negative_resolution_is_refused() -> None:
    with pytest.raises(ValueError, match="resolution"):
        O.Signal(np.zeros(3), "m", -1.0)
