"""Displayed impedance in contact: the stiffness and damping the operator feels, against the environment's.

The table researchers look for when they compare delayed teleoperators
(Panzirsch, Ryu and Ferre, Mechatronics 58, 2019, report it for TDPA with and
without energy reflection): press on the obstacle, probe it slowly, and read
off the stiffness and damping the master displays.

The run (:func:`probe_run`): as :func:`pneu_sim.studies.stability.contact_run`, master
and slave start at rest ``APPROACH_M`` before the obstacle; the operator's
hand presses until ``PRESS_FORCE_N`` would be held, waits ``SETTLE_S`` plus four
one-way delays, and then probes: its intended position swings
``A sin(2 pi f t)`` about the held one, at ``PROBE_HZ`` for ``PROBE_PERIODS``
periods, with ``A`` what an ideally transparent teleoperator needs for a
force swing of ``PROBE_FORCE_N`` (the hand's spring in series with the
environment's).

The estimate (:func:`impedance_at`): the complex amplitudes of force and
position at ``f`` over each whole period after the first (a Fourier
least-squares fit over the period, with an offset and a linear drift), their ratio
``Z(j w) = F / Y``, then the mean over periods and its standard error
(``Re(X e^{j w t})`` is the signal's component at ``w``; offset and drift are
fitted with it).
``k = Re Z`` (N/m) and ``b = Im Z / w`` (N s/m).  On the master
(``f_h / y_m``) this is the *displayed* impedance; on the slave (``f_e /
y_s``) it must be the environment's own, ``Z_e(j w) = K_e - M_e w^2 + j w B_e``
(Eq. 18): the check that the probe stayed in contact and the estimator is
right (:func:`environment_impedance`).  Ideal transparency displays ``Z_e``:
``k_d / Re Z_e = 1``, ``b_d / B_e = 1``.  A delay displays a lag: at one-way
``T_d`` an ideal 4-channel law with rigid couplings would display
``Z_e e^{-2 j w T_d}``, whose damping part ``w B_e cos(2 w T_d) - K_e sin(2 w T_d)``
turns negative once ``tan(2 w T_d) > w B_e / K_e``; ``PROBE_HZ`` is low so that
the stiffness part stays within 20 % up to 0.2 s (``cos(2 w T_d) = 0.81``).  The
force tracking while probing compares ``f_h(t)`` with ``f_e(t)``, the delay
included.

Each cell (:func:`cell`) also gives the held contact's verdict
(:func:`pneu_sim.studies.rig_study.contact`, the one classifier), the force tracking
while probing (RMS of ``f_h - f_e``) and the free-motion tracking of the
standard scenario (:func:`pneu_sim.studies.rig_study.scenario_run`), all on the rig
model with ``HOSE_M`` hoses and the experimental gains.

``python -m pneu_sim.displayed [--delays S,..] [--arch A,..] [--env E,..] [--grip G,..] [--json] [--plot FILE.png]``
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model

import argparse
import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable

import numpy as np

from pneu_sim.base.cli import check_writable, json_safe, parse_delays, run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.registry import ARCHITECTURES
from pneu_sim.control.law import law_class

DELAYS_S = (0.0, 0.01, 0.025, 0.05, 0.1, 0.2, 0.5)
"""One-way delays of the table, s."""
ARCHITECTURES_COMPARED = ("4ch", *(a for a in ARCHITECTURES if law_class(a).underlying == "4ch"))
"""The 4-channel law and every registered law built on it (``tdpa``, ``tdpa-er``): what the table compares."""
ENVIRONMENTS = ("stiff", "soft")
GRIPS = ("hand", "fingertip")
"""``hand``: Eq. (17)'s operator (``hand.yaml``); ``fingertip``: :data:`pneu_sim.studies.rig_study.FINGERTIP`."""
HOSE_M = 5.0
"""Hose length of the table, m: the slave's valves outside the MRI room (the rig study's case)."""
PROBE_HZ = 0.25
PROBE_PERIODS = 4
"""Periods probed; the first is a transient and not used."""
PROBE_FORCE_N = 1.0
"""Force swing an ideal teleoperator would give, N (about the held ``PRESS_FORCE_N`` of 3 N: contact is kept)."""
MIN_AMPLITUDE_M = 2e-6
"""The master's least amplitude at the probe's frequency, m: 2 um, ten times what the rig's LVDT noise
leaves in the fit over a period (its 1-sigma, about 0.2 um)."""
SETTLE_S = 2.0
"""After the press, before probing (plus four one-way delays), s."""

Progress = Callable[[str], None]


def _quiet(_msg: str) -> None:
    pass


def environment_impedance(env, frequency_Hz: float) -> complex:
    """``Z_e(j w) = K_e - M_e w^2 + j w B_e`` (Eq. 18), N/m."""
    w = 2.0 * math.pi * frequency_Hz
    return complex(env.stiffness_N_per_m - env.mass_kg * w * w, w * env.damping_Ns_per_m)


def _coefficient(t: np.ndarray, x: np.ndarray, w: float) -> complex:
    """Complex amplitude ``X`` of ``x ~ a + b t + Re(X e^{j w t})`` over ``t``, by least squares.

    The offset and the linear drift are fitted together with the sinusoid (removed first, a ramp
    would take away part of a sine's amplitude: over one period they are not orthogonal).
    """
    tc = t - t.mean()
    a = np.column_stack([np.ones_like(t), tc, np.cos(w * t), np.sin(w * t)])
    c = np.linalg.lstsq(a, x, rcond=None)[0]
    return complex(c[2], -c[3])


def impedance_at(t_s: np.ndarray, force_N: np.ndarray, position_m: np.ndarray, frequency_Hz: float,
                 start_s: float, periods: int, min_amplitude_m: float = 0.0) -> dict:
    """``Z = F / Y`` at ``frequency_Hz`` over ``periods`` whole periods from ``start_s``.

    Parameters
    ----------
    t_s, force_N, position_m : ndarray
        Samples (s, N, m); the same length.
    frequency_Hz : float
        The probe's frequency, Hz.
    start_s : float
        Start of the first period used, s.
    periods : int
        Whole periods used (>= 1); each gives one estimate.
    min_amplitude_m : float, optional
        The least position amplitude at ``f`` that counts as motion, m (below it ``F / Y`` is noise
        over noise).

    Returns
    -------
    dict
        ``stiffness_N_per_m`` (Re Z), ``damping_Ns_per_m`` (Im Z / w), their standard errors over the
        periods (``*_se``; None with one period), ``position_amplitude_mm`` (|Y|) and ``periods``.

    Raises
    ------
    ValueError
        Bad arguments, fewer samples than the periods need, non-finite samples, or no motion at ``f``.
    """
    t, f, y = (np.asarray(a, dtype=float) for a in (t_s, force_N, position_m))
    if not (t.shape == f.shape == y.shape and t.ndim == 1):
        raise ValueError("t_s, force_N and position_m must be 1-D and of one length")
    if not (frequency_Hz > 0.0 and periods >= 1):
        raise ValueError("frequency_Hz must be > 0 and periods >= 1")
    period = 1.0 / frequency_Hz
    if not min_amplitude_m >= 0.0:
        raise ValueError("min_amplitude_m must be >= 0")
    if t.size == 0 or t[-1] < start_s + periods * period - 2.0 * float(np.median(np.diff(t)) if t.size > 1 else 0):
        raise ValueError(f"the run ends before {periods} periods from {start_s:g} s")
    w = 2.0 * math.pi * frequency_Hz
    zs, amps = [], []
    for j in range(periods):
        sel = (t >= start_s + j * period) & (t < start_s + (j + 1) * period)
        if np.count_nonzero(sel) < 8:
            raise ValueError("too few samples in a period")
        if not (np.all(np.isfinite(f[sel])) and np.all(np.isfinite(y[sel]))):
            raise ValueError("non-finite samples")
        fy = _coefficient(t[sel], f[sel], w), _coefficient(t[sel], y[sel], w)
        if not abs(fy[1]) > min_amplitude_m:
            raise ValueError(f"no motion at the probe's frequency (amplitude {abs(fy[1]):.3g} m)")
        zs.append(fy[0] / fy[1])
        amps.append(abs(fy[1]))
    z = np.array(zs)
    k, b = z.real, z.imag / w
    def se(v: np.ndarray) -> float | None:
        return float(np.std(v, ddof=1) / math.sqrt(v.size)) if v.size > 1 else None

    return {"stiffness_N_per_m": float(k.mean()), "damping_Ns_per_m": float(b.mean()),
            "stiffness_se_N_per_m": se(k), "damping_se_Ns_per_m": se(b),
            "position_amplitude_mm": float(np.mean(amps)) * 1e3, "periods": periods}


def grip_model(model: Model, grip: str):
    """``model`` with the operator's grip ``grip`` (:data:`GRIPS`)."""
    from pneu_sim.studies.rig_study import FINGERTIP

    if grip == "hand":
        return model
    if grip == "fingertip":
        return dataclasses.replace(model, hand=dataclasses.replace(model.hand, **FINGERTIP))
    raise ScenarioError("--grip", f"unknown {grip!r}; choose from {', '.join(GRIPS)}")


def probe_start_s(delay_s: float) -> float:
    """When the probing starts, s (the press's rise, ``SETTLE_S``, four one-way delays)."""
    from pneu_sim.studies.stability import RISE_S

    return RISE_S + SETTLE_S + 4.0 * delay_s


def probe_run(model: Model, environment: str, delay_s: float, *, architecture: str = "4ch", gains: str = "exp",
              plant: str = "rig", hose_m: float | None = HOSE_M, seed: int = 0):
    """Press, settle and probe the obstacle (module docstring): ``(RunData, Simulation)``, a
    :func:`pneu_sim.studies.stability.contact_run` with the probing hand."""
    from pneu_sim.model.hand import PressAndProbe
    from pneu_sim.studies.stability import RISE_S, contact_run, press_points

    y0, target, compliance = press_points(model, environment)
    tp = probe_start_s(delay_s)
    hand = PressAndProbe(y0, target, RISE_S, PROBE_FORCE_N * compliance, PROBE_HZ, tp)
    return contact_run(model, environment, gains, delay_s, architecture=architecture,
                       duration_s=tp + PROBE_PERIODS / PROBE_HZ + 0.05, plant=plant, hose_m=hose_m, seed=seed,
                       reference=hand)


def displayed_impedance(model: Model, environment: str, delay_s: float, *, architecture: str = "4ch",
                        gains: str = "exp", plant: str = "rig", hose_m: float | None = HOSE_M) -> dict:
    """The probe run's displayed impedance (master), the slave's measured one, the environment's own.

    Returns a dict: ``displayed`` and ``slave`` (:func:`impedance_at` of ``f_h / y_m`` and of
    ``f_e / y_s``), ``environment_impedance`` (``Z_e`` at the probe's frequency: ``stiffness_N_per_m`` =
    Re Z_e, ``damping_Ns_per_m`` = B_e), the ratios ``stiffness_ratio`` (k_d / Re Z_e) and
    ``damping_ratio`` (b_d / B_e), ``in_contact`` (the slave touched the obstacle throughout the
    periods used), ``force_tracking_rms_N`` (RMS of ``f_h - f_e`` while probing) and the probe's
    ``frequency_Hz``, and ``dissipated_J`` (each side's passivity controller over the run; None without
    one).  If the run left the stroke or went non-finite, ``displayed`` is None and
    ``reason`` says why.
    """
    from pneu_sim.analysis import metrics as M

    run, sim = probe_run(model, environment, delay_s, architecture=architecture, gains=gains, plant=plant,
                         hose_m=hose_m)
    laws = {role: side.supervisor.law for role, side in (("master", sim.master_side), ("slave", sim.slave_side))}
    env = model.environments[environment]
    ze = environment_impedance(env, PROBE_HZ)
    t0 = int(min(run.master.stamp_ns[0], run.slave.stamp_ns[0]))
    tm, ts = (run.master.stamp_ns - t0) / M.NS_PER_S, (run.slave.stamp_ns - t0) / M.NS_PER_S
    start = probe_start_s(delay_s) + 1.0 / PROBE_HZ
    used = PROBE_PERIODS - 1
    window = (ts >= start) & (ts < start + used / PROBE_HZ)
    tc = (run.contact_ns - t0) / M.NS_PER_S
    idx = np.clip(np.searchsorted(tc, ts[window], side="right") - 1, 0, max(tc.size - 1, 0))
    in_contact = bool(tc.size and np.all(run.contact[idx]))
    out: dict[str, Any] = {"frequency_Hz": PROBE_HZ, "environment_impedance": {"stiffness_N_per_m": ze.real, "damping_Ns_per_m":
                                                     env.damping_Ns_per_m},
           "in_contact": in_contact, "displayed": None, "slave": None, "stiffness_ratio": None,
           "damping_ratio": None, "force_tracking_rms_N": None, "reason": None,
           "dissipated_J": {r: law.dissipated_J for r, law in laws.items()}}
    try:
        out["displayed"] = impedance_at(tm, run.master.force_N, run.master.position_m, PROBE_HZ, start, used,
                                        MIN_AMPLITUDE_M)
        out["slave"] = impedance_at(ts, run.slave.force_N, run.slave.position_m, PROBE_HZ, start, used)
    except ValueError as e:
        out["displayed"] = out["slave"] = None
        out["reason"] = f"no estimate: {e}"
        return out
    # ratios only against a positive reference (an obstacle without damping, or whose mass outweighs its
    # stiffness at the probe's frequency, has none: the absolute figures stay)
    out["stiffness_ratio"] = out["displayed"]["stiffness_N_per_m"] / ze.real if ze.real > 0.0 else None
    out["damping_ratio"] = (out["displayed"]["damping_Ns_per_m"] / env.damping_Ns_per_m
                            if env.damping_Ns_per_m > 0.0 else None)
    fh = np.interp(ts[window], tm, run.master.force_N)
    out["force_tracking_rms_N"] = float(np.sqrt(np.mean((fh - run.slave.force_N[window]) ** 2)))
    if not in_contact:
        out["reason"] = "the slave left the obstacle while probing"
    return out


def cell(model: Model, environment: str, grip: str, architecture: str, delay_s: float, *,
         hose_m: float | None = HOSE_M) -> dict:
    """One cell of the table: verdict (held contact), displayed impedance, force and free-motion tracking."""
    from pneu_sim.studies.rig_study import contact, scenario_run

    m = grip_model(model, grip)
    held = contact(m, environment, "exp", delay_s, architecture=architecture, hose_m=hose_m)
    shown = displayed_impedance(m, environment, delay_s, architecture=architecture, hose_m=hose_m)
    free = scenario_run(m, environment, delay_s, architecture=architecture, hose_m=hose_m)
    return {"environment": environment, "grip": grip, "architecture": architecture, "delay_s": delay_s,
            "hose_m": hose_m, "observed": held["observed"], "verdict": held["verdict"],
            "oscillation": {k: held[k] for k in ("phase", "signal", "kind", "frequency_Hz", "amplitude", "unit",
                                                 "growth_per_s")},
            "free_tracking_rms_mm": free["free_tracking_rms_mm"],
            "scenario_verdict": free["verdict"], **shown}


def cells(delays=DELAYS_S, architectures=ARCHITECTURES_COMPARED, environments=ENVIRONMENTS,
          grips=GRIPS) -> list[tuple[str, str, str, float]]:
    """The table's cells, ``(environment, grip, architecture, delay_s)``, in table order."""
    return [(e, g, a, d) for e in environments for g in grips for a in architectures for d in delays]


def table(model: Model, *, delays=DELAYS_S, architectures=ARCHITECTURES_COMPARED, environments=ENVIRONMENTS,
          grips=GRIPS, hose_m: float | None = HOSE_M, jobs: int | None = None,
          progress: Progress = _quiet) -> list[dict]:
    """Every cell (:func:`cell`), the longest delays first into the pool; rows in table order."""
    from pneu_sim.base.parallel import executor

    keys = cells(delays, architectures, environments, grips)
    with executor(jobs) as pool:
        futures = {k: pool.submit(cell, model, *k, hose_m=hose_m) for k in sorted(keys, key=lambda k: -k[3])}
        rows = []
        for k in keys:
            r = futures[k].result()
            progress(f"{k[0]}, {k[1]}, {k[2]}, {k[3]:g} s: {r['observed']}, "
                     f"k_d/Re Z_e {_fmt(r['stiffness_ratio'], '.3f')}")
            rows.append(r)
    return rows


def _fmt(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def markdown(rows: list[dict]) -> list[str]:
    """The table, one row per environment, grip and delay; a column group per architecture."""
    archs = list(dict.fromkeys(r["architecture"] for r in rows))
    head = "| environment, grip | delay (s) | " + " | ".join(
        f"{a}: verdict, k_d/Re Z_e, b_d/B_e, force RMS (N), free RMS (mm)" for a in archs) + " |"
    lines = [head, "|" + "---|" * (2 + len(archs))]
    by = {(r["environment"], r["grip"], r["delay_s"], r["architecture"]): r for r in rows}
    for env, grip, d in dict.fromkeys((r["environment"], r["grip"], r["delay_s"]) for r in rows):
        cells = []
        for a in archs:
            r = by.get((env, grip, d, a))
            if r is None:
                cells.append("")
                continue
            mark = "" if r["in_contact"] else " (left contact)"
            cells.append(f"{r['observed']}, {_fmt(r['stiffness_ratio'], '.3f')}, {_fmt(r['damping_ratio'], '.2f')}, "
                         f"{_fmt(r['force_tracking_rms_N'], '.3f')}, {_fmt(r['free_tracking_rms_mm'], '.4f')}{mark}")
        lines.append(f"| {env}, {grip} | {d:g} | " + " | ".join(cells) + " |")
    return lines


def _names(text: str, argument: str, known: tuple[str, ...]) -> tuple[str, ...]:
    values = tuple(v.strip() for v in text.split(",") if v.strip())
    bad = [v for v in values if v not in known]
    if not values or bad:
        raise ScenarioError(argument, f"unknown {', '.join(bad) or repr(text)}; choose from {', '.join(known)}")
    return values


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.displayed", description=__doc__.split("\n")[0])
    parser.add_argument("--delays", default=",".join(f"{d:g}" for d in DELAYS_S), help="one-way delays, s")
    parser.add_argument("--arch", default=",".join(ARCHITECTURES_COMPARED), help="architectures")
    parser.add_argument("--env", default=",".join(ENVIRONMENTS), help="environments (stiff, soft)")
    parser.add_argument("--grip", default=",".join(GRIPS), help="grips (hand, fingertip)")
    parser.add_argument("--hose", type=float, default=HOSE_M, help=f"hose length, m (default {HOSE_M:g})")
    parser.add_argument("--params-dir", default=None)
    parser.add_argument("--jobs", type=int, default=None, metavar="N", help="worker processes (default: one per CPU)")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    parser.add_argument("--plot", default=None, metavar="FILE.png", help="draw the figure")
    args = parser.parse_args(argv)
    from pneu_sim.config.loader import load_model
    from pneu_sim.model.rig import check_hose

    delays = tuple(parse_delays(args.delays))
    archs = _names(args.arch, "--arch", ARCHITECTURES.names)
    envs = _names(args.env, "--env", ENVIRONMENTS)
    grips = _names(args.grip, "--grip", GRIPS)
    why = check_hose(args.hose)
    if why:
        raise ScenarioError("--hose", why)
    if args.jobs is not None and args.jobs < 1:
        raise ScenarioError("--jobs", f"must be >= 1, got {args.jobs}")
    if args.plot:
        from pathlib import Path
        check_writable("--plot", Path(args.plot), ".png")
    model = load_model(args.params_dir)
    t0 = time.perf_counter()
    rows = table(model, delays=delays, architectures=archs, environments=envs, grips=grips, hose_m=args.hose,
                 jobs=args.jobs, progress=lambda s: print(f"[displayed] {s}", file=sys.stderr, flush=True))
    if args.plot:
        from pathlib import Path

        from pneu_sim.analysis.plots import plot_displayed
        plot_displayed(rows, Path(args.plot), title=f"Displayed impedance, rig model, {args.hose:g} m hoses, "
                                                     f"probed at {PROBE_HZ:g} Hz")
    if args.json:
        print(json.dumps(json_safe({"rows": rows, "elapsed_s": time.perf_counter() - t0}), indent=1,
                         allow_nan=False))
    else:
        print("\n".join(markdown(rows)))
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
