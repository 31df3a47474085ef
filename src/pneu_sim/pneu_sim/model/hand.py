"""Operator's hand: impedance Z_h = K_h + B_h s + M_h s^2 (Eq. 17) on an intended motion.

The hand is a mass ``M_h`` held on the master's rod through the force sensor,
pulled by a spring ``K_h`` and damper ``B_h`` towards the position the
operator intends, ``y_h(t)``.  The force sensor reads

    f_h = K_h (y_h - y_m) + B_h (dy_h/dt - dy_m/dt) - M_h d^2y_m/dt^2,

with the acceleration from the dynamics of master and hand integrated
together (:mod:`pneu_sim.model.kernel`), not from differencing.

Intended motion: ``y_h(t) = y_0 + A (1 - cos(2 pi f t))`` for ``cycles``
periods, then ``y_0``: smooth sinusoidal pushes starting and ending at rest
(the paper applies "a sinusoidal operator force").  With the default
parameters the slave moves freely for about 1.5 s, reaches the obstacle at
y_c = 0.075 m, presses on it, is pulled back, and the operator then holds
still at y_0 for the rest of the run, so that the end of a run shows whether
the system settles (the stability window of :mod:`pneu_sim.analysis.metrics`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from pneu_sim.model.params import finite, non_negative


@dataclass(frozen=True)
class HandParams:
    """Hand impedance and intended motion.

    Attributes
    ----------
    stiffness_N_per_m : float
        K_h, N/m.
    damping_Ns_per_m : float
        B_h, N s/m.
    mass_kg : float
        M_h, kg.
    start_m : float
        y_0, where the operator starts (master and slave start there too), m.
    amplitude_m : float
        A of the intended motion, m (the peak is y_0 + 2A).
    frequency_Hz : float
        f of the intended motion, Hz.
    cycles : float
        Number of periods of the push; afterwards the hand holds ``y_0``
        (0: push for ever).
    """

    stiffness_N_per_m: float
    damping_Ns_per_m: float
    mass_kg: float
    start_m: float
    amplitude_m: float
    frequency_Hz: float
    cycles: float

    def __post_init__(self) -> None:
        non_negative(self, "stiffness_N_per_m", "damping_Ns_per_m", "mass_kg", "frequency_Hz",
                     "cycles")
        finite(self, "start_m", "amplitude_m")


class IntendedMotion:
    """``y_h(t)`` and its derivative; pure function of time."""

    def __init__(self, hand: HandParams) -> None:
        self._y0 = hand.start_m
        self._a = hand.amplitude_m
        self._w = 2.0 * math.pi * hand.frequency_Hz
        self._end = hand.cycles / hand.frequency_Hz if hand.cycles > 0 and hand.frequency_Hz > 0 else math.inf

    def __call__(self, t_s: float) -> tuple[float, float]:
        """Intended position (m) and velocity (m/s) at time ``t_s`` (s)."""
        if t_s >= self._end:
            return self._y0, 0.0
        w = self._w
        return (self._y0 + self._a * (1.0 - math.cos(w * t_s)),
                self._a * w * math.sin(w * t_s))


class PressAndHold:
    """``y_h(t)``: from ``start_m`` to ``target_m`` by a half cosine over ``rise_s``, then held.

    The operator's motion of the persistent-contact runs of
    :mod:`pneu_sim.studies.stability`: the slave reaches the obstacle and stays pressed on it.
    """

    def __init__(self, start_m: float, target_m: float, rise_s: float) -> None:
        if not (math.isfinite(start_m) and math.isfinite(target_m)):
            raise ValueError("start_m and target_m must be finite")
        if not (math.isfinite(rise_s) and rise_s > 0.0):
            raise ValueError("rise_s must be > 0")
        self._y0, self._dy, self._rise = start_m, target_m - start_m, rise_s

    def __call__(self, t_s: float) -> tuple[float, float]:
        """Intended position (m) and velocity (m/s) at time ``t_s`` (s)."""
        if t_s <= 0.0:
            return self._y0, 0.0
        if t_s >= self._rise:
            return self._y0 + self._dy, 0.0
        w = math.pi / self._rise
        return (self._y0 + 0.5 * self._dy * (1.0 - math.cos(w * t_s)),
                0.5 * self._dy * w * math.sin(w * t_s))


class PressAndProbe(PressAndHold):
    """``y_h(t)``: :class:`PressAndHold`, then from ``probe_start_s`` a sinusoid about the held target.

    ``y_h = target + A sin(2 pi f (t - t_p))`` for ``t >= t_p``: the operator, pressed on the obstacle,
    probes it slowly to feel its stiffness (the displayed-impedance runs of :mod:`pneu_sim.studies.displayed`).
    The sinusoid starts at zero phase: the position is continuous, the velocity steps (the first period is a
    transient the estimate leaves out).
    """

    def __init__(self, start_m: float, target_m: float, rise_s: float, amplitude_m: float,
                 frequency_Hz: float, probe_start_s: float) -> None:
        super().__init__(start_m, target_m, rise_s)
        if not (math.isfinite(amplitude_m) and amplitude_m >= 0.0):
            raise ValueError("amplitude_m must be finite and >= 0")
        if not (math.isfinite(frequency_Hz) and frequency_Hz > 0.0):
            raise ValueError("frequency_Hz must be > 0")
        if not (math.isfinite(probe_start_s) and probe_start_s >= rise_s):
            raise ValueError("probe_start_s must be >= rise_s")
        self._a, self._w, self._tp = amplitude_m, 2.0 * math.pi * frequency_Hz, probe_start_s

    def __call__(self, t_s: float) -> tuple[float, float]:
        """Intended position (m) and velocity (m/s) at time ``t_s`` (s)."""
        y, v = super().__call__(t_s)
        if t_s < self._tp:
            return y, v
        phase = self._w * (t_s - self._tp)
        return y + self._a * math.sin(phase), v + self._a * self._w * math.cos(phase)
