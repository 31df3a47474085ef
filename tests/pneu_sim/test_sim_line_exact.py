"""Exact laminar line (pneu_sim.model.line_exact): limits, modes, FRF peaks, a published result.

The hose is the MRI one of params/lines.yaml (4 mm bore); r, T from
params/plant.yaml, mu from params/lines.yaml.  Tolerances are stated with
each assertion and justified in a comment.
"""
from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import minimize_scalar
from scipy.special import ive

from pneu_sim.model import line_exact as le
from pneu_sim.model import lines
from pneu_sim.model.lines import LineParams
from pneu_sim.model.params import params_dir

DIAMETER_M = 4.0e-3
ATM_PA = 101325.0           # 76 cm Hg


@pytest.fixture(scope="module")
def air(model):
    """(r, T, mu) of the project's parameter files."""
    gas = lines.load_lines(params_dir() / "lines.yaml").gas
    cyl = model.cylinder
    return cyl.gas_constant_J_per_kgK, cyl.temperature_K, gas.dynamic_viscosity_Pa_s


def _tube(air, length_m: float, pressure_Pa: float, diameter_m: float = DIAMETER_M, **kw) -> le.TubeAir:
    r, t, mu = air
    return le.TubeAir(length_m, diameter_m, pressure_Pa, r, t, mu, **kw)


def test_from_params_matches_plain_floats(model, air) -> None:
    gas = lines.load_lines(params_dir() / "lines.yaml").gas
    tube = le.TubeAir.from_params(LineParams(5.0, DIAMETER_M), gas, model.cylinder, 3.0e5)
    assert tube == _tube(air, 5.0, 3.0e5)


def test_series_and_bessel_branches_agree() -> None:
    """1 - G from the power series (used for |z| <= 1) and from I0, I1 (|z| > 1) agree at |z| = 1."""
    for phase in np.linspace(-math.pi / 2, math.pi / 2, 7):
        z2 = cmath.exp(1j * phase)
        z = cmath.sqrt(z2)
        series = le._one_minus_g_series(np.array([z2 / 4.0]))[0]
        bessel = 1.0 - 2.0 * ive(1, z) / (z * ive(0, z))
        # |1 - G| ~ 1/8 there: the Bessel form loses one digit to the cancellation (~1e-15): rtol 1e-13
        assert_allclose(series, bessel, rtol=1e-13)


def test_low_frequency_limit_poiseuille_and_isothermal(air) -> None:
    """Z -> 8 mu / (pi R^4) / rho + (4/3) s / A, Y -> A s / (r T) as omega R^2 / nu -> 0."""
    tube = _tube(air, 5.0, 3.0e5)
    r_m = tube.radius_m
    rho = tube.density_kg_per_m3
    mu = tube.dynamic_viscosity_Pa_s
    assert_allclose(rho * le.series_impedance_per_m(0.0, tube), 8.0 * mu / (math.pi * r_m ** 4), rtol=1e-14)
    # 32 mu / d^2 on the mean velocity: pressure gradient per (q / (rho A))
    assert_allclose(rho * tube.area_m2 * le.series_impedance_per_m(0.0, tube),
                    32.0 * mu / DIAMETER_M ** 2, rtol=1e-14)
    omega = 1e-3 * tube.viscous_rate_per_s          # omega R^2 / nu = 1e-3
    z = le.series_impedance_per_m(1j * omega, tube)
    y = le.shunt_admittance_per_m(1j * omega, tube)
    # corrections are O((omega R^2 / nu)^2) = 1e-6 relative: rtol 1e-5
    assert_allclose(rho * z.real, 8.0 * mu / (math.pi * r_m ** 4), rtol=1e-5)
    assert_allclose(z.imag / omega, 4.0 / (3.0 * tube.area_m2), rtol=1e-5)
    assert_allclose(y.imag / omega, tube.area_m2 / tube.rT_J_per_kg, rtol=1e-5)
    # the loss of Y starts at O(omega^2): its real part is (gamma-1) Pr omega^2 R^2 / (8 nu) of Im
    assert abs(y.real) < 1e-3 * y.imag


def test_high_frequency_limit_lossless_adiabatic(air) -> None:
    """Gamma / s -> 1 / sqrt(gamma r T), Z_c -> c / A when the boundary layers are thin."""
    tube = _tube(air, 5.0, 3.0e5)
    shear = 1.0e4                                     # R sqrt(omega / nu)
    omega = shear ** 2 * tube.viscous_rate_per_s
    s = 1j * omega
    c = tube.adiabatic_wave_speed_m_per_s
    assert_allclose(c, math.sqrt(1.4 * tube.rT_J_per_kg), rtol=1e-15)
    # Kirchhoff: relative defects (1 + (gamma - 1) / sqrt(Pr)) / (sqrt(2) shear) = 1.04e-4: rtol 2e-4
    assert_allclose(le.propagation_per_m(s, tube) / s, 1.0 / c, rtol=2e-4)
    assert_allclose(le.characteristic_impedance(s, tube), c / tube.area_m2, rtol=2e-4)
    assert_allclose(le.phase_velocity_m_per_s(omega / (2 * math.pi), tube), c, rtol=2e-4)


def test_lossless_line_modes_are_quarter_and_half_waves(air) -> None:
    """With mu -> 0 the boundary layers vanish: f_k = (2k-1) c / (4L) blocked, k c / (2L) open."""
    r, t, _ = air
    tube = le.TubeAir(5.0, DIAMETER_M, 3.0e5, r, t, 1e-20)
    c = tube.adiabatic_wave_speed_m_per_s
    blocked = [m.natural_frequency_Hz for m in le.modes(tube, "blocked", 3)]
    open_ = [m.natural_frequency_Hz for m in le.modes(tube, "open", 3)]
    # residual defect (1 + (gamma-1)/sqrt(Pr)) sqrt(nu) / (R sqrt(2 omega)) = 2.7e-9 at mu = 1e-20 Pa s: rtol 1e-7
    assert_allclose(blocked, [(2 * k - 1) * c / 20.0 for k in (1, 2, 3)], rtol=1e-7)
    assert_allclose(open_, [k * c / 10.0 for k in (1, 2, 3)], rtol=1e-7)


@pytest.mark.parametrize("pressure_bar, f_n_Hz, zeta", [(1.2, 14.48, 0.214), (3.0, 15.35, 0.127),
                                                      (5.0, 15.73, 0.096)])
def test_first_blocked_mode_as_measured_against_the_model(air, pressure_bar, f_n_Hz, zeta) -> None:
    """A 5 m x 4 mm line, blocked, absolute mean pressure: the exact column of the comparison with the
    quasi-steady line model that started the frequency-dependent one (docs/model-and-control.md).

    Its f_n is |s_1| / (2 pi) (undamped natural frequency; the damped one
    is 14.14 / 15.22 / 15.65 Hz) and zeta = -Re(s_1) / |s_1|.  We reproduce
    14.475 / 15.347 / 15.726 Hz and 0.2140 / 0.1270 / 0.0958: equal to the
    table's 4 / 3 digits.
    """
    mode = le.modes(_tube(air, 5.0, pressure_bar * 1e5), "blocked", 1)[0]
    # the table is rounded to 0.01 Hz and 0.001: half a unit of its last digit
    assert_allclose(mode.natural_frequency_Hz, f_n_Hz, atol=0.005)
    assert_allclose(mode.damping_ratio, zeta, atol=0.0005)


@pytest.mark.parametrize("pressure_bar", [1.2, 3.0, 5.0])
@pytest.mark.parametrize("end", ["blocked", "open"])
def test_poles_are_the_zeros_and_the_frf_peaks(air, pressure_bar, end) -> None:
    """The found poles zero cosh / sinh(Gamma L), and |FRF| peaks at their damped frequencies."""
    tube = _tube(air, 5.0, pressure_bar * 1e5)
    for mode in le.modes(tube, end, 3):
        gl = le.propagation_per_m(mode.pole_per_s, tube) * tube.length_m
        d = cmath.cosh(gl) if end == "blocked" else cmath.sinh(gl)
        # |d| ~ |s - s_k| L / c near the root; the secant stops at |ds| ~ 1e-13 |s_k|
        assert abs(d) < 1e-9
        theta = (mode.index - 0.5) * math.pi if end == "blocked" else mode.index * math.pi
        assert_allclose(gl, 1j * theta, atol=1e-9)
        fd = mode.damped_frequency_Hz
        peak = minimize_scalar(lambda f: -abs(le.frequency_response(np.array([f]), tube, end)[0]),
                               bracket=(0.97 * fd, fd, 1.03 * fd), tol=1e-10).x
        # 1 / |D(j omega)| peaks at Im s_k to first order in Re s_k; the curvature of D and
        # the conjugate root move it by <= 0.1 % for zeta <= 0.22 (measured): rtol 2e-3
        assert_allclose(peak, fd, rtol=2e-3)


def test_frf_limits_and_volume_end(air) -> None:
    """DC gains; a zero volume is the blocked end; the volume-closed modes solve their own equation."""
    tube = _tube(air, 5.0, 3.0e5)
    f = np.array([0.0, 10.0, 40.0])
    assert_allclose(le.frequency_response(f[:1], tube, "blocked"), [1.0], rtol=1e-14)
    assert_allclose(le.frequency_response(f[:1], tube, "open"),
                    [1.0 / (tube.poiseuille_resistance_per_m * tube.length_m)], rtol=1e-14)
    s = 2j * math.pi * f
    assert_allclose(le.volume_pressure_ratio(s, tube, 0.0, 1.2), le.blocked_pressure_ratio(s, tube), rtol=1e-14)
    m = le.transmission_matrix(s[2], tube)
    assert_allclose(np.linalg.det(m), 1.0, rtol=1e-12)      # reciprocal two-port
    assert_allclose(1.0 / m[0, 0], le.blocked_pressure_ratio(s[2], tube), rtol=1e-14)
    assert_allclose(1.0 / m[0, 1], le.open_flow_ratio(s[2], tube), rtol=1e-14)
    assert_allclose([x.pole_per_s for x in le.volume_modes(tube, 0.0, 1.2, 3)],
                    [x.pole_per_s for x in le.modes(tube, "blocked", 3)], rtol=1e-10)
    volume = 10.5e-6                                         # the chamber at mid-stroke
    for mode in le.volume_modes(tube, volume, 1.2, 2):
        d = 1.0 / le.volume_pressure_ratio(mode.pole_per_s, tube, volume, 1.2)
        assert abs(d) < 1e-9
    # a chamber lowers the first mode below the blocked line's
    assert le.volume_modes(tube, volume, 1.2, 1)[0].natural_frequency_Hz < 15.35


@pytest.mark.parametrize("radius_cm, frequency_Hz", [(1.0, 1000.0), (0.5, 3000.0)])
def test_kirchhoff_wide_tube_as_published_by_weston(air, radius_cm, frequency_Hz) -> None:
    """Against D. E. Weston, "The theory of the propagation of plane sound waves in tubes",
    Proc. Phys. Soc. B 66, 695-709 (1953), Eqs. (1) and (2) on p. 695: Kirchhoff's wide-tube
    formulae with Weston's numbers "for air at 20 degC and 76 cm Hg"::

        phase velocity  c' = 3.434e4 (1 - 0.162 / (r sqrt(f)))  cm/s
        attenuation     m' = 2.964e-5 sqrt(f) / r               1/cm   (r in cm, f in Hz)

    read from the text of the paper's first page (studylib.net copy).  The
    exact solution must approach them in a wide tube (shear wave number
    ``R sqrt(omega / nu)`` of 205 and 177 here).  Compared: the velocity
    defect ``1 - c'/c`` (our c = 343.2 m/s, his 343.4) and the attenuation.
    """
    tube = _tube(air, 1.0, ATM_PA, diameter_m=2.0 * radius_cm / 100.0)
    defect = 1.0 - le.phase_velocity_m_per_s(frequency_Hz, tube) / tube.adiabatic_wave_speed_m_per_s
    attenuation_per_cm = le.attenuation_per_m(frequency_Hz, tube) / 100.0
    # 1.5 %: Weston's constants have 3 digits (0.3 %); his gamma' = sqrt(nu) + (gamma-1) sqrt(nu/Pr) = 0.574
    # cgs against our 0.5714 (mu = 1.81e-5, Pr = 0.71: 0.45 %); the first-order formula drops terms of
    # relative size ~1.2 / shear (0.6-0.7 %).  Measured: defect -1.0 / -1.1 %, attenuation +0.1 / +0.2 %.
    assert_allclose(defect, 0.162 / (radius_cm * math.sqrt(frequency_Hz)), rtol=0.015)
    assert_allclose(attenuation_per_cm, 2.964e-5 * math.sqrt(frequency_Hz) / radius_cm, rtol=0.015)


def test_vectorized_frf_matches_scalar(air) -> None:
    tube = _tube(air, 2.0, 5.0e5)
    f = np.linspace(0.0, 200.0, 5)
    vec = le.frequency_response(f, tube, "open")
    one = [le.open_flow_ratio(2j * math.pi * x, tube) for x in f]
    assert_allclose(vec, one, rtol=1e-14)
