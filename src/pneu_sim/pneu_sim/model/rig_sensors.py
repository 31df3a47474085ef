"""What the real rig's sensors give the controller, sample by sample.

The paper's rig reads each cylinder's position with a low-friction LVDT and
each end effector's force with a force sensor, through a dSPACE DS1104 board
at 500 Hz.  The simulator today hands the controller the model's exact
position, velocity and force.  :class:`RigSensors` turns those into
readings:

* position: LVDT + signal conditioner, Gaussian noise (std
  ``position_noise_m``), then an ADC of ``position_adc_bits`` over
  ``position_center_m +- position_full_scale_m`` (round to the nearest code,
  clipped to the range; 16 bits over 100 mm: 1.53 um steps);
* velocity: no tachometer, so the backward difference of the measured
  position at the sample period ``T``, low-passed by a first-order filter
  with cut-off ``velocity_cutoff_Hz`` (exact discretization of
  ``1 / (1 + s / omega_c)``)::

      d[k] = (y[k] - y[k-1]) / T,    v[k] = a v[k-1] + (1 - a) d[k],    a = exp(-omega_c T)

  transfer function ``H(z) = (1 - a)(1 - z^-1) / (T (1 - a z^-1))``
  (:meth:`RigSensors.velocity_response`); the first sample reads 0.  Against
  the true velocity it behaves like a continuous first-order low-pass at
  ``omega_c`` (the filter's half-sample lead cancels the difference's
  half-sample lag): at 50 Hz cut-off, gain 0.98 and lag 11.7 deg at 10 Hz;
* force: strain-gauge load cell, an offset (zero drift since taring) plus
  Gaussian noise, then an ADC of ``force_adc_bits`` over
  ``+- force_full_scale_N``.

Randomness comes from ``numpy.random.default_rng(seed)``: a run is
reproducible from its seed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneu_sim.model.params import InvalidField, finite, non_negative, positive


@dataclass(frozen=True)
class SensorParams:
    """Position, velocity and force measurement chain of one side of the rig.

    Attributes
    ----------
    position_center_m : float
        Position read as the ADC's mid code, m.
    position_full_scale_m : float
        Half-range of the position channel (LVDT range onto the ADC's +-10 V), m.
    position_adc_bits : int
        Resolution of the position ADC, bits (0: no quantization).
    position_noise_m : float
        Standard deviation of the position noise, m.
    velocity_cutoff_Hz : float
        Cut-off of the first-order low-pass on the differentiated position, Hz.
    force_full_scale_N : float
        Half-range of the force channel, N.
    force_adc_bits : int
        Resolution of the force ADC, bits (0: no quantization).
    force_noise_N : float
        Standard deviation of the force noise, N.
    force_offset_N : float
        Constant offset of the force reading, N.
    """

    position_center_m: float
    position_full_scale_m: float
    position_adc_bits: int
    position_noise_m: float
    velocity_cutoff_Hz: float
    force_full_scale_N: float
    force_adc_bits: int
    force_noise_N: float
    force_offset_N: float

    def __post_init__(self) -> None:
        finite(self, "position_center_m", "force_offset_N")
        positive(self, "position_full_scale_m", "velocity_cutoff_Hz", "force_full_scale_N")
        non_negative(self, "position_noise_m", "force_noise_N")
        for name in ("position_adc_bits", "force_adc_bits"):
            bits = getattr(self, name)
            if isinstance(bits, bool) or not isinstance(bits, int) or not 0 <= bits <= 32:
                raise InvalidField(name, f"must be an integer in [0, 32], got {bits!r}")

    @property
    def position_step_m(self) -> float:
        """Quantization step of the position channel (0 without ADC), m."""
        return _step(self.position_full_scale_m, self.position_adc_bits)

    @property
    def force_step_N(self) -> float:
        """Quantization step of the force channel (0 without ADC), N."""
        return _step(self.force_full_scale_N, self.force_adc_bits)


def _step(full_scale: float, bits: int) -> float:
    return 2.0 * full_scale / (1 << bits) if bits > 0 else 0.0


def quantize(value: float, center: float, full_scale: float, bits: int) -> float:
    """Reading of an ADC of ``bits`` over ``center +- full_scale`` (nearest code, clipped)."""
    if bits == 0:
        return value
    step = _step(full_scale, bits)
    half = 1 << (bits - 1)
    code = min(max(round((value - center) / step), -half), half - 1)
    return center + code * step


@dataclass(frozen=True)
class Reading:
    """One sample of the sensors.

    Attributes
    ----------
    position_m, velocity_m_per_s, force_N : float
        Measured position (m), estimated velocity (m/s) and measured force (N).
    """

    position_m: float
    velocity_m_per_s: float
    force_N: float


class RigSensors:
    """Sensor chain of one cylinder, sampled at a fixed period.

    Parameters
    ----------
    params : SensorParams
    sample_period_s : float
        T, the controller's period (2 ms at 500 Hz), s.
    seed : int
        Seed of ``numpy.random.default_rng``.
    """

    def __init__(self, params: SensorParams, sample_period_s: float, seed: int | np.random.SeedSequence) -> None:
        if not (math.isfinite(sample_period_s) and sample_period_s > 0.0):
            raise ValueError(f"sample_period_s must be > 0, got {sample_period_s!r}")
        self.params = params
        self.sample_period_s = sample_period_s
        self._a = math.exp(-2.0 * math.pi * params.velocity_cutoff_Hz * sample_period_s)
        self._rng = np.random.default_rng(seed)
        self._last_position: float | None = None
        self._velocity = 0.0

    def measure(self, position_m: float, force_N: float) -> Reading:
        """Readings at one sample from the true position (m) and force (N)."""
        p = self.params
        y = position_m
        if p.position_noise_m > 0.0:
            y += p.position_noise_m * self._rng.standard_normal()
        y = quantize(y, p.position_center_m, p.position_full_scale_m, p.position_adc_bits)
        f = force_N + p.force_offset_N
        if p.force_noise_N > 0.0:
            f += p.force_noise_N * self._rng.standard_normal()
        f = quantize(f, 0.0, p.force_full_scale_N, p.force_adc_bits)
        if self._last_position is not None:
            d = (y - self._last_position) / self.sample_period_s
            self._velocity = self._a * self._velocity + (1.0 - self._a) * d
        self._last_position = y
        return Reading(y, self._velocity, f)

    @property
    def velocity_noise_m_per_s(self) -> float:
        """:func:`velocity_noise_m_per_s` of these sensors, m/s RMS."""
        return velocity_noise_m_per_s(self.params, self.sample_period_s)

    def velocity_response(self, frequency_Hz: float) -> complex:
        """H(e^{j w T}) of the velocity estimate: reading / true position, (m/s)/m.

        The ideal differentiator is ``j w``; ``H / (j w)`` gives the filter's
        gain and phase (including the half-sample lag of the backward
        difference).
        """
        a, t = self._a, self.sample_period_s
        z1 = np.exp(-1j * 2.0 * math.pi * frequency_Hz * t)
        return complex((1.0 - a) * (1.0 - z1) / (t * (1.0 - a * z1)))


def velocity_noise_m_per_s(params: SensorParams, sample_period_s: float) -> float:
    """RMS noise of the velocity estimate at rest, m/s: the position reading's noise (Gaussian and
    quantization, ``sqrt(sigma^2 + q^2 / 12)``, white) through the filtered difference ``H(z)``.

    Its impulse response is ``h_0 = (1 - a) / T``, ``h_k = -(1 - a)^2 a^(k - 1) / T``, so
    ``sum h_k^2 = 2 (1 - a)^2 / (T^2 (1 + a))`` (with the rig's values: 0.68 mm/s).
    """
    if not (math.isfinite(sample_period_s) and sample_period_s > 0.0):
        raise ValueError(f"sample_period_s must be > 0, got {sample_period_s!r}")
    q = 2.0 * params.position_full_scale_m / 2 ** params.position_adc_bits if params.position_adc_bits > 0 else 0.0
    sigma = math.sqrt(params.position_noise_m ** 2 + q ** 2 / 12.0)
    a = math.exp(-2.0 * math.pi * params.velocity_cutoff_Hz * sample_period_s)
    return sigma * (1.0 - a) / sample_period_s * math.sqrt(2.0 / (1.0 + a))
