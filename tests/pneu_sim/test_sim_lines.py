"""Pneumatic transmission lines, quasi-steady losses: travel time, blocked resonance, step response, length 0.

These check the segmented ladder's discretization against solutions of the same quasi-steady line
(``losses: quasi-steady``); the frequency-dependent losses of ``params/lines.yaml`` are checked against the
exact laminar line in ``test_sim_line_losses.py``.

References: the analytic ``L / c`` and quarter-wave ``c / (4 L)`` (with the
laminar-friction and end-volume shifts of :func:`line_reference.blocked_resonance_Hz`)
and an independent method-of-characteristics solution of the same
distributed line (:func:`line_reference.characteristics_reference`).  The lumped
model is integrated exactly as the kernel would: RK4, 0.5 ms substeps,
segments from :func:`lines.auto_segments`.
"""
from __future__ import annotations

import dataclasses
import math

import line_reference as LR
import numpy as np
import pytest

from pneu_sim.model import kernel, lines
from pneu_sim.model.lines import LineGas, LineParams
from pneu_sim.model.params import load, params_dir
from pneu_sim.model.valve import ValveParams, physical_flow

SUBSTEP_S = 0.5e-3          # the kernel's: 2 ms period, 4 RK4 substeps
DIAMETER_M = 4.0e-3         # 6 x 4 mm polyurethane tube
MEAN_PRESSURE_PA = 3.0e5    # rig supply, absolute
SMALL_STEP_PA = 1.0e3       # small enough for laminar, linear waves (Re ~ 650)
MOC_REACHES = 400


@pytest.fixture(scope="module")
def gas() -> LineGas:
    return dataclasses.replace(lines.load_lines(params_dir() / "lines.yaml").gas, losses="quasi-steady")


def _crossing_time(t: np.ndarray, p: np.ndarray, level: float) -> float:
    """First time ``p`` reaches ``level`` (linear interpolation)."""
    i = int(np.argmax(p >= level))
    assert i > 0, "level never reached"
    return float(t[i - 1] + (level - p[i - 1]) * (t[i] - t[i - 1]) / (p[i] - p[i - 1]))


def _ringing_Hz(t: np.ndarray, p: np.ndarray, mean: float, smoothing_s: float, half_periods: int = 4) -> float:
    """Frequency from the first ``half_periods`` crossings of ``mean``.

    The signal is first smoothed by a centred moving average over
    ``smoothing_s`` (half a travel time: it removes the ringing of the lumped
    fronts around each crossing and keeps 97 % of the fundamental, unshifted).
    """
    width = max(1, int(round(smoothing_s / (t[1] - t[0]))))
    kernel_ = np.ones(width) / width
    y = np.convolve(p - mean, kernel_, mode="valid")
    ts = t[(width - 1) // 2:(width - 1) // 2 + len(y)] + 0.5 * (width - 1 - 2 * ((width - 1) // 2)) * (t[1] - t[0])
    idx = np.nonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)[0]
    tc = ts[idx] - y[idx] * (ts[idx + 1] - ts[idx]) / (y[idx + 1] - y[idx])
    assert len(tc) > half_periods, "no ringing"
    return half_periods / 2.0 / (tc[half_periods] - tc[0])


def test_parameter_file_keeps_todays_model(model, gas) -> None:
    """params/lines.yaml has length 0 on both chambers: no states, no added volume."""
    both = lines.load_lines(params_dir() / "lines.yaml")
    for line in (both.p, both.n):
        assert line.length_m == 0.0
        packed = lines.pack_line(line, gas, model.cylinder, SUBSTEP_S)
        assert lines.line_state_size(packed) == 0
        assert packed[lines.L_ADDED_VOLUME] == 0.0


def test_length_zero_is_exactly_no_line(model, gas) -> None:
    cyl = model.cylinder
    packed = lines.pack_line(LineParams(0.0, DIAMETER_M), gas, cyl, SUBSTEP_S)
    x = np.array([1.234e5, 7.0e-4])
    out = np.full(2, -99.0)
    p_port, q_chamber = lines.line_rhs(packed, x, 0, 3.21e-4, 2.5e5, out)
    assert (p_port, q_chamber) == (2.5e5, 3.21e-4)      # inputs unchanged
    np.testing.assert_array_equal(out, [-99.0, -99.0])  # nothing written

    # A valve filling a chamber through a 0 m line is bit for bit the chamber alone.
    valve = load(ValveParams, params_dir() / "valve.yaml", "valve")
    ps, pe, temp = cyl.supply_pressure_Pa, cyl.exhaust_pressure_Pa, cyl.temperature_K
    flow = lambda t, p: physical_flow(valve.rated_input_V, p, valve, ps, pe, temp)  # noqa: E731
    volume = cyl.dead_volume_m3 + cyl.piston_area_m2 * cyl.stroke_m / 2.0
    run = LR.simulate_line(packed, cyl, volume, pe, 0.05, SUBSTEP_S, inlet_flow=flow)
    p = pe
    alone = [p]
    f = lambda pp: cyl.krT * flow(0.0, pp) / volume  # noqa: E731
    for _ in range(len(run.time_s) - 1):
        k1 = f(p)
        k2 = f(p + 0.5 * SUBSTEP_S * k1)
        k3 = f(p + 0.5 * SUBSTEP_S * k2)
        k4 = f(p + SUBSTEP_S * k3)
        p = p + SUBSTEP_S / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        alone.append(p)
    np.testing.assert_array_equal(run.chamber_pressure_Pa, alone)
    np.testing.assert_array_equal(run.port_pressure_Pa, run.chamber_pressure_Pa)


@pytest.mark.parametrize("length_m", [1.0, 5.0, 10.0])
def test_segment_rule_is_the_largest_stable(model, gas, length_m: float) -> None:
    cyl = model.cylinder
    line = LineParams(length_m, DIAMETER_M)
    n = lines.auto_segments(line, gas, cyl, SUBSTEP_S)
    c = lines.wave_speed_m_per_s(gas, cyl)
    assert 1 <= n <= length_m / (c * SUBSTEP_S)
    assert lines.spectral_radius_per_s(line, gas, cyl, n) * SUBSTEP_S <= lines.RK4_SPECTRAL_MARGIN
    worse = n + 1
    assert (worse > length_m / (c * SUBSTEP_S)
            or lines.spectral_radius_per_s(line, gas, cyl, worse) * SUBSTEP_S > lines.RK4_SPECTRAL_MARGIN)
    with pytest.raises(ValueError, match="unstable"):
        lines.pack_line(LineParams(length_m, DIAMETER_M, 2 * n + 4), gas, cyl, SUBSTEP_S)


def test_short_hose_becomes_added_volume(model, gas) -> None:
    """A hose shorter than c h cannot be resolved at 0.5 ms: its volume joins the chamber."""
    cyl = model.cylinder
    line = LineParams(0.1, DIAMETER_M)
    packed = lines.pack_line(line, gas, cyl, SUBSTEP_S)
    assert lines.line_state_size(packed) == 0
    expected = line.volume_m3 * cyl.polytropic_index / gas.polytropic_index
    assert packed[lines.L_ADDED_VOLUME] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("length_m", [1.0, 5.0, 10.0])
def test_travel_time(model, gas, length_m: float) -> None:
    """A small pressure step at the valve port reaches the blocked far end after L / c (5 %).

    The arrival is the half-rise of the far-end pressure to its first plateau
    (taken at 2 L / c, before the reflection comes back).  A lumped end node
    fills with ``tau = Z_c C_end`` (:func:`line_reference.end_volume_lag_s`), which
    delays the half-rise by ``tau ln 2``; removing it leaves the propagation
    time of the line.  The half-rise itself is compared with the exact
    distributed solution: within one substep.
    """
    cyl = model.cylinder
    line = LineParams(length_m, DIAMETER_M)
    packed = lines.pack_line(line, gas, cyl, SUBSTEP_S, turbulent=False)
    t_wave = LR.travel_time_s(line, gas, cyl)
    source = lambda t: MEAN_PRESSURE_PA + SMALL_STEP_PA  # noqa: E731
    run = LR.simulate_line(packed, cyl, 0.0, MEAN_PRESSURE_PA, 3.0 * t_wave, SUBSTEP_S, inlet_pressure=source)
    moc = LR.characteristics_reference(line, gas, cyl, 0.0, MEAN_PRESSURE_PA, 3.0 * t_wave, MOC_REACHES,
                                          inlet_pressure=source, turbulent=False)

    def half_rise(r: LR.LineRun) -> float:
        plateau = np.interp(2.0 * t_wave, r.time_s, r.chamber_pressure_Pa)
        return _crossing_time(r.time_s, r.chamber_pressure_Pa, 0.5 * (MEAN_PRESSURE_PA + plateau))

    lag = LR.end_volume_lag_s(line, gas, cyl, packed[lines.L_ADDED_VOLUME]) * math.log(2.0)
    t_lumped = half_rise(run)
    t_exact = half_rise(moc)
    np.testing.assert_allclose(t_lumped - lag, t_wave, rtol=0.05)   # measured: -2.3 %, +0.7 %, +0.7 %
    np.testing.assert_allclose(t_exact, t_wave, rtol=0.005)         # MOC: sharp front, blocked end
    assert abs(t_lumped - t_exact) <= SUBSTEP_S                     # measured: 0.14, 0.28, 0.38 ms


@pytest.mark.parametrize("mean_pressure_Pa", [1.0e5, 3.0e5])
@pytest.mark.parametrize("length_m", [1.0, 5.0, 10.0])
def test_blocked_resonance(model, gas, length_m: float, mean_pressure_Pa: float) -> None:
    """A blocked hose rings at its quarter wave c / (4 L), lowered by laminar friction (10 %)."""
    cyl = model.cylinder
    line = LineParams(length_m, DIAMETER_M)
    packed = lines.pack_line(line, gas, cyl, SUBSTEP_S, turbulent=False)
    quarter = lines.wave_speed_m_per_s(gas, cyl) / (4.0 * length_m)
    assert LR.blocked_resonance_Hz(line, gas, cyl) == pytest.approx(quarter, rel=1e-12)
    expected = LR.blocked_resonance_Hz(line, gas, cyl, mean_pressure_Pa)
    assert 0.95 * quarter < expected < quarter   # friction shift: -0.0 % (1 m, 3 bar) .. -4.1 % (10 m, 1 bar)

    t_wave = LR.travel_time_s(line, gas, cyl)
    source = lambda t: mean_pressure_Pa + SMALL_STEP_PA  # noqa: E731
    run = LR.simulate_line(packed, cyl, 0.0, mean_pressure_Pa, 16.0 * t_wave, SUBSTEP_S, inlet_pressure=source)
    ringing = _ringing_Hz(run.time_s, run.chamber_pressure_Pa, mean_pressure_Pa + SMALL_STEP_PA, 0.5 * t_wave)
    np.testing.assert_allclose(ringing, expected, rtol=0.10)   # measured: -1.5 % .. +1.8 %

    # The lumped model's first pole against the distributed line's (laminar, at rest).
    poles = LR.linearized_line_poles(packed, cyl, 0.0, mean_pressure_Pa)
    first = poles[poles.imag > 0.0][0]
    np.testing.assert_allclose(first.imag / (2.0 * math.pi), expected, rtol=0.02)   # measured: <= 0.41 %
    alpha = LR.laminar_damping_per_s(line, gas, cyl, mean_pressure_Pa)
    np.testing.assert_allclose(-first.real, alpha / 2.0, rtol=0.02)


def test_end_volume_lowers_the_resonance(model, gas) -> None:
    """theta tan(theta) = A L k r T / (c^2 V): the chamber's dead volume detunes a short hose."""
    cyl = model.cylinder
    line = LineParams(1.0, DIAMETER_M)
    c = lines.wave_speed_m_per_s(gas, cyl)
    f = LR.blocked_resonance_Hz(line, gas, cyl, None, cyl.dead_volume_m3)
    theta = 2.0 * math.pi * f * line.length_m / c
    np.testing.assert_allclose(theta * math.tan(theta), line.volume_m3 * cyl.krT / (c * c * cyl.dead_volume_m3),
                               rtol=1e-9)
    assert f < 0.95 * c / (4.0 * line.length_m)   # 78.5 Hz instead of 85.8 Hz


def test_step_response_through_5m_line(model, gas) -> None:
    """Valve opened fully onto a mid-stroke chamber through 5 m of hose, piston held.

    Detailed reference: method of characteristics (400 reaches), same valve,
    same friction (laminar + Blasius).  The kernel's lumped line (29
    segments, RK4 0.5 ms) stays within 0.3 % of the supply span of it (port
    pressure, what the valve sees: 0.5 %); four times the segments at a
    quarter of the substep within 0.1 %.  The simple
    model (no line dynamics, hose volume added to the chamber) departs by
    3.3 % of the span during the first travel time (the chamber rises before
    the wave can have arrived; the valve sees the chamber, not its port) and
    agrees within 0.6 % after ten travel times.
    """
    cyl = model.cylinder
    valve = load(ValveParams, params_dir() / "valve.yaml", "valve")
    ps, pe, temp = cyl.supply_pressure_Pa, cyl.exhaust_pressure_Pa, cyl.temperature_K
    flow = lambda t, p: physical_flow(valve.rated_input_V, p, valve, ps, pe, temp)  # noqa: E731
    volume = cyl.dead_volume_m3 + cyl.piston_area_m2 * cyl.stroke_m / 2.0
    line = LineParams(5.0, DIAMETER_M)
    duration = 0.6
    span = ps - pe
    t_wave = LR.travel_time_s(line, gas, cyl)

    packed = lines.pack_line(line, gas, cyl, SUBSTEP_S)
    n = lines.line_state_size(packed) // 2
    simple = lines.pack_line(line, gas, cyl, SUBSTEP_S, segments=0)
    fine = lines.pack_line(line, gas, cyl, SUBSTEP_S / 4.0, segments=4 * n)
    runs = {
        "kernel": LR.simulate_line(packed, cyl, volume, pe, duration, SUBSTEP_S, inlet_flow=flow),
        "fine": LR.simulate_line(fine, cyl, volume, pe, duration, SUBSTEP_S / 4.0, inlet_flow=flow),
        "simple": LR.simulate_line(simple, cyl, volume, pe, duration, SUBSTEP_S, inlet_flow=flow),
    }
    ref = LR.characteristics_reference(line, gas, cyl, volume, pe, duration, MOC_REACHES, inlet_flow=flow)
    t = runs["kernel"].time_s
    p_ref = np.interp(t, ref.time_s, ref.chamber_pressure_Pa)
    port_ref = np.interp(t, ref.time_s, ref.port_pressure_Pa)
    dev = {k: np.abs(np.interp(t, r.time_s, r.chamber_pressure_Pa) - p_ref) / span for k, r in runs.items()}

    assert n == 29
    assert p_ref[-1] > pe + 0.9 * span               # nearly full after 0.6 s
    assert dev["kernel"].max() <= 0.01               # measured 0.29 % (at the front, t = L/c)
    assert dev["fine"].max() <= 0.005                # measured 0.10 %
    assert dev["fine"].max() < dev["kernel"].max()   # convergence with the segments
    early = t <= 1.2 * t_wave
    assert dev["simple"][early].max() >= 0.02        # measured 3.3 %: no delay in the simple model
    assert dev["simple"][t >= 10.0 * t_wave].max() <= 0.01   # measured 0.55 %
    before = t < 0.9 * t_wave                        # nothing can reach the chamber yet
    assert np.all(np.abs(runs["kernel"].chamber_pressure_Pa[before] - pe) <= 0.005 * span)
    settled = t >= 2.0 * SUBSTEP_S                   # the MOC's port jumps to p + Z_c q at t = 0
    port_dev = np.abs(runs["kernel"].port_pressure_Pa - port_ref) / span
    assert port_dev[settled].max() <= 0.01           # measured 0.53 %: the valve sees the right pressure
    port_dev = np.abs(runs["simple"].port_pressure_Pa - port_ref) / span
    assert port_dev[early].max() >= 0.03             # the valve of the simple model sees 4 % less


@pytest.mark.skipif(not kernel.JIT, reason="numba not active")
def test_compiled_rhs_matches_python(model, gas) -> None:
    packed = lines.pack_line(LineParams(5.0, DIAMETER_M), gas, model.cylinder, SUBSTEP_S)
    n = lines.line_state_size(packed) // 2
    rng = np.random.default_rng(3)
    x = np.concatenate([[9.9], 2.0e5 + 1.0e5 * rng.random(n), 1.0e-3 * rng.standard_normal(n)])
    out_c = np.zeros_like(x)
    out_p = np.zeros_like(x)
    r_c = lines.line_rhs(packed, x, 1, 2.0e-4, 2.2e5, out_c)
    r_p = lines.line_rhs.py_func(packed, x, 1, 2.0e-4, 2.2e5, out_p)
    np.testing.assert_allclose(out_c, out_p, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(r_c, r_p, rtol=1e-15)
    assert out_c[0] == 0.0   # the offset is honoured


@pytest.mark.parametrize("input_V", [-10.0, 0.0, 10.0])
@pytest.mark.parametrize("length_m", [1.0, 5.0])
def test_kernel_valve_through_a_line_is_stable(model, gas, length_m: float, input_V: float) -> None:
    """The simulator's Eq. (4) valve feeding its port node at the 0.5 ms substep settles where q(u, P) = 0.

    The port node (half a cell, ~1.1e-6 m^3) is no stiffer for the valve's
    pressure sensitivity than today's chamber at y = 0 (V_0 = 1e-6 m^3).
    """
    from scipy.optimize import brentq

    cyl = model.cylinder
    poly = model.valve.packed()
    packed = lines.pack_line(LineParams(length_m, DIAMETER_M), gas, cyl, SUBSTEP_S)
    flow = lambda t, p: kernel.poly_flow(poly, input_V, p)  # noqa: E731
    run = LR.simulate_line(packed, cyl, cyl.dead_volume_m3, MEAN_PRESSURE_PA, 3.0, SUBSTEP_S, inlet_flow=flow)
    balance = brentq(lambda p: kernel.poly_flow(poly, input_V, p), 0.5e5, 6.0e5)
    span = cyl.supply_pressure_Pa - cyl.exhaust_pressure_Pa
    for p in (run.chamber_pressure_Pa, run.port_pressure_Pa):
        assert np.all(np.isfinite(p))
        assert p.min() >= min(balance, MEAN_PRESSURE_PA) - 0.01 * span
        assert p.max() <= max(balance, MEAN_PRESSURE_PA) + 0.01 * span
        assert abs(p[-1] - balance) <= 1e-3 * span


def test_port_pressure(model, gas) -> None:
    cyl = model.cylinder
    x = np.array([0.0, 2.5e5, 2.4e5, 1.0e-4, 2.0e-4])
    with_line = lines.pack_line(LineParams(1.0, DIAMETER_M, 2), gas, cyl, SUBSTEP_S)
    without = lines.pack_line(LineParams(0.0, DIAMETER_M), gas, cyl, SUBSTEP_S)
    assert lines.port_pressure(with_line, x, 1, 2.0e5) == 2.5e5
    assert lines.port_pressure(without, x, 1, 2.0e5) == 2.0e5
