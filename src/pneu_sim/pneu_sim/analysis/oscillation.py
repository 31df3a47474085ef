"""Stability verdicts: one classifier of a run's oscillations, phase by phase, on both sides.

It is the one classifier behind every "stable" the tools print (by way of
:func:`pneu_sim.analysis.metrics.compute`: ``simulate``, ``orchestrate``, ``analyze``,
the report, the stability sweeps and the rig study).  A run is cut into phases (free motion,
contact, the end: :func:`phases`), and each phase is judged on every signal
it has: both sides' position, force, chamber pressures and valve command.

Method, for one signal over one phase of length ``T``
------------------------------------------------------
1. **Windows.**  Analysis windows of ``W = min(WINDOW_S, T / 1.5)`` seconds,
   ``W / 4`` apart, the last one ending at the phase's end.  A phase shorter
   than ``MIN_PHASE_S`` (1 s) is not judged: its windows would resolve only
   modes above 3.75 Hz, and too few of them to tell an onset from a growth.
2. **Spectrum.**  In each window the signal minus its least-squares
   polynomial of degree ``TREND_DEGREE`` (5: the operator's slow motion,
   0.2 Hz here, leaves under 0.1 um over 1.5 s) is weighted by a Hann window
   and transformed with 8x zero padding.  The windows' power spectra are
   averaged.
3. **Candidate modes** are the ``MAX_MODES`` highest local maxima of that
   spectrum between ``f_min = MIN_CYCLES / W`` (2.5 cycles) and the Nyquist
   frequency, each more than ``4 / W`` from a higher one; not at the lower
   edge (a maximum there is the motion's trend, not an oscillation) but
   possibly at the Nyquist frequency itself (a period-2 chatter, the sampled
   loop's eigenvalue near -1); each refined by parabolic interpolation.  A
   loop can carry two modes at once (a delayed loop's slow one on the
   positions, a force loop's chatter on the valve), and a growing mode can
   sit under a larger decaying one: each candidate is judged (steps 4-6),
   and the signal's oscillation is its worst.
4. **Noise floor, measured.**  Its prominence is the spectrum at ``f``
   against the median of the spectrum from ``f / 2`` to ``2 f`` outside the
   peak's main lobe: the floor that the sensor's noise, the ADC's
   quantization and anything else broadband put around it.  A signal without
   noise (the paper plant's ideal sensors) has a floor set by the numbers
   themselves: the floor white noise of the instrument's RMS
   (:attr:`Signal.resolution`) would give, or ``NUMERICAL_FLOOR`` of the
   signal's scale, whichever is larger.
5. **Per window**, the oscillation is *present* when its own periodogram
   near ``f`` stands ``SNR_MIN`` (amplitude ratio) above that window's local
   floor, its amplitude (from the least-squares fit of the trend
   polynomial plus a sinusoid at every candidate's frequency, together) is
   above that floor, and the sinusoid's RMS is at least ``DOMINANCE_MIN``
   times what the fit leaves (it stands above the window's unexplained content).  White noise alone gives a
   prominence of about 2 (in amplitude) at 500 samples; a step or a ramp, a smooth spectrum without
   an interior peak.
6. **Growth rate** ``sigma`` (1/s): the least-squares slope of the log
   amplitude over the last run of consecutive windows where the oscillation
   is present (``exp(sigma t)`` envelope; ``sigma = zeta omega`` of a linear
   mode with a minus sign).

Verdicts
--------
For a phase, on each signal:

* ``diverged``: a value is not finite;
* ``oscillating``: the oscillation is present in the phase's last
  ``MIN_PRESENT`` windows and does not decay by more than
  ``1 - DECAY_RATIO_LIMIT`` per second (``sigma >= ln DECAY_RATIO_LIMIT``):
  sustained, a limit cycle, or growing;
* ``settling``: present at the end, but decaying faster than that;
* ``stable``: not present at the phase's end (never, or it died out into
  the floor).

The phase's verdict is its worst signal's (``stable < settling <
oscillating < diverged``); the run's is its worst phase's.  ``sustained`` is
``verdict in ('oscillating', 'diverged')``, so the two cannot disagree.

Limits: an oscillation below ``f_min`` (1.67 Hz in a phase of 2.25 s or more;
a delayed-loop mode near ``1 / (4 T_d)`` at a one-way delay above about
150 ms) is not resolved; it shows in the tracking errors, or as a divergence.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

WINDOW_S = 1.5
MIN_PHASE_S = 1.0
HOP_FRACTION = 0.25
PAD_FACTOR = 8
MIN_CYCLES = 2.5
TREND_DEGREE = 5
SNR_MIN = 5.0
DOMINANCE_MIN = 1.0
MAX_MODES = 3
IRREGULAR_MIN = 10.0
IRREGULAR_BAND_HZ = 20.0
IRREGULAR_WINDOWS = 4
IRREGULAR_PRESENT = 3
IRREGULAR_DECAY = 0.5
MIN_PRESENT = 2
DECAY_RATIO_LIMIT = 0.9
NUMERICAL_FLOOR = 1e-9
END_S = 2.25
VERDICTS = ("stable", "settling", "oscillating", "diverged")


@dataclass(frozen=True)
class Signal:
    """One recorded signal.

    Attributes
    ----------
    values : ndarray
        Its values at the run's sample times.
    unit : str
        Their unit (m, N, Pa, V).
    resolution : float
        RMS noise of the instrument that would measure it (noise and
        quantization), in ``unit``: the least floor the signal is judged
        against, so that a signal without noise (ideal sensors) is not judged
        on rings no sensor could see.  0: the measured floor only.
    sensed : bool
        The signal is a sensor's reading, so ``resolution`` is its whole
        noise, and broadband motion well above it is motion (judged as
        ``irregular``).  False for a signal the loop computes or drives from
        noisy readings (the valve command, the chamber pressures): the
        sensors' noise reaches it amplified, and only its spectral peaks,
        against their measured floor, are judged.
    """

    values: np.ndarray
    unit: str
    resolution: float = 0.0
    sensed: bool = True

    def __post_init__(self) -> None:
        if not (self.resolution >= 0.0 and math.isfinite(self.resolution)):
            raise ValueError(f"resolution must be finite and >= 0, got {self.resolution!r}")


@dataclass(frozen=True)
class Oscillation:
    """The dominant oscillation of one signal over one phase.

    Attributes
    ----------
    signal : str
        Which signal, e.g. ``slave.position``.
    unit : str
        Unit of ``amplitude`` and ``floor`` (m, N, Pa, V).
    frequency_Hz : float or None
        Frequency of the spectrum's dominant interior peak; None without one.
    amplitude : float
        Amplitude of the sinusoid at ``frequency_Hz`` in the last window where
        it is present (0 when it never is).
    floor : float
        The measured floor around it in that window, as the amplitude of a
        sinusoid that would just reach it.
    snr : float
        ``amplitude`` over ``floor`` in the phase's last window.
    growth_per_s : float or None
        Growth rate of its envelope over the last run of windows where it is
        present, 1/s (negative: decaying); None when present in fewer than
        ``MIN_PRESENT`` windows.
    present_at_end : bool
        Present in the phase's last ``MIN_PRESENT`` windows.
    verdict : str
        This signal's verdict over the phase.
    kind : str
        ``periodic`` (a spectral peak) or ``irregular`` (broadband motion
        without a dominant frequency: ``frequency_Hz`` None, ``amplitude``
        the equivalent sinusoid's, sqrt(2) x RMS).
    """

    signal: str
    unit: str
    frequency_Hz: float | None
    amplitude: float
    floor: float
    snr: float
    growth_per_s: float | None
    present_at_end: bool
    verdict: str
    kind: str = "periodic"

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class PhaseVerdict:
    """The verdict of one phase: its worst signal and the signals that carry it.

    In :meth:`as_dict`, ``oscillations`` gives every signal whose own verdict is not ``stable`` (a
    phase may carry two modes: a delayed loop's on the positions and a force loop's chatter).
    """

    phase: str
    start_s: float
    end_s: float
    verdict: str | None
    dominant: Oscillation | None
    carriers: tuple[str, ...] = ()
    signals: tuple[Oscillation, ...] = field(default=(), repr=False)
    diverged_at_s: float | None = None
    reason: str = ""

    def as_dict(self) -> dict[str, Any]:
        d = self.dominant
        return {"phase": self.phase, "start_s": self.start_s, "end_s": self.end_s, "verdict": self.verdict,
                "frequency_Hz": d.frequency_Hz if d else None, "kind": d.kind if d else None,
                "amplitude": d.amplitude if d else None, "unit": d.unit if d else None,
                "growth_per_s": d.growth_per_s if d else None, "signal": d.signal if d else None,
                "carriers": list(self.carriers), "diverged_at_s": self.diverged_at_s, "reason": self.reason,
                "oscillations": {r.signal: {"verdict": r.verdict, "kind": r.kind, "frequency_Hz": r.frequency_Hz,
                                            "amplitude": r.amplitude, "unit": r.unit, "snr": r.snr,
                                            "growth_per_s": r.growth_per_s}
                                 for r in self.signals if r.verdict != "stable"}}


@dataclass(frozen=True)
class Instruments:
    """The two channels ``rig.yaml``'s sensors do not model (``params/stability.yaml``).

    Attributes
    ----------
    pressure_noise_Pa : float
        RMS noise of a chamber pressure reading, Pa.
    valve_dac_bits : int
        Resolution of the DAC driving the valve, bits.
    valve_full_scale_V : float
        Half-range of that DAC, V.
    """

    pressure_noise_Pa: float
    valve_dac_bits: int
    valve_full_scale_V: float

    def __post_init__(self) -> None:
        from pneu_sim.model.params import non_negative, positive

        non_negative(self, "pressure_noise_Pa")
        positive(self, "valve_dac_bits", "valve_full_scale_V")


@dataclass(frozen=True)
class Resolution:
    """The least floor of each kind of signal: RMS noise of the rig's instrument, in its unit."""

    position_m: float
    force_N: float
    pressure_Pa: float
    valve_V: float

    @classmethod
    def of_rig(cls, params_dir: str | None = None) -> Resolution:
        """From ``rig.yaml`` (position, force: noise and quantization) and ``stability.yaml``."""
        from pathlib import Path

        from pneu_sim.model.params import load
        from pneu_sim.model.params import params_dir as default_dir
        from pneu_sim.model.rig import load_rig

        d = Path(params_dir) if params_dir is not None else default_dir()
        s = load_rig(d / "rig.yaml").sensors
        ins = load(Instruments, d / "stability.yaml", "instruments")

        def adc(noise: float, half_range: float, bits: int) -> float:
            q = 2.0 * half_range / 2 ** bits if bits > 0 else 0.0
            return math.sqrt(noise ** 2 + q ** 2 / 12.0)

        return cls(adc(s.position_noise_m, s.position_full_scale_m, s.position_adc_bits),
                   adc(s.force_noise_N, s.force_full_scale_N, s.force_adc_bits),
                   ins.pressure_noise_Pa, adc(0.0, ins.valve_full_scale_V, ins.valve_dac_bits))


_RIG_RESOLUTION: Resolution | None = None


def rig_resolution() -> Resolution:
    """:meth:`Resolution.of_rig` of the shipped parameters, read once."""
    global _RIG_RESOLUTION
    if _RIG_RESOLUTION is None:
        _RIG_RESOLUTION = Resolution.of_rig()
    return _RIG_RESOLUTION


def _worst(verdicts: list[str]) -> str:
    return max(verdicts, key=VERDICTS.index) if verdicts else "stable"


def _windows(n: int, dt: float, t_phase: float) -> tuple[int, list[int]]:
    """Window length in samples and the start indices (the last window ends at the phase's end)."""
    w = max(8, int(round(min(WINDOW_S, t_phase / 1.5) / dt)))
    if w > n:
        return n, [0]
    hop = max(1, int(round(w * HOP_FRACTION)))
    starts = list(range(n - w, -1, -hop))[::-1]
    return w, starts


def _trend_residual(x: np.ndarray, basis: np.ndarray, pinv: np.ndarray) -> np.ndarray:
    return x - basis @ (pinv @ x)


def _peaks(spec: np.ndarray, lo: int, k: int, sep: int) -> list[int]:
    """Indices of the ``k`` highest local maxima of ``spec[lo:]``, highest first, not at its lower edge,
    each more than ``sep`` bins from a higher one (outside its main lobe and first side lobes).

    The upper edge, the Nyquist frequency, counts: the spectrum is symmetric about it, so a maximum there
    is a true peak (a period-2 chatter, ``(-1)^n``: a sampled loop's eigenvalue near -1).
    """
    s = spec[lo:]
    if s.size < 3:
        return []
    inner = (s[1:-1] > s[:-2]) & (s[1:-1] >= s[2:])
    idx = np.flatnonzero(inner) + 1
    if s[-1] > s[-2]:
        idx = np.append(idx, s.size - 1)
    out: list[int] = []
    for i in idx[np.argsort(s[idx])[::-1]]:
        if all(abs(int(i) - j) > sep for j in out):
            out.append(int(i))
            if len(out) == k:
                break
    return [lo + i for i in out]


def analyse(name: str, t_s: np.ndarray, signal: Signal) -> Oscillation:
    """The dominant oscillation of one signal over one phase (see the module's method).

    Parameters
    ----------
    name : str
        The signal's name, for the report.
    t_s : ndarray
        Sample times of the phase, s (uniform: the controller's period).
    signal : Signal
        Its values at ``t_s`` and their unit; finite.
    """
    x = np.asarray(signal.values, dtype=float)
    n = x.size
    dt = float(np.median(np.diff(t_s)))
    t_phase = float(t_s[-1] - t_s[0]) + dt
    w, starts = _windows(n, dt, t_phase)
    tw = (np.arange(w) - (w - 1) / 2.0) * dt
    basis = np.vander(tw / (w * dt), TREND_DEGREE + 1, increasing=True)
    pinv = np.linalg.pinv(basis)
    hann = np.hanning(w)
    nfft = PAD_FACTOR * w
    freq = np.fft.rfftfreq(nfft, dt)
    f_min = MIN_CYCLES / (w * dt)
    lo = int(np.searchsorted(freq, f_min))
    scale = float(np.max(np.abs(x))) if n else 0.0
    # what white noise of the instrument's RMS would put in one bin, as a sinusoid's amplitude
    # (median of an exponential: ln 2 x its mean, sigma^2 sum(hann^2))
    num_floor = max(NUMERICAL_FLOOR * scale,
                    signal.resolution * math.sqrt(math.log(2.0) * float(np.sum(hann ** 2))) / (float(np.sum(hann)) / 2.0))
    specs = np.empty((len(starts), freq.size))
    for i, s0 in enumerate(starts):
        r = _trend_residual(x[s0:s0 + w], basis, pinv)
        specs[i] = np.abs(np.fft.rfft(r * hann, nfft)) ** 2
    mean_spec = specs.mean(axis=0)
    peaks = _peaks(mean_spec, lo, MAX_MODES, 4 * PAD_FACTOR)  # 4 / W: twice Hann's main lobe half-width
    rms_floor = max(signal.resolution, NUMERICAL_FLOOR * scale)
    if not peaks:
        last_rest = _trend_residual(x[starts[-1]:starts[-1] + w], basis, pinv)
        return (_irregular(name, signal.unit, last_rest, float(t_s[-1]), dt, rms_floor) if signal.sensed else None) or \
            Oscillation(name, signal.unit, None, 0.0, 0.0, 0.0, None, False, "stable")
    nyquist = float(freq[-1])
    fs = []
    for peak in peaks:
        a, b = mean_spec[peak - 1], mean_spec[peak]
        c = mean_spec[peak + 1] if peak + 1 < freq.size else a  # at Nyquist: its mirror image
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
        f = float(min(freq[peak] + shift * (freq[1] - freq[0]), nyquist))
        fs.append(nyquist if f >= nyquist * (1.0 - 1e-9) else f)
    # the trend and every candidate's sinusoid fitted together (at Nyquist the sine vanishes at every
    # sample: the cosine alone)
    cols = [basis]
    for f in fs:
        cols.append(np.column_stack([np.zeros(w), (-1.0) ** np.arange(w)]) if f == nyquist else
                    np.column_stack([np.sin(2 * np.pi * f * tw), np.cos(2 * np.pi * f * tw)]))
    design = np.column_stack(cols)
    dpinv = np.linalg.pinv(design)
    lobe = 2.0 / (w * dt)  # Hann's main lobe, half-width
    gain = (np.sum(hann) / 2.0) ** 2  # a unit sinusoid's peak power through the same analysis
    fits = [dpinv @ x[s0:s0 + w] for s0 in starts]
    rests = [float(np.sqrt(np.mean((x[s0:s0 + w] - design @ coef) ** 2))) for s0, coef in zip(starts, fits)]
    results = []
    for j, f in enumerate(fs):
        near = np.abs(freq - f) <= 0.5 / (w * dt)
        # at Nyquist a sinusoid and its mirror image add: the peak is (A sum(hann))^2, four times an interior one's
        peak_gain = 4.0 * gain if f == nyquist else gain
        col = basis.shape[1] + 2 * j
        # every window's local floor and peak at once (the band depends on f only)
        band = (freq >= max(f / 2.0, f_min)) & (freq <= 2.0 * f) & (np.abs(freq - f) > lobe)
        if not band.any():
            band = np.abs(freq - f) > lobe
        window_floors = np.median(specs[:, band], axis=1)
        window_peaks = np.max(specs[:, near], axis=1) if near.any() else np.zeros(len(starts))
        amps, floors, present = [], [], []
        for i, coef in enumerate(fits):
            amp = float(math.hypot(coef[col], coef[col + 1]))
            fl = max(math.sqrt(float(window_floors[i]) / gain), num_floor)
            pk = math.sqrt(float(window_peaks[i]) / peak_gain)
            amps.append(amp)
            floors.append(fl)
            present.append(fl > 0 and pk >= SNR_MIN * fl and amp > num_floor
                           and amp / math.sqrt(2.0) >= DOMINANCE_MIN * rests[i])
        results.append(_judge_mode(name, signal.unit, f, np.asarray(starts), w, dt, amps, floors, present))
    last_rest = x[starts[-1]:starts[-1] + w] - design @ fits[-1]  # the last window less trend and modes
    irregular = _irregular(name, signal.unit, last_rest, float(t_s[-1]), dt, rms_floor) if signal.sensed else None
    if irregular is not None:
        results.append(irregular)
    return max(results, key=lambda r: (VERDICTS.index(r.verdict), r.kind == "periodic", r.snr))


def _irregular(name: str, unit: str, residual: np.ndarray, end_s: float, dt: float,
               rms_floor: float) -> Oscillation | None:
    """Broadband motion in the phase's last window: what the trend and the candidate modes leave
    (``residual``), less its centred moving average over ``1 / IRREGULAR_BAND_HZ`` (an odd number ``m`` of
    samples, whose first null is there), ``IRREGULAR_MIN`` times the instrument's RMS or more in
    ``IRREGULAR_PRESENT`` of ``IRREGULAR_WINDOWS`` disjoint segments of that window (a single transient, a
    contact's onset or a release, some 50 ms long, touches at most two of them; a bounce that leaves the
    surface now and then fills most); ``settling`` when its RMS fell below ``IRREGULAR_DECAY`` (half) of
    the first such segment's by the last (broadband motion fluctuates from segment to segment: a decay
    must be clear to count), else ``oscillating``; None when it is not there.  White noise keeps
    sqrt(1 - 1/m) of its RMS through that filter: about the instrument's RMS."""
    m = max(3, int(round(1.0 / (IRREGULAR_BAND_HZ * dt)))) | 1
    k = IRREGULAR_WINDOWS
    seg = (residual.size - m + 1) // k
    if seg < 2 * m or rms_floor <= 0:
        return None
    hf = residual[m // 2: m // 2 + k * seg] - np.convolve(residual, np.full(m, 1.0 / m), mode="valid")[:k * seg]
    rms = np.sqrt(np.mean(hf.reshape(k, seg) ** 2, axis=1))
    hit = rms >= IRREGULAR_MIN * rms_floor
    if hit.sum() < IRREGULAR_PRESENT:
        return None
    centres = end_s - (k * seg - seg * (np.arange(k) + 0.5)) * dt
    last = rms[hit]
    growth = float(np.polyfit(centres[hit], np.log(last), 1)[0])
    verdict = "settling" if last[-1] < IRREGULAR_DECAY * last[0] else "oscillating"
    return Oscillation(name, unit, None, math.sqrt(2.0) * float(last[-1]), math.sqrt(2.0) * rms_floor,
                       float(last[-1]) / rms_floor, growth, True, verdict, kind="irregular")


def _judge_mode(name: str, unit: str, f: float, starts: np.ndarray, w: int, dt: float, amps: list[float],
                floors: list[float], present: list[bool]) -> Oscillation:
    """One candidate mode's verdict from its per-window amplitude, floor and presence."""
    present_arr = np.asarray(present)
    k_end = len(starts)
    run_start = k_end
    while run_start > 0 and present_arr[run_start - 1]:
        run_start -= 1
    at_end = k_end - run_start >= MIN_PRESENT
    if at_end:
        idx = np.arange(run_start, k_end)
    else:  # the last run of consecutive windows where it was present, if any
        hits = np.flatnonzero(present_arr)
        if hits.size == 0:
            return Oscillation(name, unit, f, amps[-1], floors[-1], amps[-1] / floors[-1] if floors[-1] else 0.0,
                               None, False, "stable")
        last = int(hits[-1])
        first = last
        while first > 0 and present_arr[first - 1]:
            first -= 1
        idx = np.arange(first, last + 1)
    growth = None
    if idx.size >= MIN_PRESENT:
        centres = (starts[idx] + w / 2.0) * dt
        growth = float(np.polyfit(centres, np.log(np.asarray(amps)[idx]), 1)[0])
    k = int(idx[-1])
    snr = amps[k] / floors[k] if floors[k] > 0 else math.inf
    if not at_end:
        verdict = "stable"
    elif growth is not None and growth >= math.log(DECAY_RATIO_LIMIT):
        verdict = "oscillating"
    else:
        verdict = "settling"
    return Oscillation(name, unit, f, amps[k], floors[k], snr, growth, bool(at_end), verdict)


def judge_phase(phase: str, t_s: np.ndarray, signals: Mapping[str, Signal], start_s: float,
                end_s: float) -> PhaseVerdict:
    """The verdict of the samples ``start_s <= t_s <= end_s`` of every signal (see the module)."""
    sel = (t_s >= start_s) & (t_s <= end_s)
    ts = t_s[sel]
    if ts.size < 2 or (ts[-1] - ts[0]) < MIN_PHASE_S:
        return PhaseVerdict(phase, start_s, end_s, None, None,
                            reason=f"shorter than {MIN_PHASE_S:g} s: not judged")
    bad = [(name, int(np.argmax(~np.isfinite(s.values[sel])))) for name, s in signals.items()
           if not np.all(np.isfinite(s.values[sel]))]
    if bad:
        name, i = min(bad, key=lambda b: b[1])
        return PhaseVerdict(phase, start_s, end_s, "diverged", None, (name,), diverged_at_s=float(ts[i]),
                            reason=f"{name} not finite from {ts[i]:.3f} s")
    results = tuple(analyse(name, ts, Signal(np.asarray(s.values, dtype=float)[sel], s.unit, s.resolution, s.sensed))
                    for name, s in signals.items())
    verdict = _worst([r.verdict for r in results])
    worst = [r for r in results if r.verdict == verdict and (r.frequency_Hz is not None or r.kind == "irregular")]
    if verdict == "stable":
        dominant = max(worst, key=lambda r: r.snr) if worst else None
        if dominant is not None and not any(r.present_at_end for r in results) and dominant.snr < SNR_MIN:
            dominant = None
    else:  # a named frequency says more than broadband content: a periodic mode first
        dominant = max(worst, key=lambda r: (r.kind == "periodic", r.snr))
    carriers: tuple[str, ...] = ()
    if dominant is not None and verdict != "stable":
        carriers = tuple(r.signal for r in results if r.present_at_end and (
            (r.kind == dominant.kind == "irregular") or (r.frequency_Hz is not None and dominant.frequency_Hz is not None
                         and abs(r.frequency_Hz - dominant.frequency_Hz) <= 0.1 * dominant.frequency_Hz)))
    reason = ""
    if dominant is not None and verdict != "stable":
        g = "n/a" if dominant.growth_per_s is None else f"{dominant.growth_per_s:+.2f}/s"
        at = "irregular (no dominant frequency)" if dominant.kind == "irregular" else f"at {dominant.frequency_Hz:.1f} Hz"
        reason = (f"{dominant.signal} {at}, {dominant.amplitude:.3g} {dominant.unit} "
                  f"({dominant.snr:.0f}x its floor), growth {g}")
    return PhaseVerdict(phase, start_s, end_s, verdict, dominant, carriers, results, reason=reason)


def phases(t_s: np.ndarray, in_contact: np.ndarray) -> list[tuple[str, float, float]]:
    """The phases a run is judged in: ``free`` (before the first contact), ``contact`` (first to last
    contact sample: the scenario's contact interval, or the whole of a held-contact run) and ``end``
    (the last ``END_S``)."""
    out: list[tuple[str, float, float]] = []
    t0, t1 = float(t_s[0]), float(t_s[-1])
    if in_contact.any():
        i0 = int(np.argmax(in_contact))
        i1 = int(in_contact.size - 1 - np.argmax(in_contact[::-1]))
        if i0 > 0:
            out.append(("free", t0, float(t_s[i0 - 1])))
        out.append(("contact", float(t_s[i0]), float(t_s[i1])))
    else:
        out.append(("free", t0, t1))
    out.append(("end", max(t0, t1 - END_S), t1))
    return out


def classify(t_s: np.ndarray, signals: Mapping[str, Signal], in_contact: np.ndarray) -> dict[str, Any]:
    """The stability verdict of a run: each phase's and the worst (JSON-serializable).

    Parameters
    ----------
    t_s : ndarray
        Sample times, s (the slave's state stamps).
    signals : mapping
        Name -> :class:`Signal` at ``t_s`` (both sides' position, force, pressures, valve command).
    in_contact : ndarray of bool
        The slave in contact at each ``t_s``.

    Returns
    -------
    dict
        ``verdict``, ``sustained``, ``phase`` (the worst phase's name), the
        worst phase's ``frequency_Hz``, ``amplitude``, ``unit``,
        ``growth_per_s``, ``signal``, ``carriers``, ``reason``, and
        ``phases``: every phase's verdict.  A run with no phase long enough
        to judge has ``verdict`` and ``sustained`` None, and says why in
        ``reason``.
    """
    judged = [judge_phase(name, t_s, signals, a, b) for name, a, b in phases(t_s, in_contact)]
    rated = [p for p in judged if p.verdict is not None]
    if not rated:  # no verdict: said so, never guessed
        empty = PhaseVerdict("run", float(t_s[0]), float(t_s[-1]), None, None,
                             reason=f"run of {t_s[-1] - t_s[0]:.3f} s: no phase of {MIN_PHASE_S:g} s or more to judge")
        out = empty.as_dict()
        for k in ("start_s", "end_s", "verdict", "phase"):
            out.pop(k)
        return {"verdict": None, "sustained": None, "phase": None, **out,
                "phases": {p.phase: p.as_dict() for p in judged}}
    worst = max(rated, key=lambda p: (VERDICTS.index(p.verdict),
                                      p.dominant.snr if p.dominant is not None else 0.0))
    out = worst.as_dict()
    out.pop("start_s")
    out.pop("end_s")
    return {"verdict": worst.verdict, "sustained": worst.verdict in ("oscillating", "diverged"),
            **{k: v for k, v in out.items() if k != "verdict"},
            "phases": {p.phase: p.as_dict() for p in judged}}
