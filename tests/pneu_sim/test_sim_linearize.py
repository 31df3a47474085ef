"""Tangent linearization (Eq. 5-8) against a numerical Jacobian and the nonlinear model."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

from pneu_sim.analysis.linearize import amplitude_for, discretize, linearize, numerical_jacobian, validate
from pneu_sim.model.valve import balance_pressure


@pytest.mark.parametrize("y", [0.01, 0.05, 0.08])
@pytest.mark.parametrize("u", [-4.0, 0.0, 2.0])
def test_jacobian_matches_finite_differences(model, y: float, u: float) -> None:
    lin = linearize(model.cylinder, model.valve, y, u)
    a_num, b_num = numerical_jacobian(model.cylinder, model.valve, lin.point)
    scale = np.abs(lin.A).max(axis=1, keepdims=True)
    assert_allclose(a_num / scale, lin.A / scale, rtol=0, atol=1e-6)
    assert_allclose(b_num, lin.B, rtol=1e-6, atol=1e-9 * np.abs(lin.B).max())


def test_structure_of_eq5(model) -> None:
    lin = linearize(model.cylinder, model.valve, 0.05, 0.0)
    c = model.cylinder
    assert lin.A[2, 2] == pytest.approx(-c.viscous_friction_Ns_per_m / c.mass_kg)  # -b/M, not +b_v/M
    assert_allclose(lin.A[3], [0, 0, 1, 0])  # position row
    assert lin.A[0, 0] == pytest.approx(-1 / lin.tau_p_s) and lin.tau_p_s > 0
    assert lin.B[0] > 0 > lin.B[1]  # u > 0 fills P, empties N


def test_eq8_is_exact_at_symmetric_point(model) -> None:
    lin = linearize(model.cylinder, model.valve, 0.05, 0.0)
    num, den = lin.transfer()
    n3, d3 = lin.third_order()
    w = np.logspace(-1, 2.5, 60) * 2 * np.pi
    _, h4 = signal.freqs(num, den, w)
    _, h3 = signal.freqs(n3, d3, w)
    assert_allclose(h3, h4, rtol=1e-6)
    assert 0 < lin.xi and lin.omega0_rad_s > 0 and lin.lam > 0


def test_eq8_close_off_centre(model) -> None:
    lin = linearize(model.cylinder, model.valve, 0.02, 0.0)
    num, den = lin.transfer()
    n3, d3 = lin.third_order()
    w = np.logspace(-1, np.log10(20), 40) * 2 * np.pi  # the operator's band
    _, h4 = signal.freqs(num, den, w)
    _, h3 = signal.freqs(n3, d3, w)
    assert np.max(np.abs(h3 - h4) / np.abs(h4)) < 0.10  # 5.7 % at 20 Hz here


def test_static_force_gain_is_the_slope_of_the_blocked_force(model) -> None:
    c, v = model.cylinder, model.valve
    lin = linearize(c, v, 0.05, 0.0)
    du = 0.01
    force = lambda u: c.piston_area_m2 * (balance_pressure(v, u, 5e4, 8e5) - balance_pressure(v, -u, 5e4, 8e5))  # noqa: E731
    assert lin.static_force_gain_N_per_V == pytest.approx((force(du) - force(-du)) / (2 * du), rel=1e-5)


def test_zoh_discretization_matches_scipy(model) -> None:
    lin = linearize(model.cylinder, model.valve, 0.05, 0.0)
    phi, gam = discretize(lin.A, lin.B, 0.002)
    ad, bd, *_ = signal.cont2discrete((lin.A, lin.B.reshape(4, 1), np.eye(4), np.zeros((4, 1))), 0.002)
    assert_allclose(phi, ad, rtol=1e-9, atol=1e-12)
    assert_allclose(gam, bd[:, 0], rtol=1e-9, atol=1e-9 * np.abs(bd).max())


@pytest.mark.parametrize("omega", [1.0, 10.0])
def test_section_1d_validation(model, omega: float) -> None:
    lin = linearize(model.cylinder, model.valve, 0.05, 0.0)
    amp = amplitude_for(lin, 1.0, 0.04)
    res = validate(model.cylinder, model.valve, y_m=0.05, omega_rad_s=omega, amplitude_V=amp)
    # paper: 2.5e-3 at 1 rad/s over a 10 s, stroke-long sine
    assert res.max_relative_error < 5e-3
    assert res.displacement_amplitude_m > (0.035 if omega == 1.0 else 0.002)


def test_linearize_command_prints_the_figures() -> None:
    import json
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "pneu_sim.linearize", "--json"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["jacobian_max_rel_diff"] < 1e-6
    assert [v["omega_rad_s"] for v in out["validation"]] == [1.0, 10.0]
    assert out["validation"][0]["max_relative_error"] < 5e-3
    assert out["static_force_gain_N_per_V"] > 0 and out["omega0_rad_s"] > 0


@pytest.mark.parametrize("args, needle", [(["--y", "2"], "--y"), (["--y", "nan"], "--y"), (["--u", "nan"], "--u"),
                                          (["--u", "11"], "--u"), (["--stroke-fraction", "0"], "--stroke-fraction"),
                                          (["--params-dir", "/nonexistent"], "/nonexistent")])
def test_linearize_command_bad_input(args: list[str], needle: str) -> None:
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "pneu_sim.linearize", *args], capture_output=True, text=True)
    assert res.returncode == 2 and needle in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
