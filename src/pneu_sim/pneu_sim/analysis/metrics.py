"""Metrics of a run: the one definition every tool uses.

Inputs are the recorded time series (:class:`RunData`), built identically by
the in-process simulator from what it writes to the bag and by the analysis
tools from a bag, so both report the same figures.

Definitions
-----------
* **Free motion**: from the first sample to the first sample with the slave
  in contact (the whole run if it never touches).
* ``free_tracking_rms_mm``: RMS of ``y_m - y_s`` over free motion, the master
  position interpolated at the slave's stamps.
* ``free_force_peak_N``: peak ``|f_h|`` over free motion.
* ``start_tracking_rms_mm``: RMS of ``y_m - y_s`` over the first
  ``START_WINDOW_S`` of free motion (the paper's start transient).
* ``contact_force_rms_N``: RMS of ``f_h - f_e`` over the samples in contact
  (``f_h`` interpolated at the slave's stamps); ``contact_tracking_rms_mm``
  the same for ``y_m - y_s``; ``contact_force_peak_N`` peak ``f_e``.
* ``operator_force_peak_N``: peak ``|f_h|`` over the whole run.
* ``delay_ms``: per direction, the delay experienced: reception time minus
  stamp of the samples that crossed the channel (mean, p50, p99, max, count).
  In the in-process simulator the reception time is the channel's exact
  release time (the controller uses the sample at its next tick, up to one
  period later).  In a graph bag it is the receiving node's own figure,
  reported in its last status: its middleware's reception time of every
  sample it used (the slave's for ``master_to_slave``, the master's for
  ``slave_to_master``; mean and max exact, p50 and p99 nearest-rank to the
  microsecond).  ``delay_source`` says which (``delay line``, ``nodes``; or
  ``recorder`` for a graph bag whose nodes did not report, ``log times`` for
  a bag of unknown origin).
* ``recorded_delay_ms``: in a graph bag, the same figures from the recorder's
  reception times (log time minus stamp): the delay to the recorder, later
  than the nodes' by the recorder's own lateness; None in process.
* ``period_ms``: per side, differences of consecutive state stamps.
* ``stability``: the verdict of :func:`pneu_sim.analysis.oscillation.classify`, the
  one classifier every tool uses: each phase (free motion, contact, the end)
  judged on both sides' position, force, chamber pressures and valve
  command, against each signal's measured noise floor; ``verdict``
  (``stable``, ``settling``, ``oscillating``, ``diverged``) is the worst
  phase's, ``sustained`` is ``verdict in (oscillating, diverged)``, and the
  worst phase's dominant oscillation (``frequency_Hz``, ``amplitude`` in
  ``unit``, ``growth_per_s``, ``signal``, ``carriers``) comes with every
  phase's own verdict under ``phases``.
* ``stability.hf_position_rms_mm``, ``hf_peak_Hz``: a description, not a
  verdict: the high-frequency content of ``y_s`` over the whole run
  (residual about a 0.2 s Savitzky-Golay smoothing): RMS in mm and the
  frequency of its spectral peak above 2 Hz.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pneu_sim.analysis import oscillation as O

NS_PER_S = 1_000_000_000
START_WINDOW_S = 1.0
SMOOTHING_WINDOW_S = 0.2
OSC_MIN_FREQUENCY_HZ = 2.0


@dataclass(frozen=True)
class SideSeries:
    """State samples of one side: stamps (ns), position (m), velocity (m/s), force (N).

    ``pressure_p_Pa``, ``pressure_n_Pa`` (the chambers, Pa) and ``valve_V`` (the valve command, V),
    at the same stamps, when the run has them (None otherwise); the stability classifier judges them
    too.
    """

    stamp_ns: np.ndarray
    position_m: np.ndarray
    velocity_m_per_s: np.ndarray
    force_N: np.ndarray
    pressure_p_Pa: np.ndarray | None = None
    pressure_n_Pa: np.ndarray | None = None
    valve_V: np.ndarray | None = None


@dataclass(frozen=True)
class RunData:
    """Everything the metrics need.

    Attributes
    ----------
    master, slave : SideSeries
        ``/master/state`` and ``/slave/state``.
    contact_ns, contact : ndarray
        ``/slave/contact`` times (ns) and values.
    delay_to_slave_ns, delay_to_master_ns : ndarray
        Log time minus stamp of ``/slave/master_state`` and
        ``/master/slave_state``, ns: the delay line's release times in
        process, the recorder's reception times in a graph bag.
    counts : dict
        Topic -> {"published": int, "recorded": int}.
    reported_delay_ms : dict or None
        The delay the receiving nodes experienced, as each reported it in its
        last status (graph bags: ``master_to_slave`` from the slave,
        ``slave_to_master`` from the master, each with ``mean``, ``p50``,
        ``p99``, ``max`` in ms and ``count``); None when they did not.
    delay_source : str
        Where ``delay_ms`` comes from: ``delay line`` (in process: the exact
        release times), ``nodes`` (the receiving nodes' reports), ``recorder``
        (a graph bag without them: the recorder's reception times), ``log
        times`` (a bag of unknown origin).
    """

    master: SideSeries
    slave: SideSeries
    contact_ns: np.ndarray
    contact: np.ndarray
    delay_to_slave_ns: np.ndarray
    delay_to_master_ns: np.ndarray
    counts: dict[str, dict[str, int]] = field(default_factory=dict)
    reported_delay_ms: dict[str, dict[str, float | int]] | None = None
    delay_source: str = "delay line"


def _stats_ms(values_ns: np.ndarray) -> dict[str, float | None]:
    if values_ns.size == 0:
        return {"mean": None, "p50": None, "p99": None, "max": None, "count": 0}
    v = values_ns.astype(np.float64) / 1e6
    return {"mean": float(np.mean(v)), "p50": float(np.percentile(v, 50)),
            "p99": float(np.percentile(v, 99)), "max": float(np.max(v)), "count": int(v.size)}


def _rms(x: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(x ** 2))) if x.size else None


def _savgol_residual(y: np.ndarray, window: int, order: int = 3) -> np.ndarray:
    """``y`` minus its Savitzky-Golay smoothing, on the interior points (valid part)."""
    half = window // 2
    x = np.arange(-half, half + 1, dtype=float)
    vander = np.vander(x, order + 1, increasing=True)
    coeff = np.linalg.pinv(vander)[0]  # value of the local fit at its centre
    smooth = np.convolve(y, coeff[::-1], mode="valid")
    return y[half:y.size - half] - smooth


def _oscillation(t_s: np.ndarray, y: np.ndarray) -> tuple[float, float | None]:
    if t_s.size < 16:
        return 0.0, None
    dt = float(np.median(np.diff(t_s)))
    win = max(5, int(round(SMOOTHING_WINDOW_S / dt)) | 1)
    if win >= y.size:
        return 0.0, None
    resid = _savgol_residual(y, win)
    spec = np.abs(np.fft.rfft(resid * np.hanning(resid.size)))
    freq = np.fft.rfftfreq(resid.size, dt)
    band = freq >= OSC_MIN_FREQUENCY_HZ
    peak = float(freq[band][np.argmax(spec[band])]) if band.any() else None
    return float(np.sqrt(np.mean(resid ** 2))) * 1e3, peak


def run_signals(run: RunData, resolution: O.Resolution | None = None) -> dict[str, O.Signal]:
    """The signals the stability classifier judges, at the slave's stamps: each side's position (m),
    force (N), chamber pressures (Pa) and valve command (V) where the run has them."""
    res = resolution if resolution is not None else O.rig_resolution()
    ts = run.slave.stamp_ns
    out: dict[str, O.Signal] = {}
    for role, side in (("master", run.master), ("slave", run.slave)):
        def at(x: np.ndarray, side=side) -> np.ndarray:
            return x if side is run.slave else np.interp(ts, side.stamp_ns, x)
        out[f"{role}.position"] = O.Signal(at(side.position_m), "m", res.position_m)
        out[f"{role}.force"] = O.Signal(at(side.force_N), "N", res.force_N)
        for name, x, unit, r in (("pressure_p", side.pressure_p_Pa, "Pa", res.pressure_Pa),
                                 ("pressure_n", side.pressure_n_Pa, "Pa", res.pressure_Pa),
                                 ("valve", side.valve_V, "V", res.valve_V)):
            if x is not None:  # driven by the loop from noisy readings: judged by their spectral peaks only
                out[f"{role}.{name}"] = O.Signal(at(x), unit, r, sensed=False)
    return out


def classify_run(run: RunData, ts: np.ndarray, in_contact: np.ndarray) -> dict[str, Any]:
    """:func:`pneu_sim.analysis.oscillation.classify` of a run's signals, phase by phase."""
    return O.classify(ts, run_signals(run), in_contact)


def compute(run: RunData) -> dict[str, Any]:
    """All metrics of a run as a JSON-serializable dict (units in the key names)."""
    m, s = run.master, run.slave
    if s.stamp_ns.size == 0 or m.stamp_ns.size == 0:
        raise ValueError("no state samples")
    t0 = int(min(m.stamp_ns[0], s.stamp_ns[0]))
    ts = (s.stamp_ns - t0) / NS_PER_S
    tm = (m.stamp_ns - t0) / NS_PER_S
    ym_at_s = np.interp(ts, tm, m.position_m)
    fh_at_s = np.interp(ts, tm, m.force_N)
    if run.contact.size:
        tc = (run.contact_ns - t0) / NS_PER_S
        idx = np.clip(np.searchsorted(tc, ts, side="right") - 1, 0, tc.size - 1)
        in_contact = run.contact[idx].astype(bool)
    else:
        in_contact = np.zeros(ts.size, dtype=bool)
    first = int(np.argmax(in_contact)) if in_contact.any() else ts.size
    free = slice(0, first)
    err = ym_at_s - s.position_m
    ferr = fh_at_s - s.force_N
    fh_free = np.abs(m.force_N[tm < (ts[first] if first < ts.size else math.inf)])

    stability = {**classify_run(run, ts, in_contact), "hf_position_rms_mm": None, "hf_peak_Hz": None}
    if np.all(np.isfinite(s.position_m)):
        stability["hf_position_rms_mm"], stability["hf_peak_Hz"] = _oscillation(ts, s.position_m)
    logged = {"master_to_slave": _stats_ms(run.delay_to_slave_ns), "slave_to_master": _stats_ms(run.delay_to_master_ns)}
    return {
        "duration_s": float(max(ts[-1], tm[-1])),
        "first_contact_s": float(ts[first]) if first < ts.size else None,
        "contact_fraction": float(np.mean(in_contact)),
        "free_tracking_rms_mm": (_rms(err[free]) or 0.0) * 1e3 if first > 0 else None,
        "free_force_peak_N": float(fh_free.max()) if fh_free.size else None,
        "start_tracking_rms_mm": (_rms(err[free][ts[free] < START_WINDOW_S]) or 0.0) * 1e3 if first > 0 else None,
        "contact_force_rms_N": _rms(ferr[in_contact]),
        "contact_tracking_rms_mm": (_rms(err[in_contact]) or 0.0) * 1e3 if in_contact.any() else None,
        "contact_force_peak_N": float(s.force_N[in_contact].max()) if in_contact.any() else None,
        "contact_force_mean_N": float(s.force_N[in_contact].mean()) if in_contact.any() else None,
        "operator_force_peak_N": float(np.max(np.abs(m.force_N))),
        "delay_ms": run.reported_delay_ms if run.reported_delay_ms is not None else logged,
        "recorded_delay_ms": logged if run.delay_source in ("nodes", "recorder") else None,
        "delay_source": run.delay_source,
        "period_ms": {"master": _stats_ms(np.diff(m.stamp_ns)), "slave": _stats_ms(np.diff(s.stamp_ns))},
        "stability": stability,
        "counts": run.counts,
    }


def _f(x: float | None, fmt: str = ".3f") -> str:
    return "n/a" if x is None else format(x, fmt)


def observation(st: dict[str, Any]) -> dict[str, Any]:
    """A run's ``stability`` reduced to what the sweeps and tables show.

    ``observed`` is ``unstable`` when the oscillation is ``sustained`` (or the
    run diverged), else ``stable`` (a ``settling`` run is stable: its
    oscillation decays); the worst phase's name, and its dominant
    oscillation: ``frequency_Hz``, ``amplitude`` in ``unit``, ``signal``,
    ``growth_per_s`` (None where there is none above its floor; ``observed``
    None for a run too short to judge), and
    ``oscillations``: every signal of that phase that is not stable, with
    its own frequency, amplitude and growth.
    """
    observed = None if st["verdict"] is None else ("unstable" if st["sustained"] else "stable")
    return {"verdict": st["verdict"], "observed": observed,
            "phase": st["phase"], "signal": st.get("signal"), "kind": st.get("kind"),
            "frequency_Hz": st.get("frequency_Hz"),
            "amplitude": st.get("amplitude"), "unit": st.get("unit"), "growth_per_s": st.get("growth_per_s"),
            "oscillations": st.get("oscillations", {})}


_DISPLAY = {"m": (1e3, "mm"), "Pa": (1e-3, "kPa")}


def oscillation_text(obs: dict[str, Any]) -> str:
    """``"4.9 Hz, 0.25 mm (master.position)"``, ``"irregular, 1.2 N (slave.force)"`` (broadband, as the
    equivalent sinusoid's amplitude), or ``"none"`` when nothing stands above its floor."""
    if obs.get("amplitude") is None or (obs.get("frequency_Hz") is None and obs.get("kind") != "irregular"):
        return "none"
    scale, unit = _DISPLAY.get(obs["unit"], (1.0, obs["unit"]))
    at = "irregular" if obs.get("kind") == "irregular" else f"{obs['frequency_Hz']:.1f} Hz"
    return f"{at}, {obs['amplitude'] * scale:.3g} {unit} ({obs['signal']})"


def stability_line(st: dict[str, Any]) -> str:
    """One line of a run's stability: the verdict, why, and each phase's verdict."""
    phases = ", ".join(f"{name} {p['verdict'] or 'not judged'}" for name, p in st["phases"].items())
    if st["verdict"] is None:
        return f"not judged ({st['reason']}); phases: {phases}"
    why = f" ({st['phase']}: {st['reason']})" if st.get("reason") else ""
    hf = (f"; HF content {_f(st.get('hf_position_rms_mm'), '.4f')} mm RMS, peak {_f(st.get('hf_peak_Hz'), '.1f')} Hz"
          if st.get("hf_position_rms_mm") is not None else "")
    return f"{st['verdict']}{why}; phases: {phases}{hf}"


def summary(metrics: dict[str, Any]) -> str:
    """Human-readable summary (the lines the command-line tools print)."""
    d, st = metrics["delay_ms"], metrics["stability"]
    lines = [
        f"first contact            {_f(metrics['first_contact_s'], '.3f')} s",
        f"free-motion tracking     {_f(metrics['free_tracking_rms_mm'], '.4f')} mm RMS (y_m - y_s)",
        f"free-motion force peak   {_f(metrics['free_force_peak_N'])} N |f_h|",
        f"contact force tracking   {_f(metrics['contact_force_rms_N'])} N RMS (f_h - f_e), "
        f"peak f_e {_f(metrics['contact_force_peak_N'], '.2f')} N, mean {_f(metrics['contact_force_mean_N'], '.2f')} N",
        f"contact tracking         {_f(metrics['contact_tracking_rms_mm'], '.3f')} mm RMS",
    ]
    source = {"nodes": "as the receiving node experienced it", "delay line": "the delay line's release times",
              "recorder": "the recorder's reception: the nodes did not report theirs",
              "log times": "the bag's log times"}.get(metrics.get("delay_source", "delay line"), "")
    for key, label in (("master_to_slave", "master->slave"), ("slave_to_master", "slave->master")):
        s = d[key]
        lines.append(f"{'delay ' + label:25s}mean {_f(s['mean'])} p50 {_f(s['p50'])} p99 {_f(s['p99'])} "
                     f"max {_f(s['max'])} ms ({s['count']} samples; {source})")
    rec = metrics.get("recorded_delay_ms")
    if rec and metrics.get("delay_source") == "nodes":
        for key, label in (("master_to_slave", "master->slave"), ("slave_to_master", "slave->master")):
            s = rec[key]
            lines.append(f"{'recorded ' + label:25s}mean {_f(s['mean'])} p50 {_f(s['p50'])} p99 {_f(s['p99'])} "
                         f"max {_f(s['max'])} ms (the recorder's reception, not the node's)")
    for side in ("master", "slave"):
        p = metrics["period_ms"][side]
        lines.append(f"{side + ' period':25s}p50 {_f(p['p50'])} p99 {_f(p['p99'])} max {_f(p['max'])} ms")
    lines.append(f"stability                {stability_line(st)}")
    if metrics.get("counts"):
        pub = sum(c.get("published", 0) for c in metrics["counts"].values())
        rec = sum(c.get("recorded", 0) for c in metrics["counts"].values())
        lines.append(f"messages                 {pub} published, {rec} recorded")
    return "\n".join(lines)


REPEATED = (("first_contact_s", "first contact (s)", ".3f"), ("free_tracking_rms_mm", "free tracking RMS (mm)", ".4f"),
            ("free_force_peak_N", "free peak |f_h| (N)", ".3f"),
            ("contact_force_rms_N", "contact f_h-f_e RMS (N)", ".3f"),
            ("contact_force_peak_N", "peak f_e (N)", ".2f"), ("contact_force_mean_N", "mean f_e (N)", ".2f"),
            ("contact_tracking_rms_mm", "contact tracking RMS (mm)", ".3f"))
"""The metrics :func:`repeat_summary` gathers over repeated runs: (key, label, format)."""


def repeat_summary(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians and spreads of :data:`REPEATED` over runs of one scenario (``orchestrate --repeat N``).

    Returns ``{"runs": n, "median": {key: v}, "min": {...}, "max": {...}, "spread": {key: max - min},
    "verdicts": {verdict: count}}``; a metric a run did not have (no contact) is left out of that run's
    figures, and is None where no run had it.
    """
    out: dict[str, Any] = {"runs": len(results), "median": {}, "min": {}, "max": {}, "spread": {}}
    for key, _label, _fmt in REPEATED:
        vals = np.array([r[key] for r in results if r.get(key) is not None], dtype=float)
        if vals.size == 0:
            for part in ("median", "min", "max", "spread"):
                out[part][key] = None
            continue
        if not np.all(np.isfinite(vals)):
            raise ValueError(f"{key}: a run gave a non-finite value")
        out["median"][key], out["min"][key], out["max"][key] = (float(np.median(vals)), float(vals.min()),
                                                                  float(vals.max()))
        out["spread"][key] = out["max"][key] - out["min"][key]
    verdicts: dict[str, int] = {}
    for r in results:
        v = r["stability"]["verdict"]
        verdicts[v] = verdicts.get(v, 0) + 1
    out["verdicts"] = verdicts
    return out


def repeat_text(rep: dict[str, Any]) -> str:
    """:func:`repeat_summary` as a table."""
    lines = [f"{'metric':28s} {'median':>10} {'min':>10} {'max':>10} {'spread':>10}"]
    for key, label, fmt in REPEATED:
        lines.append(f"{label:28s} " + " ".join(f"{_f(rep[part][key], fmt):>10}"
                                                 for part in ("median", "min", "max", "spread")))
    lines.append("stability verdicts        " + ", ".join(f"{v} {n}" for v, n in sorted(rep["verdicts"].items())))
    return "\n".join(lines)
