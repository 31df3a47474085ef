"""Metric definitions on synthetic series with known answers."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import savgol_filter

from pneu_sim.analysis import metrics as M


def _run(y_m, y_s, f_h, f_e, contact, t) -> M.RunData:
    ns = (t * 1e9).astype(np.int64)
    z = np.zeros_like(t)
    return M.RunData(M.SideSeries(ns, y_m, z, f_h), M.SideSeries(ns, y_s, z, f_e), ns, contact,
                     np.full(10, 5_000_000, dtype=np.int64), np.arange(10, dtype=np.int64) * 1_000_000)


def test_known_values() -> None:
    t = np.arange(0, 10, 0.002)
    contact = t >= 4.0
    y_s = 0.05 + 0.001 * np.sin(2 * np.pi * 0.3 * t)
    y_m = y_s + 0.002  # constant 2 mm lead
    f_h = np.where(contact, 10.0, 0.5 * np.sin(t))
    f_e = np.where(contact, 7.0, 0.0)
    r = M.compute(_run(y_m, y_s, f_h, f_e, contact, t))
    assert r["first_contact_s"] == pytest.approx(4.0)
    assert r["free_tracking_rms_mm"] == pytest.approx(2.0)
    assert r["free_force_peak_N"] == pytest.approx(0.5, rel=1e-3)
    assert r["contact_force_rms_N"] == pytest.approx(3.0)
    assert r["delay_ms"]["master_to_slave"]["p50"] == 5.0
    assert r["delay_ms"]["slave_to_master"]["max"] == 9.0
    assert r["period_ms"]["master"]["p50"] == pytest.approx(2.0)
    assert r["stability"]["verdict"] == "stable"


def test_sustained_oscillation_is_found_with_its_frequency() -> None:
    t = np.arange(0, 10, 0.002)
    y = 0.05 + 0.002 * np.sin(2 * np.pi * 10.0 * t)  # 2 mm at 10 Hz, sustained
    r = M.compute(_run(y, y, 0 * t, 0 * t, np.zeros(t.size, bool), t))
    st = r["stability"]
    assert st["verdict"] == "oscillating" and st["sustained"] is True
    assert st["unit"] == "m" and st["signal"].endswith(".position")
    assert st["amplitude"] == pytest.approx(0.002, rel=0.05)
    assert st["frequency_Hz"] == pytest.approx(10.0, abs=0.1)
    assert st["hf_peak_Hz"] == pytest.approx(10.0, abs=0.2)
    assert M.observation(st)["observed"] == "unstable"
    assert M.oscillation_text(M.observation(st)).startswith("10.0 Hz, 2 mm")


def test_decaying_oscillation_is_settling() -> None:
    t = np.arange(0, 10, 0.002)
    y = 0.05 + 0.02 * np.exp(-0.3 * t) * np.sin(2 * np.pi * 3.0 * t)
    r = M.compute(_run(y, y, 0 * t, 0 * t, np.zeros(t.size, bool), t))
    assert r["stability"]["verdict"] == "settling" and r["stability"]["sustained"] is False
    assert r["stability"]["growth_per_s"] == pytest.approx(-0.3, abs=0.03)
    assert M.observation(r["stability"])["observed"] == "stable"


def test_non_finite_is_diverged() -> None:
    t = np.arange(0, 2, 0.002)
    y = np.full(t.size, 0.05)
    y[-1] = np.nan
    assert M.compute(_run(y, y, 0 * t, 0 * t, np.zeros(t.size, bool), t))["stability"]["verdict"] == "diverged"


def test_savgol_residual_matches_scipy() -> None:
    rng = np.random.default_rng(0)
    y = np.cumsum(rng.normal(size=500))
    mine = M._savgol_residual(y, 101)
    ref = (y - savgol_filter(y, 101, 3))[50:-50]
    np.testing.assert_allclose(mine, ref, rtol=0, atol=1e-9)


@pytest.mark.parametrize("amp_N, rate, sustained", [
    (0.3, 0.0, True),     # a small limit cycle, 30x the force sensor's 0.01 N RMS
    (0.3, -0.1, True),    # growing
    (3.0, 0.3, False),    # decaying (x0.74 per second, below the 0.9 ratio), still above the floor
    (0.002, 0.0, False),  # a fifth of the force sensor's noise RMS: under the floor it would leave
])
def test_sustained_flag(amp_N, rate, sustained) -> None:
    t = np.arange(0, 10, 0.002)
    y = np.full(t.size, 0.08)
    f_e = 3.0 + amp_N * np.exp(-rate * t) * np.sin(2 * np.pi * 23.0 * t + 0.3)
    st = M.compute(_run(y, y, f_e, f_e, np.ones(t.size, bool), t))["stability"]
    assert st["sustained"] is sustained, st


def test_sustained_flag_of_a_diverged_run() -> None:
    t = np.arange(0, 2, 0.002)
    y = np.full(t.size, 0.05)
    y[-3] = np.inf
    with np.errstate(invalid="ignore"):  # inf - inf in the tracking error
        st = M.compute(_run(y, y, 0 * t, 0 * t, np.zeros(t.size, bool), t))["stability"]
    assert st["verdict"] == "diverged" and st["sustained"] is True


def test_repeat_summary_gives_medians_spreads_and_verdicts() -> None:
    """``orchestrate --repeat N``'s figures: the median, the extremes and their spread of each metric, and how
    many runs got each verdict; a metric no run had is None, a non-finite one an error."""
    from pneu_sim.analysis.metrics import REPEATED, repeat_summary, repeat_text

    def run(peak: float, verdict: str, contact: float | None = 1.59) -> dict:
        r = {key: 1.0 for key, _l, _f in REPEATED}
        r.update(contact_force_peak_N=peak, first_contact_s=contact, stability={"verdict": verdict})
        return r

    rep = repeat_summary([run(5.7, "stable"), run(10.2, "oscillating"), run(7.0, "stable", None)])
    assert rep["runs"] == 3 and rep["verdicts"] == {"stable": 2, "oscillating": 1}
    assert (rep["median"]["contact_force_peak_N"], rep["min"]["contact_force_peak_N"],
            rep["max"]["contact_force_peak_N"]) == (7.0, 5.7, 10.2)
    assert rep["spread"]["contact_force_peak_N"] == pytest.approx(4.5, abs=1e-12)
    assert rep["median"]["first_contact_s"] == 1.59 and rep["spread"]["first_contact_s"] == 0.0  # two runs had it
    text = repeat_text(rep)
    assert "peak f_e (N)" in text and "7.00       5.70      10.20       4.50" in text
    with pytest.raises(ValueError, match="contact_force_peak_N"):
        repeat_summary([run(float("nan"), "stable")])
