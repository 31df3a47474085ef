"""The hose model with frequency-dependent losses against the exact laminar line.

The reference is :mod:`pneu_sim.model.line_exact` (viscous and thermal boundary layers solved with Bessel
functions; Zwikker-Kosten, Nichols, Brown), not a second copy of the lumped model.  The model is the one the
kernel integrates: ``lines.pack_line`` with ``params/lines.yaml`` (losses: frequency-dependent), segments for
the 0.5 ms RK4 substep, linearized at rest by central differences of ``lines.line_rhs``.

Targets: the first three modes' natural frequency within 2 % and decay rate within 15 %, blocked and open far
end, 2 / 5 / 10 m x 4 mm, 1-5 bar (measured: at most 1.39 % and 5.2 %); the pressure frequency response within
10 % up to 200 Hz (measured: at most 3.9 %, 10 m at 5 bar; the quasi-steady model is off by up to 1100 % there).
"""
from __future__ import annotations

import dataclasses
import math

import line_reference as LR
import numpy as np
import pytest

from pneu_sim.model import line_exact as E
from pneu_sim.model import lines as L
from pneu_sim.model.params import params_dir

SUBSTEP_S = 0.5e-3
LENGTHS_M = (2.0, 5.0, 10.0)
PRESSURES_BAR = (1.0, 2.0, 3.0, 5.0)
OPEN_END_M3 = 1e3
"""A far-end volume so large that its pressure stays put: the open end."""


@pytest.fixture(scope="module")
def gas():
    g = L.load_lines(params_dir() / "lines.yaml").gas
    assert g.losses == "frequency-dependent"
    return g


def _line(model, length_m: float) -> L.LineParams:
    return dataclasses.replace(model.lines.p, length_m=length_m)


def _modes(model, gas, length_m: float, bar: float, end: str) -> tuple[np.ndarray, tuple]:
    line = _line(model, length_m)
    packed = L.pack_line(line, gas, model.cylinder, SUBSTEP_S)
    ev = LR.linearized_line_poles(packed, model.cylinder, 0.0 if end == "blocked" else OPEN_END_M3, bar * 1e5)
    ev = ev[ev.imag > 1.0]
    ev = ev[np.argsort(ev.imag)][:3]
    return ev, E.modes(E.TubeAir.from_params(line, gas, model.cylinder, bar * 1e5), end, 3)


@pytest.mark.parametrize("end", ["blocked", "open"])
@pytest.mark.parametrize("bar", PRESSURES_BAR)
@pytest.mark.parametrize("length_m", LENGTHS_M)
def test_first_three_modes_against_the_exact_line(model, gas, length_m: float, bar: float, end: str) -> None:
    ev, exact = _modes(model, gas, length_m, bar, end)
    assert len(ev) == 3
    for s, mode in zip(ev, exact):
        assert abs(s) / (2 * math.pi) == pytest.approx(mode.natural_frequency_Hz, rel=0.02)
        assert -s.real == pytest.approx(mode.decay_rate_per_s, rel=0.15)


@pytest.mark.parametrize("bar", [1.0, 5.0])
def test_the_quasi_steady_model_misses_them(model, gas, bar: float) -> None:
    """The old model on the same grid, first mode: 18 % (1 bar) and 9 % (5 bar) too high, its decay 29 % and
    64 % too slow (over the first three modes up to 92 %: the reason for the new model)."""
    qs = dataclasses.replace(gas, losses="quasi-steady")
    ev, exact = _modes(model, qs, 5.0, bar, "blocked")
    assert abs(ev[0]) / (2 * math.pi) > 1.05 * exact[0].natural_frequency_Hz
    assert -ev[0].real < 0.8 * exact[0].decay_rate_per_s


@pytest.mark.parametrize("end", ["blocked", "open"])
@pytest.mark.parametrize("length_m", LENGTHS_M)
def test_modes_as_rk4_realizes_them(model, gas, length_m: float, end: str) -> None:
    """The kernel's RK4 at 0.5 ms maps each eigenvalue to R(lambda h) = 1 + z + z^2/2 + z^3/6 + z^4/24; the
    continuous equivalent log(R)/h stays within 2.5 % / 15 % of the exact modes (its third mode at 245 Hz of
    2 m shifts most, 2.06 %), and every eigenvalue (the loss states' included) is inside RK4's region."""
    for bar in (1.0, 5.0):
        line = _line(model, length_m)
        packed = L.pack_line(line, gas, model.cylinder, SUBSTEP_S)
        vol = 0.0 if end == "blocked" else OPEN_END_M3
        jac = LR.linearized_line(packed, model.cylinder, vol, bar * 1e5)[1:, 1:]
        lam = np.linalg.eigvals(jac)
        z = lam * SUBSTEP_S
        amp = 1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24
        assert np.max(np.abs(amp)) <= 1.0 + 1e-9
        assert np.max(np.abs(z)) <= L.RK4_SPECTRAL_MARGIN
        s_eff = np.log(amp.astype(complex)) / SUBSTEP_S
        s_eff = s_eff[s_eff.imag > 1.0]
        s_eff = s_eff[np.argsort(s_eff.imag)][:3]
        exact = E.modes(E.TubeAir.from_params(line, gas, model.cylinder, bar * 1e5), end, 3)
        for s, mode in zip(s_eff, exact):
            assert abs(s) / (2 * math.pi) == pytest.approx(mode.natural_frequency_Hz, rel=0.025)
            assert -s.real == pytest.approx(mode.decay_rate_per_s, rel=0.15)


@pytest.mark.parametrize("bar", PRESSURES_BAR)
@pytest.mark.parametrize("length_m", LENGTHS_M)
def test_frequency_response_against_the_exact_line(model, gas, length_m: float, bar: float) -> None:
    """Blocked line driven in pressure, |p_L / p_0| from 1 to 200 Hz: within 10 % (measured at most 3.9 %)."""
    line = _line(model, length_m)
    packed = L.pack_line(line, gas, model.cylinder, SUBSTEP_S)
    f = np.linspace(1.0, 200.0, 400)
    exact = np.abs(E.frequency_response(f, E.TubeAir.from_params(line, gas, model.cylinder, bar * 1e5), "blocked"))
    lumped = np.abs(LR.line_frequency_response(packed, model.cylinder, 0.0, bar * 1e5, f))
    np.testing.assert_allclose(lumped, exact, rtol=0.10)


@pytest.mark.parametrize("diameter_m", [2.5e-3, 3e-3, 5e-3])
def test_other_bores_against_the_exact_line(model, gas, diameter_m: float) -> None:
    """Bores the fit did not see (a narrower one with its rates scaled, a wider one with the fit's own): the same
    blocked response within 10 % (measured at most 5.8 / 6.6 / 9.9 % over 2-10 m and 1-5 bar; 6 mm is 16.8 %
    off, the module docstring says so)."""
    f = np.linspace(1.0, 200.0, 200)
    for length_m in LENGTHS_M:
        line = dataclasses.replace(model.lines.p, length_m=length_m, inner_diameter_m=diameter_m)
        packed = L.pack_line(line, gas, model.cylinder, SUBSTEP_S)
        for bar in (1.0, 3.0, 5.0):
            tube = E.TubeAir.from_params(line, gas, model.cylinder, bar * 1e5)
            exact = np.abs(E.frequency_response(f, tube, "blocked"))
            lumped = np.abs(LR.line_frequency_response(packed, model.cylinder, 0.0, bar * 1e5, f))
            np.testing.assert_allclose(lumped, exact, rtol=0.10)


@pytest.mark.parametrize("length_m", LENGTHS_M)
def test_input_admittance_in_the_loop_band(model, gas, length_m: float) -> None:
    """What the valve and the delayed loop see below the line's first mode: the blocked line's input admittance
    ``q_0 / p_0`` at 0.1-5 Hz within 12 % of the exact line's (measured at most 11.9 %, 2 m at 1 bar at 5 Hz; 10.4 %
    at 1.8 Hz, 10 m at 5 bar, where the fixed heat-exchange rate cannot follow the thermal boundary layer's
    pressure-dependent transition), and closer than the quasi-steady model (up to 16.5 % at 3 bar, a
    constant index missing the isothermal compliance)."""
    f = np.geomspace(0.1, 5.0, 30)
    line = _line(model, length_m)
    qs = dataclasses.replace(gas, losses="quasi-steady")
    for bar in (1.0, 3.0, 5.0):
        tube = E.TubeAir.from_params(line, gas, model.cylinder, bar * 1e5)
        exact = np.asarray(E.blocked_input_admittance(2j * math.pi * f, tube))
        err = {}
        for name, g in (("fd", gas), ("qs", qs)):
            packed = L.pack_line(line, g, model.cylinder, SUBSTEP_S)
            err[name] = np.max(np.abs(LR.line_input_admittance(packed, model.cylinder, 0.0, bar * 1e5, f) / exact - 1.0))
        assert err["fd"] <= 0.12, (bar, err)
        assert err["fd"] < err["qs"], (bar, err)


def test_each_node_conserves_mass_exactly(model, gas) -> None:
    """The node states are masses (``sigma_j = r T m_j / (A dx)``): heat exchange and the capacitance correction
    move none, so d/dt of their sum is the valve's flow less the chamber's, to rounding, in any state (here a
    random one)."""
    line = _line(model, 5.0)
    packed = L.pack_line(line, gas, model.cylinder, SUBSTEP_S)
    n = int(packed[L.L_SEGMENTS])
    rng = np.random.default_rng(7)
    x = L.line_initial_state(packed, 3e5)
    x[:n] += rng.normal(0.0, 2e4, n)
    x[n:4 * n] = rng.normal(0.0, 2e-4, 3 * n)
    x[4 * n:] += rng.normal(0.0, 2e4, n)
    out = np.zeros(x.size)
    q_valve = 3e-4
    _p0, q_chamber = L.line_rhs(packed, x, 0, q_valve, 2.9e5, out)
    rt = model.cylinder.gas_constant_J_per_kgK * model.cylinder.temperature_K
    cell = np.full(n, line.area_m2 * packed[L.L_DX])
    cell[0] *= 0.5  # node 0 is a half cell (the other half of the last one is the chamber's)
    dm = np.sum(cell * out[:n] / rt)
    assert dm == pytest.approx(q_valve - q_chamber, rel=1e-12, abs=1e-18)


def test_the_loss_weights_are_dissipative(model, gas) -> None:
    """Each wall-friction term ``g_k s / (s + lambda_k)`` is positive real when ``g_k >= 0``, and the inertance
    increment is >= 0: the weights at 0.9 bar to 10 bar, for the fitted bore and for narrower and wider ones."""
    for d in (2.5e-3, 4e-3, 8e-3):
        packed = L.pack_line(L.LineParams(5.0, d, 1), gas, model.cylinder, None)
        for p in np.geomspace(0.9e5, 1e6, 12):
            assert min(L.loss_weights(packed, float(p))) > 0.0


def test_a_hose_too_narrow_for_the_substep_is_refused(model, gas, tmp_path) -> None:
    """A link's loss states relax at up to 1020 1/s in a 4 mm hose at 0.9 bar, 16x that in a 1 mm one (the fit's
    rates scaled to the bore): |lambda| h = 8.1 at the 0.5 ms substep.  A run
    with such a hose is refused with one line (exit 2); with the file's length 0 the file itself loads (no hose,
    no loss states)."""
    import shutil
    import subprocess
    import sys

    with pytest.raises(ValueError, match="wider hose"):
        L.pack_line(L.LineParams(5.0, 1e-3), gas, model.cylinder, SUBSTEP_S)
    assert L.loss_rate_problem(model.lines.p, gas, model.cylinder, SUBSTEP_S) is None
    d = tmp_path / "params"
    shutil.copytree(params_dir(), d)
    text = (d / "lines.yaml").read_text()
    (d / "lines.yaml").write_text(text.replace("inner_diameter_m: 4.0e-3          # 6 x 4 mm", "inner_diameter_m: 1.0e-3  #", 1))
    r = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "stiff", "0.1", "--hose", "5", "--no-bag",
                        "--params-dir", str(d)], capture_output=True, text=True)
    assert r.returncode == 2
    lines_ = r.stderr.strip().splitlines()
    assert len(lines_) == 1 and "argument --hose" in lines_[0] and "wider hose" in lines_[0], r.stderr
    text = (d / "lines.yaml").read_text()
    (d / "lines.yaml").write_text(text.replace("length_m: 0.0                     # no hose (MRI: 5.0)",
                                               "length_m: 5.0", 1))
    r = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "stiff", "0.1", "--no-bag", "--params-dir", str(d)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "lines.yaml: lines.p.inner_diameter_m" in r.stderr, r.stderr


def test_no_hose_no_check_of_its_rates(tmp_path) -> None:
    """Without a hose there are no loss states: a coarse substep (2 per period, 1 ms) still loads."""
    import shutil

    from pneu_sim.config.loader import load_model

    d = tmp_path / "params"
    shutil.copytree(params_dir(), d)
    text = (d / "control.yaml").read_text()
    assert "substeps: 4 " in text
    (d / "control.yaml").write_text(text.replace("substeps: 4 ", "substeps: 2 ", 1))
    assert load_model(d).substeps == 2
