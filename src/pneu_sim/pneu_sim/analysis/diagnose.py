"""Which mechanism a recorded oscillation shows: its frequency, which side carries it, and which signals.

A rig owner brings a bag (the real rig's, recorded beside the MRI room, or a simulated one); the
stability classifier (:mod:`pneu_sim.analysis.oscillation`, by way of :func:`pneu_sim.analysis.metrics.compute`) finds
the sustained or settling oscillations phase by phase, and :func:`diagnose` names the mechanism whose
signature fits the worst one (:data:`MECHANISMS`):

=====================  ==================================================  ===============================
mechanism              frequency signature                                  carried by
=====================  ==================================================  ===============================
``sampling-chatter``   ``f_s / 2`` (>= 90 % of it): the sampled force      the valve command and the
                       loop's eigenvalue near -1, a period-2 limit cycle    pressures of one side
``hose-ring``          ``c / (4 L)`` to ``1.1 c / (2 L)``: the hose's first  the hosed side's pressures
                       standing wave, near ``c / (2 L)`` lowered towards    (and valve)
                       the quarter wave by the chamber; above that band a
                       higher wave, only where nothing below fits and the
                       hosed side carries the mode more than the other
``stick-slip``         below 20 Hz or irregular (slips of varying          the positions; the velocity
                       interval), with the rod at rest between slips (its   dwells at zero
                       velocity under the stick threshold for 15-90 % of
                       the phase's last window)
``delayed-loop``       ``0.5-1.5 x 1 / (4 T_d)``: the delayed coupling's   both sides' positions and
                       mode (its phase turns by 90 degrees per one-way      forces
                       delay at a quarter period)
=====================  ==================================================  ===============================

``c = sqrt(gamma r T)`` is the speed of sound in the hose (343 m/s in air at 20 degC), ``L`` a side's
hose length, ``T_d`` the one-way delay, ``f_s`` the control rate.  They are checked in that order
(the narrowest signature first), the higher hose waves last (they are dense above the first ring,
so only the side that carries the mode tells them); an oscillation that fits none is
``unexplained``, with its frequency and carriers.  The bag gives ``f_s`` (its stamps) and ``T_d`` (the channel's samples, or
the nodes' reports); the hoses are the installation's, given by the caller (a bag does not hold them).

Which side leads: the side whose signals carry the mode with the larger summed signal-to-floor ratio,
and the phase of the slave's position against the master's at the mode (cross-spectrum over the
phase's last 1.5 s; positive: the slave leads).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

SOUND_SPEED_M_PER_S = math.sqrt(1.4 * 287.05 * 293.15)
"""c of air at 20 degC, m/s (``lines.yaml``'s adiabatic ``gamma`` 1.4): the hoses' wave speed."""
CHATTER_FRACTION = 0.9
"""A mode at or above this fraction of ``f_s / 2`` is sampling chatter."""
HOSE_BAND = (0.25, 0.55)
"""The hose ring's band in units of ``c / L``: from the quarter wave to 1.1 x the half wave."""
DELAY_BAND = (0.5, 1.5)
"""The delayed-loop mode's band in units of ``1 / (4 T_d)``."""
STICK_MAX_HZ = 20.0
"""Stick-slip is slow: a mode above this is not."""
STICK_DWELL = (0.15, 0.9)
"""Fraction of the last window with the rod at rest that marks stick-slip."""
STICK_SPEED_FRACTION = 0.05
"""The rod is at rest below this fraction of its peak speed in the window (and above the velocity's noise)."""
WINDOW_S = 1.5


@dataclass(frozen=True)
class Mechanism:
    """One row of the mechanism table: its name, frequency signature and carriers (module docstring)."""

    name: str
    signature: str
    carriers: str


MECHANISMS = (
    Mechanism("sampling-chatter", "f_s / 2 (the sampled loop's period-2 limit cycle)",
              "one side's valve command and pressures"),
    Mechanism("hose-ring", "c / (4 L) to 1.1 c / (2 L): the hose's half wave, lowered by the chamber; above it a "
              "higher wave, where nothing else fits", "the hosed side's pressures, more than the other side's"),
    Mechanism("stick-slip", "below 20 Hz, the rod at rest for 15-90 % of the time", "the positions"),
    Mechanism("delayed-loop", "0.5-1.5 x 1 / (4 T_d): the delayed coupling's mode", "both sides' positions and forces"),
)


@dataclass(frozen=True)
class Diagnosis:
    """What :func:`diagnose` found.

    Attributes
    ----------
    mechanism : str or None
        A :data:`MECHANISMS` name, ``unexplained``, or None when the run has no oscillation to diagnose.
    phase : str or None
        The phase it was found in (``free``, ``contact``, ``end``).
    frequency_Hz : float or None
    verdict : str or None
        The classifier's verdict of that phase.
    side : str or None
        ``master`` or ``slave``: the side that carries it more.
    slave_phase_deg : float or None
        Phase of the slave's position against the master's at the mode, degrees (positive: slave leads).
    carriers : tuple of str
        The signals that carry it.
    why : str
        One sentence: the signature it matched (or why none did).
    """

    mechanism: str | None
    phase: str | None
    frequency_Hz: float | None
    verdict: str | None
    side: str | None
    slave_phase_deg: float | None
    carriers: tuple[str, ...]
    why: str

    def as_dict(self) -> dict[str, Any]:
        return {"mechanism": self.mechanism, "phase": self.phase, "frequency_Hz": self.frequency_Hz,
                "verdict": self.verdict, "side": self.side, "slave_phase_deg": self.slave_phase_deg,
                "carriers": list(self.carriers), "why": self.why}


def hose_band_Hz(hose_m: float) -> tuple[float, float]:
    """The band of the first hose ring for a hose of ``hose_m`` metres, Hz."""
    return HOSE_BAND[0] * SOUND_SPEED_M_PER_S / hose_m, HOSE_BAND[1] * SOUND_SPEED_M_PER_S / hose_m


def hose_mode(frequency_Hz: float, hose_m: float) -> int | None:
    """1 when ``frequency_Hz`` is in the first ring's band (:func:`hose_band_Hz`), 0 above it (a higher
    standing wave can be anywhere there: with a valve at one end and a chamber at the other the waves
    sit between the multiples of ``c / (4 L)``, 17 Hz apart for 5 m, as dense as the classifier's
    resolution), None below the quarter wave."""
    lo, hi = hose_band_Hz(hose_m)
    if frequency_Hz < lo:
        return None
    return 1 if frequency_Hz <= hi else 0


def delay_band_Hz(delay_s: float) -> tuple[float, float]:
    """The delayed-loop mode's band at a one-way delay of ``delay_s``, Hz."""
    q = 1.0 / (4.0 * delay_s)
    return DELAY_BAND[0] * q, DELAY_BAND[1] * q


def _phase_deg(t_s: np.ndarray, master: np.ndarray, slave: np.ndarray, f: float, end_s: float) -> float | None:
    sel = (t_s > end_s - WINDOW_S) & (t_s <= end_s)
    if sel.sum() < 8 or not (np.all(np.isfinite(master[sel])) and np.all(np.isfinite(slave[sel]))):
        return None
    ts = t_s[sel]
    basis = np.exp(-2j * math.pi * f * ts) * np.hanning(ts.size)
    zm = np.sum((master[sel] - master[sel].mean()) * basis)
    zs = np.sum((slave[sel] - slave[sel].mean()) * basis)
    if abs(zm) == 0.0 or abs(zs) == 0.0:
        return None
    return float(np.degrees(np.angle(zs / zm)))


def _dwell(t_s: np.ndarray, velocity: np.ndarray, end_s: float, noise_m_per_s: float) -> float:
    """Fraction of the last window with the rod at rest (below 5 % of its peak speed and 3x the noise)."""
    sel = (t_s > end_s - WINDOW_S) & (t_s <= end_s)
    v = np.abs(velocity[sel])
    if v.size == 0 or not np.all(np.isfinite(v)):
        return 0.0
    rest = max(STICK_SPEED_FRACTION * float(np.max(v)), 3.0 * noise_m_per_s)
    return float(np.mean(v < rest))


VERDICT_RANK = {"settling": 1, "oscillating": 2, "diverged": 3}


def modes(stability: dict) -> list[dict]:
    """Every mode the classifier found, phase by phase: the non-stable signals of a phase grouped by
    frequency (within 10 %; the irregular ones, without a frequency, in one group), worst first
    (verdict, then periodic before irregular, then summed signal-to-floor ratio).

    Each: ``phase``, ``end_s``, ``frequency_Hz`` (the strongest carrier's; None: irregular),
    ``verdict`` (the worst carrier's), ``carriers`` and ``snr`` (signal -> its ratio).
    """
    out = []
    for phase, p in stability["phases"].items():
        osc = [(name, o) for name, o in p.get("oscillations", {}).items() if o["verdict"] in VERDICT_RANK and (
            o["kind"] == "irregular" or o["frequency_Hz"] is not None)]
        osc.sort(key=lambda no: -no[1]["snr"])
        groups: list[dict] = []
        for name, o in osc:
            f = o["frequency_Hz"] if o["kind"] == "periodic" else None
            g = next((g for g in groups if (f is None and g["frequency_Hz"] is None) or (
                f is not None and g["frequency_Hz"] is not None
                and abs(f - g["frequency_Hz"]) <= 0.1 * g["frequency_Hz"])), None)
            if g is None:
                g = {"phase": phase, "end_s": p["end_s"], "frequency_Hz": None if f is None else float(f),
                     "verdict": o["verdict"], "carriers": [], "snr": {}}
                groups.append(g)
            g["carriers"].append(name)
            g["snr"][name] = float(o["snr"])
            if VERDICT_RANK[o["verdict"]] > VERDICT_RANK[g["verdict"]]:
                g["verdict"] = o["verdict"]
        out.extend(groups)
    out.sort(key=lambda g: (-VERDICT_RANK[g["verdict"]], g["frequency_Hz"] is None, -sum(g["snr"].values())))
    return out


def _side_weight(mode: dict, role: str) -> float:
    return sum(v for k, v in mode["snr"].items() if k.startswith(role + "."))


def diagnose(run, stability: dict, *, hose_m: dict[str, float], delay_s: float, rate_Hz: float,
             velocity_noise_m_per_s: float = 0.0) -> Diagnosis:
    """Name the mechanism of a run's worst periodic oscillation (module docstring; :func:`modes`).

    Parameters
    ----------
    run : pneu_sim.analysis.metrics.RunData
    stability : dict
        Its ``metrics.compute(run)["stability"]``.
    hose_m : dict
        ``{"master": L, "slave": L}``, the installation's hose lengths, m (0: none).
    delay_s : float
        One-way delay, s (0: none).
    rate_Hz : float
        The control rate, Hz.
    velocity_noise_m_per_s : float
        RMS noise of the velocity readings (the stick threshold's floor), m/s.
    """
    found = modes(stability)
    phases = stability["phases"]
    if not found:
        bad = [(n, p) for n, p in phases.items() if p.get("verdict") in VERDICT_RANK]
        if not bad:
            return Diagnosis(None, None, None, stability.get("verdict"), None, None, (),
                             "no oscillation: every judged phase stable")
        name, p = max(bad, key=lambda np_: VERDICT_RANK[np_[1]["verdict"]])
        return Diagnosis("unexplained", name, None, p["verdict"], None, None, tuple(p.get("carriers", ())),
                         f"diverged at {p.get('diverged_at_s')} s: no frequency to match")
    mode = found[0]
    f = mode["frequency_Hz"]
    carriers = tuple(mode["carriers"])
    wm, ws = _side_weight(mode, "master"), _side_weight(mode, "slave")
    side = "slave" if ws >= wm else "master"
    t0 = int(min(run.master.stamp_ns[0], run.slave.stamp_ns[0]))
    ts = (run.slave.stamp_ns - t0) / 1e9
    tm = (run.master.stamp_ns - t0) / 1e9
    ym = np.interp(ts, tm, run.master.position_m)
    lead = None if f is None else _phase_deg(ts, ym, run.slave.position_m, f, mode["end_s"])
    both = wm > 0.0 and ws > 0.0

    def result(name: str, why: str) -> Diagnosis:
        return Diagnosis(name, mode["phase"], None if f is None else float(f), mode["verdict"], side, lead,
                         carriers, why)

    def stick() -> Diagnosis | None:
        for role, sd in (("slave", run.slave), ("master", run.master)):
            t = ts if role == "slave" else tm
            dwell = _dwell(t, sd.velocity_m_per_s, mode["end_s"], velocity_noise_m_per_s)
            if STICK_DWELL[0] <= dwell <= STICK_DWELL[1] and any(c.startswith(role + ".position") for c in carriers):
                at = "irregular slips" if f is None else f"{f:.1f} Hz"
                return result("stick-slip", f"{at} with the {role}'s rod at rest {dwell:.0%} of the last "
                                            f"{WINDOW_S:g} s")
        return None

    if f is None:
        return stick() or result("unexplained", "irregular motion without a dominant frequency, the rod not "
                                                "dwelling at rest")

    nyq = 0.5 * rate_Hz
    if f >= CHATTER_FRACTION * nyq:
        return result("sampling-chatter", f"{f:.1f} Hz is {f / nyq:.0%} of the {nyq:g} Hz Nyquist rate")
    hosed = [(r, hose_m.get(r, 0.0)) for r in ("slave", "master") if hose_m.get(r, 0.0) > 0.0]
    hosed.sort(key=lambda rl: rl[0] != side)

    def on_pressures(role: str) -> bool:
        return any(c.startswith(role + ".pressure") for c in carriers)

    for role, length in hosed:
        if hose_mode(f, length) == 1 and on_pressures(role):
            lo, hi = hose_band_Hz(length)
            return result("hose-ring", f"{f:.1f} Hz within {lo:.1f}-{hi:.1f} Hz, the {length:g} m hose's first "
                                       f"ring (c/2L = {SOUND_SPEED_M_PER_S / (2 * length):.1f} Hz), on the {role}'s "
                                       "pressures")
    if f <= STICK_MAX_HZ and (found_stick := stick()) is not None:
        return found_stick
    if delay_s > 0.0:
        lo, hi = delay_band_Hz(delay_s)
        if lo <= f <= hi and both:
            return result("delayed-loop", f"{f:.2f} Hz within {lo:.2f}-{hi:.2f} Hz around 1/(4 T_d) = "
                                          f"{1 / (4 * delay_s):.2f} Hz, on both sides")
    weight = {"master": wm, "slave": ws}
    for role, length in hosed:
        other = "master" if role == "slave" else "slave"
        if hose_mode(f, length) == 0 and on_pressures(role) and weight[role] > weight[other]:
            quarter = SOUND_SPEED_M_PER_S / (4 * length)
            return result("hose-ring", f"{f:.1f} Hz above the {length:g} m hose's first ring, {f / quarter:.1f} x "
                                       f"c/4L: a higher standing wave, carried by the {role} (signal-to-floor "
                                       f"{weight[role]:.0f} against {weight[other]:.0f})")
    return result("unexplained", f"{f:.2f} Hz fits no signature (delay {delay_s:g} s, hoses master "
                                 f"{hose_m.get('master', 0.0):g} m / slave {hose_m.get('slave', 0.0):g} m)")


def diagnose_bag(bag, *, hose_master_m: float = 0.0, hose_slave_m: float = 0.0,
                 delay_s: float | None = None, velocity_noise_m_per_s: float = 0.0) -> dict:
    """:func:`diagnose` of a bag: read it, classify it, name the mechanism (JSON-serializable dict)."""
    from pneu_sim.analysis import metrics as M
    from pneu_sim.analysis.bagdata import run_data_from_bag

    run = run_data_from_bag(bag)
    metrics = M.compute(run)  # the rate and the delay as every tool reports them (the nodes' own, if reported)
    stability = metrics["stability"]
    mean_ms = metrics["delay_ms"]["master_to_slave"]["mean"]
    d = (0.0 if mean_ms is None else mean_ms / 1e3) if delay_s is None else float(delay_s)
    period_ms = metrics["period_ms"]["slave"]["p50"]
    rate = 1e3 / period_ms if period_ms else float("nan")
    dg = diagnose(run, stability, hose_m={"master": hose_master_m, "slave": hose_slave_m}, delay_s=d,
                  rate_Hz=rate, velocity_noise_m_per_s=velocity_noise_m_per_s)
    return {**dg.as_dict(), "bag": str(bag), "delay_s": d, "rate_Hz": rate,
            "modes": [{k: v for k, v in m.items() if k != "end_s"} for m in modes(stability)],
            "hose_m": {"master": hose_master_m, "slave": hose_slave_m}, "stability_verdict": stability["verdict"]}
