"""Displayed impedance (pneu_sim.studies.displayed): the estimator on signals with known answers, the slave's
measured impedance against the environment's own (Eq. 18, exact for a linear body), the command line."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pneu_sim.model.hand import PressAndProbe
from pneu_sim.studies import displayed as D


@pytest.mark.parametrize("k,b", [(200.0, 100.0), (2e5, 1e4), (-50.0, 300.0)])
def test_estimator_recovers_a_known_impedance_with_offset_and_drift(k: float, b: float) -> None:
    """f = k y + b dy/dt on y = offset + drift + A sin: Z = k + j w b exactly (to rounding), whatever the
    offset, the drift and the starting phase; the per-period spread is zero."""
    f_hz, t = 0.25, np.arange(0.0, 20.0, 0.002)
    w = 2 * math.pi * f_hz
    y = 0.08 + 1e-4 * t + 2e-3 * np.sin(w * t + 0.7)
    v = 1e-4 + 2e-3 * w * np.cos(w * t + 0.7)
    est = D.impedance_at(t, 3.0 + k * y + b * v, y, f_hz, 4.0, 3)
    assert_allclose(est["stiffness_N_per_m"], k, rtol=1e-9, atol=1e-6)
    assert_allclose(est["damping_Ns_per_m"], b, rtol=1e-9, atol=1e-6)
    assert_allclose(est["position_amplitude_mm"], 2.0, rtol=1e-9)
    assert est["stiffness_se_N_per_m"] < 1e-6 * max(1.0, abs(k)) and est["periods"] == 3


def test_estimator_refuses_what_it_cannot_estimate() -> None:
    t = np.arange(0.0, 5.0, 0.002)
    y = np.sin(2 * math.pi * 0.25 * t)
    with pytest.raises(ValueError, match="ends before"):
        D.impedance_at(t, y, y, 0.25, 1.0, 3)
    bad = y.copy()
    bad[10] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        D.impedance_at(t, bad, y, 0.25, 0.0, 1)
    with pytest.raises(ValueError, match="no motion"):
        D.impedance_at(t, y, np.zeros_like(t), 0.25, 0.0, 1)


def test_the_probe_is_continuous_and_starts_after_the_press() -> None:
    p = PressAndProbe(0.07, 0.08, 1.0, 0.002, 0.25, 3.0)
    assert p(0.5)[0] < 0.08 and p(2.0) == (0.08, 0.0)
    assert_allclose(p(3.0)[0], 0.08) and p(3.0)[1] > 0.0
    assert_allclose(p(4.0)[0], 0.082, rtol=1e-12)  # a quarter period in: the crest
    with pytest.raises(ValueError):
        PressAndProbe(0.07, 0.08, 1.0, 0.002, 0.25, 0.5)  # probing before the press has risen


def test_the_slave_measures_the_environments_own_impedance(model) -> None:
    """Paper plant (exact sensors), soft obstacle, 0 s: f_e / y_s at the probe's frequency is Eq. (18)'s
    Z_e = K_e - M_e w^2 + j w B_e (175.3 N/m, 100 N s/m): within 1 % and 2 % (measured 0.05 % and 0.02 %).
    The displayed one is finite and positive, and the slave stayed on the obstacle."""
    r = D.displayed_impedance(model, "soft", 0.0, plant="paper", hose_m=None)
    ze = D.environment_impedance(model.environments["soft"], D.PROBE_HZ)
    assert r["in_contact"] and r["reason"] is None
    assert_allclose(r["slave"]["stiffness_N_per_m"], ze.real, rtol=0.01)
    assert_allclose(r["slave"]["damping_Ns_per_m"], ze.imag / (2 * math.pi * D.PROBE_HZ), rtol=0.02)
    assert 0.0 < r["stiffness_ratio"] < 2.0 and math.isfinite(r["damping_ratio"])
    assert r["dissipated_J"] == {"master": None, "slave": None}  # 4ch: no passivity controller


def test_command_one_cell_and_bad_arguments(tmp_path) -> None:
    cmd = [sys.executable, "-m", "pneu_sim.displayed"]
    out = subprocess.run(cmd + ["--delays", "0", "--arch", "tdpa-er", "--env", "soft", "--grip", "fingertip",
                                "--jobs", "1", "--json", "--plot", str(tmp_path / "d.png")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)["rows"]
    assert len(rows) == 1 and rows[0]["architecture"] == "tdpa-er" and rows[0]["grip"] == "fingertip"
    assert rows[0]["observed"] == "stable" and rows[0]["in_contact"]
    assert {"stiffness_ratio", "damping_ratio", "force_tracking_rms_N", "free_tracking_rms_mm"} <= set(rows[0])
    assert (tmp_path / "d.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "[displayed]" in out.stderr
    for bad, name in ((["--delays", "x"], "--delays"), (["--arch", "wave"], "--arch"), (["--grip", "palm"], "--grip"),
                      (["--hose", "-1"], "--hose"), (["--plot", str(tmp_path / "d.txt")], "--plot")):
        r = subprocess.run(cmd + bad, capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and name in r.stderr and len(r.stderr.strip().splitlines()) == 1, (bad, r.stderr)
