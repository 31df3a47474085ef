"""Rig sensors: ADC quantization, noise, offset, and the velocity of a differentiated LVDT."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pneu_sim.model.params import InvalidField, load, params_dir
from pneu_sim.model.rig_sensors import RigSensors, SensorParams, quantize

PERIOD_S = 1.0 / 500.0    # the controller's 500 Hz
SAMPLES = 20000           # sample std known to 1 / sqrt(2 N) = 0.5 %


@pytest.fixture(scope="module")
def rig() -> SensorParams:
    return load(SensorParams, params_dir() / "rig.yaml", "sensors")


def _ideal(p: SensorParams) -> SensorParams:
    """No noise, no offset, no quantization: only the velocity filter remains."""
    return dataclasses.replace(p, position_adc_bits=0, position_noise_m=0.0, force_adc_bits=0,
                               force_noise_N=0.0, force_offset_N=0.0)


def test_quantization_step(rig) -> None:
    quiet = dataclasses.replace(rig, position_noise_m=0.0, force_noise_N=0.0, force_offset_N=0.0)
    step = 2.0 * rig.position_full_scale_m / 2 ** rig.position_adc_bits
    assert quiet.position_step_m == step == pytest.approx(1.52587890625e-6)   # 0.1 m / 65536
    sensors = RigSensors(quiet, PERIOD_S, seed=1)
    y = np.linspace(0.0301, 0.0301 + 200.0 * step, 4001)
    readings = np.array([sensors.measure(v, 0.0).position_m for v in y])
    assert np.max(np.abs(readings - y)) <= 0.5 * step * (1.0 + 1e-9)
    jumps = np.diff(readings)
    np.testing.assert_allclose(jumps[jumps > 0.0], step, rtol=1e-9)
    codes = (readings - rig.position_center_m) / step
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-6)
    # the ADC clips at its range
    assert quantize(1.0, rig.position_center_m, rig.position_full_scale_m, 16) == pytest.approx(
        rig.position_center_m + rig.position_full_scale_m - step)
    assert quantize(-1.0, rig.position_center_m, rig.position_full_scale_m, 16) == pytest.approx(
        rig.position_center_m - rig.position_full_scale_m)
    assert quiet.force_step_N == pytest.approx(100.0 / 65536)


def test_noise_standard_deviation_and_offset(rig) -> None:
    sensors = RigSensors(rig, PERIOD_S, seed=7)
    y_true, f_true = 0.0412345, 3.21
    r = [sensors.measure(y_true, f_true) for _ in range(SAMPLES)]
    y = np.array([x.position_m for x in r])
    f = np.array([x.force_N for x in r])
    # noise, then the ADC: the reading's spread is the noise plus the quantization's step^2 / 12
    expected_y = math.hypot(rig.position_noise_m, rig.position_step_m / math.sqrt(12.0))
    np.testing.assert_allclose(y.std(), expected_y, rtol=0.03)
    assert abs(y.mean() - y_true) <= 4.0 * expected_y / math.sqrt(SAMPLES)
    expected_f = math.hypot(rig.force_noise_N, rig.force_step_N / math.sqrt(12.0))
    np.testing.assert_allclose(f.std(), expected_f, rtol=0.03)
    np.testing.assert_allclose(f.mean() - f_true, rig.force_offset_N, atol=4.0 * expected_f / math.sqrt(SAMPLES))


def test_velocity_noise_of_the_filtered_difference(rig) -> None:
    """std(v) = sigma (1 - a) sqrt(2 / (1 + a)) / T for white position noise sigma."""
    noisy = dataclasses.replace(rig, position_adc_bits=0)
    sensors = RigSensors(noisy, PERIOD_S, seed=11)
    v = np.array([sensors.measure(0.05, 0.0).velocity_m_per_s for _ in range(SAMPLES)])[100:]
    a = math.exp(-2.0 * math.pi * rig.velocity_cutoff_Hz * PERIOD_S)
    expected = rig.position_noise_m * (1.0 - a) * math.sqrt(2.0 / (1.0 + a)) / PERIOD_S
    np.testing.assert_allclose(v.std(), expected, rtol=0.05)   # 0.68 mm/s with the rig's values


def test_velocity_noise_with_quantization_is_what_tdpa_takes(rig) -> None:
    """``velocity_noise_m_per_s`` (tdpa's v_min comes from it) against the sensors themselves, noise and
    16-bit quantization on: the position read at rest, 20000 samples (std known to 0.5 %), within 5 %
    (the quantization error taken as white, q^2 / 12: its noise is 1.6 codes rms)."""
    from pneu_sim.model.rig_sensors import velocity_noise_m_per_s

    sensors = RigSensors(rig, PERIOD_S, seed=12)
    v = np.array([sensors.measure(0.05 + 1e-7 * math.sin(i), 0.0).velocity_m_per_s for i in range(SAMPLES)])[100:]
    np.testing.assert_allclose(v.std(), velocity_noise_m_per_s(rig, PERIOD_S), rtol=0.05)
    assert sensors.velocity_noise_m_per_s == velocity_noise_m_per_s(rig, PERIOD_S)
    assert velocity_noise_m_per_s(_ideal(rig), PERIOD_S) == 0.0
    with pytest.raises(ValueError, match="sample_period_s"):
        velocity_noise_m_per_s(rig, 0.0)


def test_seeded_and_reproducible(rig) -> None:
    def run(seed: int) -> list[float]:
        s = RigSensors(rig, PERIOD_S, seed=seed)
        return [s.measure(0.05, 1.0).force_N for _ in range(50)]
    assert run(3) == run(3)
    assert run(3) != run(4)


def test_filtered_velocity_of_a_ramp_converges_to_its_slope(rig) -> None:
    slope = 0.02   # m/s
    ideal = RigSensors(_ideal(rig), PERIOD_S, seed=0)
    n = 200        # 0.4 s: 125 filter time constants
    v = [ideal.measure(0.01 + slope * k * PERIOD_S, 0.0).velocity_m_per_s for k in range(n)]
    assert v[0] == 0.0
    np.testing.assert_allclose(v[-1], slope, rtol=1e-9)
    tau = 1.0 / (2.0 * math.pi * rig.velocity_cutoff_Hz)
    k = int(round(5.0 * tau / PERIOD_S)) + 1                       # first-order approach
    assert abs(v[k] - slope) <= 0.01 * slope
    # with the real ADC and noise the estimate is unbiased
    real = RigSensors(rig, PERIOD_S, seed=5)
    v = np.array([real.measure(0.01 + slope * k * PERIOD_S, 0.0).velocity_m_per_s for k in range(2000)])
    np.testing.assert_allclose(v[100:].mean(), slope, rtol=0.01)


@pytest.mark.parametrize("frequency_Hz", [2.0, 10.0, 40.0])
def test_filtered_velocity_of_a_sine(rig, frequency_Hz: float) -> None:
    """Steady state of y = A sin(w t): the reading is A |H| sin(w t + arg H), H of the discrete filter."""
    amplitude = 0.01
    ideal = RigSensors(_ideal(rig), PERIOD_S, seed=0)
    w = 2.0 * math.pi * frequency_Hz
    n = int(round(2.0 / PERIOD_S))
    t = np.arange(n) * PERIOD_S
    v = np.array([ideal.measure(0.05 + amplitude * math.sin(w * tk), 0.0).velocity_m_per_s for tk in t])
    last = t >= 1.0   # 1 s of transient = 314 filter time constants
    basis = np.column_stack([np.sin(w * t[last]), np.cos(w * t[last])])
    (s, c), *_ = np.linalg.lstsq(basis, v[last], rcond=None)
    measured = complex(s, c)   # v = s sin(w t) + c cos(w t) = Im((s + j c) e^{j w t})
    h = ideal.velocity_response(frequency_Hz)
    np.testing.assert_allclose(abs(measured), amplitude * abs(h), rtol=1e-6)
    np.testing.assert_allclose(math.atan2(c, s), math.atan2(h.imag, h.real), atol=1e-6)
    # against the ideal derivative j w: close to a continuous first-order low-pass at fc (the
    # filter's own half-sample lead cancels the backward difference's half-sample lag)
    ratio = h / (1j * w)
    fc = rig.velocity_cutoff_Hz
    np.testing.assert_allclose(abs(ratio), 1.0 / math.hypot(1.0, frequency_Hz / fc), rtol=1e-3)
    np.testing.assert_allclose(-math.degrees(np.angle(ratio)), math.degrees(math.atan(frequency_Hz / fc)),
                               atol=2.0)   # 2.37 / 2.29, 11.68 / 11.31, 40.16 / 38.66 deg at 2, 10, 40 Hz


def test_invalid_parameters_are_refused(rig) -> None:
    with pytest.raises(InvalidField, match="position_adc_bits"):
        dataclasses.replace(rig, position_adc_bits=40)
    with pytest.raises(InvalidField, match="velocity_cutoff_Hz"):
        dataclasses.replace(rig, velocity_cutoff_Hz=0.0)
    with pytest.raises(ValueError, match="sample_period_s"):
        RigSensors(rig, 0.0, seed=0)
