"""Paper reproduction report: scenario table, transparency, stability, each claim beside our figure.

``python -m pneu_sim.report [--out DIR] [--params-dir DIR]``

Runs, in process:

1. the paper's scenario table (stiff and soft; 0, 0.01 and 0.1 s; simulation
   gains; plus the experimental gains at 0.1 s), each drawn in the style of
   Fig. 8-11, with the metrics of :mod:`pneu_sim.analysis.metrics`;
2. the hybrid matrix identified on the simulator against Eq. (12) for the
   linearized plant and the paper's Eq. (13)/(15)
   (:mod:`pneu_sim.studies.transparency`);
3. Eq. (14)/(16): Nyquist plots, margins and the largest stable delay; the
   500 Hz sampled-data prediction against persistent-contact runs over delay
   and over C_f (:mod:`pneu_sim.studies.stability`);
4. "Beyond the paper" (:mod:`pneu_sim.studies.rig_study`): the rig model (hoses,
   friction, leakage, sensors) against the paper's rig failure, the stability
   boundary against hose length and friction level, what it would take, and
   the time-domain passivity controller (``tdpa``) beside ``4ch``;

and writes ``DIR/report.md`` with the figures (PNG) beside it and
``DIR/report.json`` with every number.  The directory is built under a
temporary name and renamed at the end: no partial report.  An existing
``DIR`` is replaced only if it is empty or a previous report (it carries the
marker file ``.pneu_report``); never the working directory or one holding it.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pneu_sim.analysis import metrics as M
from pneu_sim.base.cli import json_safe, run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.studies.rig_study import FINGERTIP_FAILURE_DELAY_S

TABLE = [(env, delay, "sim") for env in ("stiff", "soft") for delay in (0.0, 0.01, 0.1)] + [
    ("stiff", 0.1, "exp"), ("soft", 0.1, "exp")]
SWEEP_DELAYS = [0.0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5]
CF_GRID = [round(2.0 + 0.1 * i, 2) for i in range(17)]  # 2.0 ... 3.6 V/N
CF_SWEEP_DELAY_S = 0.1
H_CONFIGS = [("sim", 0.0), ("exp", 0.0), ("sim", 0.1), ("exp", 0.1)]


@dataclass(frozen=True)
class Claim:
    """One statement of the paper beside our figure."""

    source: str
    statement: str
    ours: str
    holds: str  # "yes", "no", "partly"
    why: str = ""


def _progress(step: str) -> None:
    print(f"[report] {step}", file=sys.stderr, flush=True)


def _scenarios(model: Model, out: Path) -> list[dict]:
    from pneu_sim.analysis.plots import plot_run
    from pneu_sim.config.scenario import Scenario
    from pneu_sim.studies.simulate import Simulation

    rows = []
    for env, delay, gains in TABLE:
        sc = Scenario(env, delay, gains=gains)
        sim = Simulation(sc, model)
        run = sim.run()
        m = M.compute(run)
        name = f"run_{env}_{delay:g}_{gains}.png"
        plot_run(run, out / name, title=f"{env}, delay {delay:g} s, {gains} gains (4-channel, 500 Hz)",
                 valve_cmd=sim.valve_cmd)
        rows.append({"environment": env, "delay_s": delay, "gains": gains, "figure": name, "metrics": m})
        _progress(f"scenario {env} {delay:g} s {gains} gains: {m['stability']['verdict']}")
    return rows


def _find(rows: list[dict], env: str, delay: float, gains: str = "sim") -> dict:
    return next(r["metrics"] for r in rows if (r["environment"], r["delay_s"], r["gains"]) == (env, delay, gains))


def _transparency(model: Model, out: Path) -> list:
    from pneu_sim.analysis.plots import plot_hybrid
    from pneu_sim.studies.transparency import BAND_HZ, ELEMENTS, compare

    cmps = []
    for gains, delay in H_CONFIGS:
        cmps.append(compare(model, gains, delay))
        _progress(f"hybrid matrix, {gains} gains, delay {delay:g} s")
    plot_hybrid([c for c in cmps if c.delay_s == 0.0], out / "hybrid_no_delay.png",
                title="Hybrid matrix without delay: identified on the simulator vs Eq. (12) and Eq. (13)",
                elements=ELEMENTS, band_Hz=BAND_HZ)
    plot_hybrid([c for c in cmps if c.delay_s > 0.0], out / "hybrid_delay_0.1.png",
                title="Hybrid matrix with a 0.1 s delay: identified vs Eq. (12) and Eq. (15)",
                elements=ELEMENTS, band_Hz=BAND_HZ)
    return cmps


STABILITY_CELL = {"architecture": "4ch", "grip": "eq17", "hose_slave_m": 0.0, "hose_master_m": 0.0, "plant": "paper"}
"""The axes the report's stability sweeps hold fixed (:mod:`pneu_sim.studies.sweep`): the paper's plant, no
hose, Eq. (17)'s hand, the 4-channel law."""


def _stability_point(params_dir: str | None, cell: dict) -> tuple[dict, float]:
    """One point of the report's stability sweeps: the sweep's cell (:func:`pneu_sim.studies.sweep.cell_point`)
    and its compute time, s."""
    from pneu_sim.studies.sweep import cell_point

    t = time.perf_counter()
    return cell_point(params_dir, cell), time.perf_counter() - t


def _stability_continuous(model: Model, env: str, gains: str) -> dict:
    """The continuous Eq. (14)/(16) of one environment and gain set: largest stable delay, roots, margins."""
    from pneu_sim.studies import stability as S

    return {"environment": env, "gains": gains,
            "largest_stable_delay_s": S.largest_stable_delay_continuous(model, env, gains),
            "largest_stable_delay_pade6_s": S.largest_stable_delay_continuous(model, env, gains, pade_order=6),
            "rhp_roots": {f"{d:g}": S.continuous_rhp_roots(model, env, gains, d) for d in (0.0, 0.01, 0.1)},
            "in_band_roots_0.1": [{"Hz": r.imag / (2 * math.pi), "growth_per_s": r.real}
                                  for r in S.rhp_roots_in_band(model, env, gains, 0.1)],
            "margins": [S.margins(model, env, gains, d) for d in (0.0, 0.01, 0.1)]}


DELAY_SWEEPS = [(env, gains) for env in ("stiff", "soft") for gains in ("sim", "exp")]
"""The report's four delay sweeps (environment, gain set), over :data:`SWEEP_DELAYS`."""


def _submit_stability(model: Model, params_dir: str | None, pool) -> dict:
    """The stability sweeps' points as cells of the sweep on the pool (one task each: 4 x 7 delays and
    2 x 17 C_f), and the continuous analyses; :func:`_stability` gathers them."""
    from pneu_sim.studies.sweep import SET_GAIN

    def cell(env: str, gains: str, delay: float, cf: float = SET_GAIN) -> dict:
        return {**STABILITY_CELL, "environment": env, "gains": gains, "delay_s": delay, "force_gain_V_per_N": cf}

    return {"delay": [(k, [pool.submit(_stability_point, params_dir, cell(*k, d)) for d in SWEEP_DELAYS])
                      for k in DELAY_SWEEPS],
            "cf": [(env, [pool.submit(_stability_point, params_dir, cell(env, "sim", CF_SWEEP_DELAY_S, cf))
                          for cf in CF_GRID]) for env in ("stiff", "soft")],
            "continuous": [pool.submit(_stability_continuous, model, *k) for k in DELAY_SWEEPS]}


def _stability(model: Model, submitted: dict, out: Path) -> dict:
    """The stability sweeps and the continuous analyses gathered (:func:`_submit_stability`), and their figures."""
    from pneu_sim.analysis.plots import plot_nyquist, plot_stability
    from pneu_sim.studies import stability as S

    res: dict = {"delay_sweeps": [], "cf_sweeps": [], "continuous": [], "sweep_cpu_s": 0.0}
    for ((env, gains), futs), cont in zip(submitted["delay"], submitted["continuous"]):
        points = [f.result() for f in futs]
        res["sweep_cpu_s"] += sum(t for _p, t in points)
        res["delay_sweeps"].append(S.delay_sweep_result(env, gains, SWEEP_DELAYS, [p for p, _t in points]))
        res["continuous"].append(cont.result())
        _progress(f"delay sweep {env}, {gains} gains")
    cy = model.gain_sets["sim"].position_gain_V_per_m
    for env, futs in submitted["cf"]:
        points = [f.result() for f in futs]
        res["sweep_cpu_s"] += sum(t for _p, t in points)
        res["cf_sweeps"].append(S.force_gain_sweep_result(model, env, CF_SWEEP_DELAY_S, cy, CF_GRID,
                                                          [p for p, _t in points]))
        _progress(f"C_f sweep {env}")
    curves = []
    for env in ("stiff", "soft"):
        curves += S.nyquist_curves(model, env, "sim", [0.0, 0.1])
    plot_nyquist(curves, out / "nyquist.png")
    plot_stability(res["delay_sweeps"], res["cf_sweeps"], out / "stability.png",
                   title="Stability in persistent contact: 500 Hz linear prediction vs the simulator")
    return res


def _beyond_figures(model: Model, out: Path) -> dict:
    """The figures of "Beyond the paper" that run their own scenarios (the fingertip pair, tdpa's energy and
    run); returns the energies read from the bag."""
    import tempfile as _tempfile

    from pneu_sim.analysis.bagdata import mode_timeline, passivity_observer
    from pneu_sim.analysis.plots import plot_contact_pair, plot_energy, plot_run
    from pneu_sim.config.scenario import Scenario
    from pneu_sim.studies import rig_study as R
    from pneu_sim.studies.simulate import Simulation, simulate
    from pneu_sim.studies.stability import contact_run

    res: dict = {}
    grip = R.with_grip(model)
    d = R.FINGERTIP_FAILURE_DELAY_S
    pair = [(f"{arch}, fingertip grip", contact_run(grip, "soft", "exp", d, architecture=arch, plant="rig",
                                                     hose_m=R.FAILURE_HOSE_M)[0]) for arch in ("4ch", "tdpa")]
    plot_contact_pair(pair, out / "beyond_grip_soft.png",
                      title=f"Rig model, 5 m hoses, soft obstacle, {d:g} s, fingertip grip: held in contact")
    sc = Scenario("stiff", 0.1, gains="exp", architecture="tdpa", plant="rig", hose_m=R.FAILURE_HOSE_M)
    tmp = Path(_tempfile.mkdtemp(prefix="beyond_bag_"))
    try:
        simulate(sc, model, tmp / "bag")
        series = []
        for role in ("master", "slave"):
            t, w = passivity_observer(tmp / "bag", role)
            tl = mode_timeline(tmp / "bag", role)
            ts = np.array([x[0] for x in tl], dtype=np.int64)
            diss = np.array([float(x[2].get("tdpa_dissipated_J", "0")) for x in tl])
            j = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, None)
            series.append((role, t / 1e9, w, diss[j]))
            res.setdefault("energy", {})[role] = {"min_observer_J": float(w.min()),
                                                 "dissipated_J": float(diss[-1]) if diss.size else 0.0}
        plot_energy(series, out / "beyond_tdpa_energy.png",
                    title="tdpa, stiff 0.1 s, rig model, 5 m hoses: passivity observers and dissipated energy "
                          "(read from the bag)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    sim = Simulation(sc, model)
    data = sim.run()
    plot_run(data, out / "beyond_tdpa_stiff_0.1.png", title="tdpa, stiff, 0.1 s, exp gains, rig model, 5 m hoses",
             valve_cmd=sim.valve_cmd)
    return res


def _beyond(study: dict, hybrid: list, energy: dict, out: Path) -> dict:
    """Section "Beyond the paper": :func:`pneu_sim.studies.rig_study.study`, the hybrid matrices, and its figures."""
    from pneu_sim.analysis.plots import plot_boundary, plot_controllers
    from pneu_sim.studies import rig_study as R

    res = dict(study)
    res["hybrid"] = R.hybrid_summary(hybrid)
    plot_boundary(res["boundary"], res["force_gain_boundary"], out / "beyond_boundary.png",
                  title="Stability boundary of the rig model in persistent contact (4ch, experimental gains)")
    plot_controllers(res["controllers"], out / "beyond_controllers.png",
                     title="4ch (solid) and tdpa (dashed), rig model, experimental gains: the task's metrics")
    res.update(energy)
    return res


def _beyond_markdown(bz: dict, model: Model) -> list[str]:
    from pneu_sim.studies import rig_study as R

    L = ["## Beyond the paper\n"]
    L.append("What the real rig adds, each value with its source in `params/rig.yaml` and "
             "`params/lines.yaml`: hoses between the valves outside the MRI room and the cylinders (segmented lumped "
             "line with frequency-dependent wall friction and heat exchange, checked against the exact laminar line), "
             "LuGre friction with pre-sliding, clearance leakage across the piston and to atmosphere, the "
             "servovalve's spool lag, "
             "and the sensors the controller reads (LVDT noise and 16-bit quantization, velocity by filtered "
             "differentiation, force noise and offset). `--plant rig` switches the last four on, `--hose L_M` "
             "sets both sides' hoses (`--hose-slave L_M` the slave's only, as beside an MRI room). A run is "
             "*unstable* in persistent contact (slave held on the obstacle, "
             "`stability.contact_run`) when the stability classifier (`pneu_sim.analysis.oscillation`) finds a sustained "
             "oscillation on any of both sides' signals (position, force, chamber pressures, valve command).\n")
    L.append("### The paper's rig failure\n")
    L.append("`simulate ENV DELAY --gains exp --plant rig --hose 5` (4ch), and the same settings held in contact:\n")
    L.append("| env | delay (s) | verdict of the scenario (worst phase) | held in contact | mean f_e (N) |")
    L.append("| --- | --- | --- | --- | --- |")
    for r in bz["failure"]["rows"]:
        L.append(f"| {r['environment']} | {r['delay_s']:g} | {_scenario_verdict(r['scenario'])} | "
                 f"{r['contact']['observed']} ({M.oscillation_text(r['contact'])}) | "
                 f"{_fmt(r['scenario']['contact_force_mean_N'], '.1f')} |")
    L.append(f"\nReproduced with the rig's plausible values and the paper's hand: **"
             f"{'yes' if bz['failure']['reproduced'] else 'no'}**. Which effect does what, held in contact "
             "(spectral radius of the linear model beside it; the linear model has the hoses, the leakage and "
             "the valve's lag, not the friction nor the sensors):\n")
    L.append("| env | plant | 0 s | 0.1 s |")
    L.append("| --- | --- | --- | --- |")
    for r in bz["effects"]:
        cells = [f"{c['observed']} ({M.oscillation_text(c)}; radius {c['spectral_radius']:.4f}"
                 f"{'' if r['linear_model_covers'] else ', not modelled'})" for c in r["cells"]]
        L.append(f"| {r['environment']} | {r['effect']} | " + " | ".join(cells) + " |")
    L.append("\n" + _effects_prose(bz["effects"]) + "\n")
    L.append("### The stability boundary\n")
    L.append("| env | hose (m) | friction (x rig.yaml) | held in contact at " +
             ", ".join(f"{d:g}" for d in bz["boundary"][0]["delays_s"]) + " s | largest stable delay: simulator | linear model |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for r in bz["boundary"]:
        L.append(f"| {r['environment']} | {r['hose_m']:g} | {r['friction']:g} | {', '.join(r['observed'])} | "
                 f"{_fmt(r['largest_stable_s'], 'g')} | {_fmt(r['largest_stable_linear_s'], 'g')} |")
    L.append("\n(n/a: unstable already at 0 s; the grid's largest delay means stable over the whole grid.)  "
             + _boundary_prose(bz["boundary"]) + " In C_f:\n")
    L.append("| hose (m) | largest stable C_f, linear model (V/N) | simulator, largest stable of the grid (V/N) |")
    L.append("| --- | --- | --- |")
    for r in bz["force_gain_boundary"]:
        lin = ", ".join(f"{_fmt(v, '.2f')} at {k} s" for k, v in r["critical_linear_V_per_N"].items())
        obs = ", ".join(f"{_fmt(v, 'g')} at {k} s" for k, v in r["largest_stable_observed_V_per_N"].items())
        L.append(f"| {r['hose_m']:g} | {lin} | {obs} |")
    hosed = [v for r in bz["force_gain_boundary"] if r["hose_m"] > 0
             for v in r["critical_linear_V_per_N"].values() if v is not None and math.isfinite(v)]
    grid = bz["force_gain_boundary"][0]["force_gains_V_per_N"]
    if hosed:
        L.append(f"\nWith hoses the linear model's critical C_f is {min(hosed):.2f}-{max(hosed):.2f} V/N whatever the "
                 "delay: the paper's other remark on its rig, which had to lower C_f to 0.5 V/N (and C_y to 500 V/m) "
                 "because the simulation gains made it unstable. Without hose it is the valve's (next section). ")
    L.append(f"The simulator's column is the largest C_f of the grid ({', '.join(f'{g:g}' for g in grid)} V/N) held "
             "in contact without a sustained oscillation (n/a: none of them).\n")
    L.append("![beyond_boundary.png](beyond_boundary.png)\n")
    L.extend(_valve_markdown(bz["valve"]))
    L.extend(_mechanisms_markdown())
    L.append("### What it would take\n")
    op = bz["operator"]
    L.append("In the linear model the delayed 4ch loop loses damping as the delay grows (spectral radius towards 1 "
             "from below), and the delay alone takes it over 1 for no friction, leakage, hose or sensor value tried "
             "(the hoses put it over at 0 s already). The one parameter "
             "found that moves it over the edge while 0 s stays stable is the operator's grip (Eq. 17's B_h, K_h; "
             "linear model, rig leakage, no hose):\n")
    L.append("| env | B_h (N s/m) | K_h (N/m) | radius at " + " / ".join(f"{d:g}" for d in op["delays_s"])
             + " s | simulator |")
    L.append("| --- | --- | --- | --- | --- |")
    for r in op["rows"]:
        L.append(f"| {r['environment']} | {r['damping_Ns_per_m']:g} | {r['stiffness_N_per_m']:g} | "
                 + " / ".join(f"{x:.4f}" for x in r["spectral_radius"]) + " | "
                 + (", ".join(r["simulator"]) if "simulator" in r else "") + " |")
    g = R.FINGERTIP
    L.append(f"\nWith a light fingertip grip ({g['stiffness_N_per_m']:g} N/m, {g['damping_Ns_per_m']:g} N s/m, "
             f"{1e3 * g['mass_kg']:g} g: the order of the fingertip impedance measured by Hajian and Howe, "
             "J. Biomech. Eng. 1997) instead of the paper's hand (2000 N/m, 50 N s/m, 0.7 kg), held in contact; "
             + _grip_prose(bz["grip"]) + "\n")
    L.append("| env | hose (m) | delay (s) | linear radius (4ch) | 4ch | tdpa |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for r in bz["grip"]:
        L.append(f"| {r['environment']} | {r['hose_m']:g} | {r['delay_s']:g} | {r['spectral_radius']:.4f} | "
                 f"{r['4ch']['observed']} ({M.oscillation_text(r['4ch'])}) | "
                 f"{r['tdpa']['observed']} ({M.oscillation_text(r['tdpa'])}) |")
    L.append("\n![beyond_grip_soft.png](beyond_grip_soft.png)\n")
    L.append("### A delay-robust controller: time-domain passivity (`--arch tdpa`)\n")
    L.append("Passivity observer and controller at each side (Hannaford and Ryu 2002; Ryu, Kwon and Hannaford "
             "2004), energies exchanged with the samples in the time-delay-power-network form (Ryu, Artigas and "
             "Preusche 2010; Artigas et al. 2011), one pair per side for the 4-channel structure (Rebelo and "
             "Schiele 2015). The ports are the physical interactions, where the sensors measure a force and a velocity "
             "(-f_h v_m at the master, f_e v_s at the slave: the 4ch law's force channels carry measured forces, so "
             "the network is the whole teleoperator between the hand and the environment); the damper acts on the "
             "local force loops' references, below v_min = 10 times the velocity estimate's noise it does not act, "
             "what enters at a port is the other side's at once (the network as published; `tdpa-er`, in the "
             "displayed-impedance table, keeps it for tau_r to cover output at the same port), and the damper rises "
             "with a 10 ms lag, "
             "stepping to a deficit that outlives 5 lags (`pneu_sim/control/tdpa.py`). Rig model, experimental gains, the "
             "whole scenario (approach, press, "
             "release) and the persistent-contact verdict:\n")
    L.append("| env | hose (m) | delay (s) | arch | verdict | held in contact | free tracking RMS (mm) | "
             "free peak f_h (N) | contact f_h-f_e RMS (N) | mean f_e (N) | contact tracking RMS (mm) | "
             "drift after release (mm) | dissipated m / s (J) |")
    L.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in bz["controllers"]:
        sc = r["scenario"]
        dis = sc["dissipated_J"]
        d_txt = "" if dis["master"] is None else f"{dis['master']:.3f} / {dis['slave']:.3f}"
        L.append(f"| {r['environment']} | {r['hose_m']:g} | {r['delay_s']:g} | {r['architecture']} | {_scenario_verdict(sc)} | "
                 f"{r['contact']['observed']} | {_fmt(sc['free_tracking_rms_mm'], '.3f')} | "
                 f"{_fmt(sc['free_force_peak_N'], '.2f')} | {_fmt(sc['contact_force_rms_N'], '.2f')} | "
                 f"{_fmt(sc['contact_force_mean_N'], '.1f')} | {_fmt(sc['contact_tracking_rms_mm'], '.2f')} | "
                 f"{sc['drift_mm']:.3f} | {d_txt} |")
    sm = bz["summary"]
    L.append(f"\nStable (scenario and held in contact) in {sm['tdpa']['stable']} of {sm['tdpa']['cells']} cells "
             f"for tdpa, {sm['4ch']['stable']} of {sm['4ch']['cells']} for 4ch; the task done (contact reached, "
             f"mean contact force within 50 % of 4ch's at 0 s without hose, released) in {sm['tdpa']['task_done']} "
             f"and {sm['4ch']['task_done']}. With jitter ({R.ROBUST_JITTER_S:g} s) and loss ({R.ROBUST_LOSS:g}):\n")
    L.append("| env | arch | delay (s) | hose (m) | verdict | held in contact | mean f_e (N) | contact f_h-f_e RMS (N) |")
    L.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in bz["robustness"]:
        L.append(f"| {r['environment']} | {r['architecture']} | {r['delay_s']:g} | {r['hose_m']:g} | "
                 f"{_scenario_verdict(r['scenario'])} | {r['contact']['observed']} | "
                 f"{_fmt(r['scenario']['contact_force_mean_N'], '.1f')} | {_fmt(r['scenario']['contact_force_rms_N'], '.2f')} |")
    L.append("\nWhat it costs, the hybrid matrix (paper plant, experimental gains; median |h_ij| over the lines up "
             "to 2 Hz, identified on the simulator as in the transparency section):\n")
    L.append("| arch | delay (s) | h11 (N/m) | h12 | h21 | h22 (m/N) |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for r in bz["hybrid"]:
        L.append(f"| {r['architecture']} | {r['delay_s']:g} | {r['h11_abs']:.1f} | {r['h12_abs']:.3f} | "
                 f"{r['h21_abs']:.3f} | {r['h22_abs']:.2e} |")
    en = bz.get("energy", {})
    if en:
        L.append("\nThe energy each passivity controller dissipated is on the sides' status (`tdpa_dissipated_J`, with "
                 "the observer `tdpa_observer_J`), and the observers' energies travel with every sample as a second "
                 "joint of the JointState, so the bag holds W at every period: stiff, 0.1 s, 5 m hoses: "
                 + "; ".join(f"{role} dissipated {v['dissipated_J']:.3f} J, lowest W {1e3 * v['min_observer_J']:.3f} mJ"
                             for role, v in en.items()) + ".\n")
    L.append("![beyond_controllers.png](beyond_controllers.png)\n")
    L.append("![beyond_tdpa_energy.png](beyond_tdpa_energy.png)\n")
    L.append("![beyond_tdpa_stiff_0.1.png](beyond_tdpa_stiff_0.1.png)\n")
    L.append(f"The section's simulations took {bz['elapsed_s']:.0f} s.\n")
    return L


def _fmt(x, f=".3g") -> str:
    return "n/a" if x is None else format(x, f)


def _scenario_verdict(sc: dict) -> str:
    """``oscillating (end: 2.0 Hz, 0.164 kPa (slave.pressure_n))``, or just the verdict when stable."""
    return sc["verdict"] if sc["verdict"] == "stable" else f"{sc['verdict']} ({sc['phase']}: {sc['oscillation']})"


def _cell_list(items: list[str]) -> str:
    return "; ".join(items) if items else "none"


def _valve_markdown(rows: list[dict]) -> list[str]:
    """The valve's dynamics against the C_f boundary (:func:`pneu_sim.studies.rig_study.valve_effect`)."""
    delays = list(rows[0]["critical_linear_V_per_N"])
    obs = list(rows[0]["largest_stable_observed_V_per_N"])
    L = ["### The valve's dynamics\n",
         "The rig model's servovalve lags its command (`params/rig.yaml` `valve_dynamics`, `pneu_sim/model/spool.py`: a "
         "first-order lag, slower to open than to close, solved exactly inside each substep), and a board may "
         "add a one-period I/O delay (off in the rig model). How they move the largest stable C_f (4ch, rig "
         "model, C_y of the experimental gains, held on the stiff obstacle; the linear model takes the lag as "
         "linear with its opening time constant, so the lag's two rows bracket it):\n",
         "| valve | hose (m) | largest stable C_f, linear model (V/N) | simulator: largest stable, first unstable "
         "of the grid (V/N) |",
         "| --- | --- | --- | --- |"]
    for r in rows:
        lin = ", ".join(f"{_fmt(r['critical_linear_V_per_N'][d], '.2f')} at {d} s" for d in delays)
        grid = r["force_gains_V_per_N"]
        cells = []
        for d in obs:
            v = r["observed"][d]
            first = next((g for g, x in zip(grid, v) if x != "stable"), None)
            cells.append(f"{_fmt(r['largest_stable_observed_V_per_N'][d], 'g')}, {_fmt(first, 'g')} at {d} s")
        L.append(f"| {r['valve']} | {r['hose_m']:g} | {lin} | {'; '.join(cells)} |")
    L.append("\n(inf: stable up to the bisection's 4 V/N; n/a for the first unstable: none on the grid, "
             f"{', '.join(f'{g:g}' for g in rows[0]['force_gains_V_per_N'])} V/N.)\n")
    return L


def _mechanisms_markdown() -> list[str]:
    """The mechanism table of :mod:`pneu_sim.analysis.diagnose`, and how to ask it about a bag."""
    from pneu_sim.analysis.diagnose import MECHANISMS

    L = ["### Which mechanism a bag shows\n",
         "`python -m pneu_sim.rig_study --diagnose BAG --hose-slave 5` reads a bag (the real rig's, recorded by "
         "the slave node beside the MRI room, or a simulated one), runs the stability classifier on it and names "
         "the mechanism of its worst oscillation from its frequency, the side that carries it and the signals "
         "(the bag gives the rate and the delay; the hoses are the installation's). The signatures, checked in "
         "this order (`c` = 343 m/s, `L` a side's hose, `T_d` the one-way delay, `f_s` the rate):\n",
         "| mechanism | frequency signature | carried by |", "| --- | --- | --- |"]
    for m in MECHANISMS:
        L.append(f"| {m.name} | {m.signature} | {m.carriers} |")
    L.append("\nA simulated bag of each is named right (tests/pneu_sim/test_sim_diagnose.py): the paper plant's "
             "250 Hz chatter (simulation gains, 0 s), the 5 m hoses' 27 Hz ring (both sides) and 91 Hz higher "
             "standing wave (slave only, as the linear model predicts), a fingertip grip's 2.6 Hz delayed-loop "
             "mode at 0.1 s, and stick-slip with ten times the rig's friction.\n")
    return L


def _effects_prose(effects: list[dict]) -> str:
    """What the effects table shows, from its cells: which effects are unstable at 0 s already, which only
    with the delay, each with its oscillation."""
    at0, delay_only = [], []
    for r in effects:
        c0, c1 = r["cells"][0], r["cells"][-1]
        if c0["observed"] == "unstable":
            at0.append(f"{r['effect']}, {r['environment']} ({M.oscillation_text(c0)})")
        elif c1["observed"] == "unstable":
            delay_only.append(f"{r['effect']}, {r['environment']} ({M.oscillation_text(c1)})")
    return (f"Unstable at 0 s already: {_cell_list(at0)}. Unstable with the delay ({effects[0]['cells'][-1]['delay_s']:g} s) "
            f"and not without: {_cell_list(delay_only)}. Each verdict comes with its oscillation's size, "
            "to weigh against the signal's range (a chamber at 300-400 kPa, a valve at +-10 V).")


def _boundary_prose(boundary: list[dict]) -> str:
    """Where the simulator's verdict is not monotone in the delay, and how far it is from the linear model."""
    odd = [r for r in boundary
           if any(a == "unstable" and b == "stable" for a, b in zip(r["observed"], r["observed"][1:]))]
    differ = [r for r in boundary if r["largest_stable_s"] != r["largest_stable_linear_s"]]
    txt = (f"The simulator and the linear model (hoses, leakage and the valve's lag, no friction) give the same "
           f"largest stable delay "
           f"in {len(boundary) - len(differ)} of {len(boundary)} rows.")
    if odd:
        cells = [f"{r['environment']}, {r['hose_m']:g} m, friction x{r['friction']:g}: "
                 + ", ".join(o for o, v in zip(r["oscillation"], r["observed"]) if v == "unstable")
                 for r in odd]
        txt += (f" In {len(odd)} rows the verdict is not monotone in the delay (unstable at one delay, stable at a "
                f"larger one), so it is no boundary in the delay: {_cell_list(cells)}.")
    return txt


def _grip_prose(grip: list[dict]) -> str:
    """Where 4ch fails with the delay and not without it, and what tdpa does there."""
    zero = {(r["environment"], r["hose_m"]): r["4ch"]["observed"] for r in grip if r["delay_s"] == 0.0}
    fails = [r for r in grip if r["delay_s"] > 0 and r["4ch"]["observed"] == "unstable"
             and zero.get((r["environment"], r["hose_m"])) == "stable"]
    cells = [f"{r['environment']}, {r['hose_m']:g} m, {r['delay_s']:g} s: 4ch {M.oscillation_text(r['4ch'])}, "
             f"tdpa {r['tdpa']['observed']}" for r in fails]
    return (f"4ch fails with the delay where it is stable without it in {len(fails)} cells ({_cell_list(cells)}):")


def _phases_text(st: dict) -> str:
    """``free stable, contact oscillating (250.0 Hz, 8.08 V (master.valve)), end stable``."""
    out = []
    for name, p in st["phases"].items():
        v = p["verdict"] or "not judged"
        out.append(f"{name} {v}" + (f" ({M.oscillation_text(p)})" if v in ("settling", "oscillating") else ""))
    return ", ".join(out)


def _holds_by_phase(sts) -> str:
    """``yes`` when no phase of any run is sustained; ``partly`` when only contact is; else ``no``."""
    bad = {name for st in sts for name, p in st["phases"].items() if p["verdict"] in ("oscillating", "diverged")}
    return "yes" if not bad else ("partly" if bad == {"contact"} else "no")


def _why_contact(sts: dict, stab: dict) -> str:
    """Why a contact phase oscillates, from the oscillation's frequency and the stability section's figures."""
    why = []
    for env, st in sts.items():
        p = st["phases"].get("contact")
        if p is None or p["verdict"] != "oscillating":
            continue
        f = p["frequency_Hz"]
        if f is not None and f > 200.0:
            cf = next((sw for sw in stab["cf_sweeps"] if sw["environment"] == env), None)
            crit = "" if cf is None else f" (critical {_fmt(cf['predicted_critical_V_per_N'], '.2f')} V/N)"
            why.append(f"{env}: the {f:.0f} Hz chatter of the 500 Hz loop in contact, C_f above its critical "
                       f"gain{crit}; sustained, not diverging")
        elif f is not None:
            why.append(f"{env}: a {f:.1f} Hz mode of the delayed loop while the slave is on the obstacle")
        elif p.get("kind") == "irregular":
            why.append(f"{env}: irregular motion in contact ({M.oscillation_text(p)}): the slave bouncing off the "
                       "obstacle, the limit cycle of the unilateral contact (stability section)")
    return "; ".join(why) + ("; free motion and the end at rest" if why else "")


def _claims(rows: list[dict], cmps: list, stab: dict, model: Model, beyond: dict | None = None) -> list[Claim]:
    """Each statement of the paper with our figure; every verdict is computed from this run's numbers."""
    c = []
    ok = ("stable", "settling")
    st0 = {env: _find(rows, env, 0.0)["stability"] for env in ("stiff", "soft")}
    v0 = {env: st["verdict"] for env, st in st0.items()}
    h0 = _holds_by_phase(st0.values())
    c.append(Claim("§II-D, Fig. 8-9", "Without delay the system is stable with both environments",
                   "; ".join(f"{env}: {_phases_text(st)}" for env, st in st0.items()), h0,
                   "" if h0 == "yes" else _why_contact(st0, stab)))
    fp = max(_find(rows, env, 0.0)["free_force_peak_N"] for env in ("stiff", "soft"))
    c.append(Claim("§II-D", "In free motion the operator furnishes a very small effort (±1 N)",
                   f"peak |f_h| in free motion {fp:.2f} N", "yes" if fp <= 1.5 else "no",
                   "smaller than the paper's: our valve stand-in and K_F-corrected C_5, C_6" if fp < 0.5 else ""))
    ft = max(_find(rows, env, 0.0)["free_tracking_rms_mm"] for env in ("stiff", "soft"))
    c.append(Claim("§II-D", "The slave follows the master correctly in free motion",
                   f"free-motion y_m - y_s RMS {ft:.3f} mm", "yes" if ft < 1.0 else "no"))
    ct = max(_find(rows, env, 0.0)["contact_tracking_rms_mm"] for env in ("stiff", "soft"))
    c.append(Claim("§II-D", "A small position error may be visible in contact",
                   f"contact y_m - y_s RMS {ct:.2f} mm", "yes" if ct < 5.0 else "no"))
    stiff_cf = next(sw for sw in stab["cf_sweeps"] if sw["environment"] == "stiff")
    crit = stiff_cf["predicted_critical_V_per_N"]
    cf_sim = model.gain_sets["sim"].force_gain_V_per_N
    ratio = max(_find(rows, env, 0.0)["contact_force_rms_N"] / _find(rows, env, 0.0)["contact_force_mean_N"]
                for env in ("stiff", "soft"))
    bounded = all(v != "diverged" for v in v0.values())
    c.append(Claim("§II-D", "The force faithfully tracks that of the master while touching the obstacle",
                   f"f_h - f_e RMS in contact / mean f_e: up to {100 * ratio:.0f} % (0 delay)",
                   "yes" if ratio < 0.1 else ("partly" if bounded else "no"),
                   "" if ratio < 0.1 else (f"bounded, but a 250 Hz chatter: C_f = {cf_sim:g} V/N is above the critical "
                                           f"{_fmt(crit, '.2f')} V/N of the 500 Hz loop in contact")))
    m10 = _find(rows, "stiff", 0.01)["stability"]
    ok10 = m10["hf_peak_Hz"] is not None and 5.0 <= m10["hf_peak_Hz"] <= 15.0 and m10["hf_position_rms_mm"] < 1.0
    c.append(Claim("§II-D, Fig. 10", "At 10 ms, signals are disturbed by small oscillations of 10 Hz",
                   f"HF content of y_s {m10['hf_position_rms_mm']:.3f} mm RMS, peak at {_fmt(m10['hf_peak_Hz'], '.1f')} Hz "
                   "(stiff)", "yes" if ok10 else "no"))
    t0 = _find(rows, "stiff", 0.0)["free_tracking_rms_mm"]
    t100 = _find(rows, "stiff", 0.1)["free_tracking_rms_mm"]
    f100 = _find(rows, "stiff", 0.1)["contact_force_rms_N"]
    c.append(Claim("§II-D, Fig. 11", "At 100 ms, position and force tracking are quite degraded",
                   f"free tracking RMS {t100:.3f} mm (vs {t0:.3f} mm at 0 s); contact f_h - f_e RMS {f100:.2f} N",
                   "yes" if t100 > 3 * t0 else "no"))
    s100 = _find(rows, "stiff", 0.1)
    start_bad = s100["start_tracking_rms_mm"] > 2.0 * s100["free_tracking_rms_mm"]
    c.append(Claim("§II-D, Fig. 11", "At 100 ms, a transient of about one second at start with bad tracking",
                   f"y_m - y_s RMS over the first second {s100['start_tracking_rms_mm']:.3f} mm, over free motion "
                   f"{s100['free_tracking_rms_mm']:.3f} mm", "yes" if start_bad else "no",
                   "" if start_bad else "both sides start at rest with the delay lines holding the rest state: "
                   "nothing to recover from"))
    st100 = {env: _find(rows, env, 0.1)["stability"] for env in ("stiff", "soft")}
    h100 = _holds_by_phase(st100.values())
    c.append(Claim("§II-D", "No instability in simulation in this range of delays (paper's scenario)",
                   "at 0.1 s: " + "; ".join(f"{env}: {_phases_text(st)}" for env, st in st100.items()), h100,
                   "" if h100 == "yes" else _why_contact(st100, stab)))
    vexp = [_find(rows, env, 0.1, "exp")["stability"]["verdict"] for env in ("stiff", "soft")]
    exp_sweeps = [sw for sw in stab["delay_sweeps"] if sw["gains"] == "exp"]
    exp_unstable = any(v not in ok for v in vexp)
    pred = [sw["predicted_boundary_s"] for sw in exp_sweeps]
    lin = ("linear model stable over the whole sweep (to " + f"{max(sw['delays_s'][-1] for sw in exp_sweeps):g} s)"
           if all(p is None for p in pred) else "linear model unstable from " + ", ".join(_fmt(p, "g") for p in pred) + " s")
    if beyond is None:
        c.append(Claim("§II-E, Fig. 14", "With the experimental gains and 100 ms, contact (even soft) is unstable on the rig",
                       f"simulator at 0.1 s: stiff {vexp[0]}, soft {vexp[1]}; {lin}", "yes" if exp_unstable else "no",
                       "" if exp_unstable else "not reproduced: the paper blames friction and leakage that neither its "
                       "model nor ours has"))
    else:
        grip = beyond["grip"]
        fails = [r for r in grip if r["delay_s"] == 0.1 and r["4ch"]["observed"] == "unstable"]
        later = [r for r in grip if r["delay_s"] > 0.1 and r["4ch"]["observed"] == "unstable"]
        zero_ok = all(r["4ch"]["observed"] == "stable" for r in grip if r["delay_s"] == 0.0)
        plausible = beyond["failure"]["reproduced"]
        holds = "yes" if plausible else ("partly" if fails and zero_ok else "no")

        def where(rows: list[dict]) -> str:
            return ", ".join(f"{r['environment']} with {r['hose_m']:g} m hoses at {r['delay_s']:g} s"
                             for r in rows) or "nowhere"
        c.append(Claim("§II-E, Fig. 14", "With the experimental gains and 100 ms, contact (even soft) is unstable on the rig",
                       f"paper model at 0.1 s: stiff {vexp[0]}, soft {vexp[1]}; {lin}. Rig model (friction, leakage, "
                       f"sensors, 5 m hoses) with the paper's hand: {'unstable' if plausible else 'stable'} held in "
                       f"contact; with a fingertip grip: unstable at 0.1 s {where(fails)}, at longer delays "
                       f"{where(later)}; stable at 0 s: {'yes' if zero_ok else 'no'}", holds,
                       "" if holds == "yes" else "friction, leakage, hoses and sensor noise at plausible values do not "
                       "make the delay matter; a light operator grip does"
                       + ("" if fails else ", past 0.1 s") + " (see Beyond the paper)"))
    free0 = next(x for x in cmps if x.gains == "sim" and x.delay_s == 0.0)
    f = free0.identified.frequencies_Hz
    low = f <= 2.0
    h12, h21, h22 = (free0.identified.element(n) for n in ("h12", "h21", "h22"))
    h11_err = np.abs(free0.identified.element("h11") / free0.ideal.element("h11") - 1)
    e13 = np.max(np.abs(h12[low] - 1)) < 0.05 and np.max(np.abs(h21[low] + 1)) < 0.05 and np.max(h11_err[low]) < 0.1
    c.append(Claim("Eq. (13)", "h11 = Z_s/C_f, h12 = 1, h21 = -1, h22 = 0 (sim gains, no delay)",
                   f"identified up to 2 Hz: max |h12 - 1| {np.max(np.abs(h12[low] - 1)):.3f}, "
                   f"max |h21 + 1| {np.max(np.abs(h21[low] + 1)):.3f}, max |h22| {np.max(np.abs(h22[low])):.2g} m/N, "
                   f"h11 within {100 * np.max(h11_err[low]):.1f} % of Z_s/C_f; at 20 Hz |h12| {abs(h12[-1]):.2f}",
                   "yes" if e13 else "no", "up to 2 Hz; above a few Hz the valve dynamics and the 500 Hz hold show"))
    d01 = next(x for x in cmps if x.gains == "exp" and x.delay_s == 0.1)
    a12 = np.abs(d01.identified.element("h12"))
    dense = np.abs(d01.linear_dense.element("h12"))
    i, j = int(np.argmax(a12)), int(np.argmax(dense))
    e15 = np.max(np.abs(a12 - 1)) < 0.1
    c.append(Claim("Eq. (15)", "With delay, ideally h12 = e^{-sT_d}, h21 = -e^{-sT_d} (|h| = 1)",
                   f"exp gains, 0.1 s: identified |h12| up to {a12[i]:.1f} (line at {d01.identified.frequencies_Hz[i]:.1f} Hz); "
                   f"Eq. (12) peaks at {dense[j]:.0f} at {d01.linear_dense.frequencies_Hz[j]:.2f} Hz; at low frequency "
                   "h12 = 1/cos(ωT_d)", "yes" if e15 else "no",
                   "" if e15 else "Eq. (15) is the ideal, not what this 4-channel law gives: its delayed position "
                   "loops resonate near 1/(4 T_d)"))
    cont = next(x for x in stab["continuous"] if x["environment"] == "stiff" and x["gains"] == "sim")
    sw0 = next(sw for sw in stab["delay_sweeps"] if sw["gains"] == "sim" and sw["environment"] == "stiff")
    rad0 = sw0["rows"][0]["spectral_radius"]
    cont_ok = cont["rhp_roots"]["0"] == 0
    c.append(Claim("Eq. (14)", "Without delay L(s) has no right-half-plane zeros: the closed loop is stable",
                   f"right-half-plane roots of 1 + L: {cont['rhp_roots']['0']}; 500 Hz sampled-data model of the "
                   f"law (sim gains, stiff): spectral radius {rad0:.3f}",
                   "yes" if cont_ok and rad0 < 1 else ("partly" if cont_ok else "no"),
                   "" if rad0 < 1 else "true of the continuous model; sampled at 500 Hz the sim gains' force loop is "
                   "unstable (250 Hz), bounded by the valve's saturation"))
    band = cont["in_band_roots_0.1"]
    c.append(Claim("Eq. (16)", "With delay the closed loop could be unstable depending on Z_h, Z_m, Z_e and T_d",
                   f"Eq. (16) at 0.1 s (stiff, sim gains): {cont['rhp_roots']['0.1']} right-half-plane roots, "
                   f"{len(band)} below 250 Hz (lowest {band[0]['Hz']:.1f} Hz, growing {band[0]['growth_per_s']:.0f}/s)"
                   if band else f"Eq. (16) at 0.1 s: {cont['rhp_roots']['0.1']} right-half-plane roots",
                   "yes" if cont["rhp_roots"]["0.1"] > 0 else "no",
                   "of Eq. (16), yes, beyond microseconds; but Eq. (16) is the loop of the ideal H. The sampled-data "
                   "model of the implemented law (with its C_y channels) is stable at every delay with the exp gains, "
                   "and so is the simulator: its boundary is in C_f, not in T_d"))
    return c


def _markdown(rows, cmps, stab, claims, model: Model, elapsed_s: float) -> str:
    L = []
    L.append("# Paper reproduction report\n")
    L.append(f"Generated by `python -m pneu_sim.report` in {elapsed_s:.0f} s; parameters from `{model.source}`; "
             f"controller {1e9 / model.period_ns:g} Hz, {model.substeps} RK4 substeps per period. Every number is "
             "computed in this run; `report.json` holds them all.\n")
    L.append("## Claims\n")
    L.append("| source | the paper says | our figure | holds | why |")
    L.append("| --- | --- | --- | --- | --- |")
    for cl in claims:
        cells = [x.replace("|", "\\|") for x in (cl.source, cl.statement, cl.ours, cl.why)]
        L.append(f"| {cells[0]} | {cells[1]} | {cells[2]} | **{cl.holds}** | {cells[3]} |")
    L.append("\n## Scenario table (10 s, seed 0, 4-channel)\n")
    L.append("| env | delay (s) | gains | verdict (worst phase: its oscillation) | free tracking RMS (mm) | "
             "free peak f_h (N) | contact f_h-f_e RMS (N) "
             "| mean f_e (N) | contact tracking RMS (mm) | HF y_s RMS (mm) | HF peak (Hz) | figure |")
    L.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        m, st = r["metrics"], r["metrics"]["stability"]
        osc = "" if st["verdict"] == "stable" else f" ({st['phase']}: {M.oscillation_text(M.observation(st))})"
        L.append(f"| {r['environment']} | {r['delay_s']:g} | {r['gains']} | {st['verdict']}{osc} | "
                 f"{_fmt(m['free_tracking_rms_mm'], '.3f')} | {_fmt(m['free_force_peak_N'], '.2f')} | "
                 f"{_fmt(m['contact_force_rms_N'], '.2f')} | {_fmt(m['contact_force_mean_N'], '.1f')} | "
                 f"{_fmt(m['contact_tracking_rms_mm'], '.2f')} | {_fmt(st['hf_position_rms_mm'], '.3f')} | "
                 f"{_fmt(st['hf_peak_Hz'], '.1f')} | [{r['figure']}]({r['figure']}) |")
    L.append("")
    for r in rows:
        if r["gains"] == "sim" and r["delay_s"] in (0.0, 0.1) or r["gains"] == "exp" and r["environment"] == "soft":
            L.append(f"![{r['figure']}]({r['figure']})\n")
    L.append("## Transparency: the hybrid matrix\n")
    f_id = cmps[0].identified.frequencies_Hz
    L.append("Two experiments per configuration on the nonlinear simulator (slave free with the hand on a "
             f"multisine; master held by a stiff grip with a shaker on the slave), {f_id.size} lines from "
             f"{f_id[0]:g} to {f_id[-1]:g} Hz, H = F U⁻¹ per line. Agreement with the linearized model, Eq. (12) "
             "(median over the lines):\n")
    L.append("| gains | delay (s) | h11 | h12 | h21 | h22 |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for cmp in cmps:
        e = cmp.errors()
        L.append(f"| {cmp.gains} | {cmp.delay_s:g} | " + " | ".join(
            f"{100 * e[n]['median_rel_error']:.2f} %, {e[n]['median_phase_error_deg']:.2f}°"
            for n in ("h11", "h12", "h21", "h22"))
            + " |")
    bad = [c for c in cmps if max(e["median_rel_error"] for e in c.errors().values()) > 0.05]
    if bad:
        L.append("\nWhere the identification departs from Eq. (12): " + ", ".join(
            f"{c.gains} gains at {c.delay_s:g} s" for c in bad) + ". There the master-locked experiment is not "
            "linear: the slave, loaded by the shaker's spring, falls into the 250 Hz limit cycle of the stability "
            "section (the standard errors in `report.json` show the spread between periods).\n")
    L.append("![hybrid_no_delay.png](hybrid_no_delay.png)\n")
    L.append("![hybrid_delay_0.1.png](hybrid_delay_0.1.png)\n")
    L.append("## Stability\n")
    L.append("### Eq. (14) and (16), continuous, exact delay\n")
    L.append("| env | gains | RHP roots at 0 / 0.01 / 0.1 s | largest stable delay (exact) | (Padé 6) | "
             "gain margin at 0.1 s |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for x in stab["continuous"]:
        rr = x["rhp_roots"]
        gm = x["margins"][2]
        L.append(f"| {x['environment']} | {x['gains']} | {rr['0']} / {rr['0.01']} / {rr['0.1']} | "
                 f"{_fmt(None if x['largest_stable_delay_s'] is None else 1e6 * x['largest_stable_delay_s'])} µs | "
                 f"{_fmt(None if x['largest_stable_delay_pade6_s'] is None else 1e6 * x['largest_stable_delay_pade6_s'])} µs | "
                 f"{_fmt(gm['gain_margin'])} at {_fmt(gm['gain_margin_at_Hz'])} Hz |")
    L.append("\n| env | gains | right-half-plane roots of Eq. (16) below 250 Hz at 0.1 s (Hz: growth 1/s) |")
    L.append("| --- | --- | --- |")
    for x in stab["continuous"]:
        roots = x["in_band_roots_0.1"]
        L.append(f"| {x['environment']} | {x['gains']} | {len(roots)}: " + ", ".join(
            f"{r['Hz']:.1f}: {r['growth_per_s']:.0f}" for r in roots[:5]) + (" ..." if len(roots) > 5 else "") + " |")
    L.append("\nEq. (16) is stable without delay and unstable beyond microseconds of delay: the delayed inertia "
             "M_e s² of the environment outweighs the master's s³/(Λ C_f) up to about M_e Λ C_f rad/s, which gives "
             "thousands of roots up there (the count follows 2 T_d ω_c / π), and at 0.1 s it also has growing roots "
             "of a few hertz, inside the loop's band. But Eq. (16) is the loop of the ideal hybrid matrix (Eq. 13 "
             "with the delays of Eq. 15); the implemented law has position channels (C_y) and K_F-corrected force "
             "channels that it leaves out. The next table linearizes that law, sampled at 500 Hz, and the simulator "
             "sides with it.\n")
    L.append("![nyquist.png](nyquist.png)\n")
    L.append("### The 500 Hz sampled-data prediction against the simulator (slave held pressed on the obstacle)\n")
    L.append("| env | gains | predicted unstable from | observed unstable from | agree (one step) | "
             "delays where the verdicts differ | radius at 0 / 0.1 s | observed at 0.1 s |")
    L.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for sw in stab["delay_sweeps"]:
        r0, r1 = sw["rows"][0], next(r for r in sw["rows"] if r["delay_s"] == 0.1)
        pb, ob = (("none (stable)" if b is None else f"{b:g} s") for b in (sw["predicted_boundary_s"],
                                                                            sw["observed_boundary_s"]))
        mism = ", ".join(f"{d:g} s" for d in sw["mismatches"]) or "none"
        L.append(f"| {sw['environment']} | {sw['gains']} | {pb} | {ob} | {'yes' if sw['agree_within_one_step'] else 'no'} | "
                 f"{mism} | {r0['spectral_radius']:.3f} / {r1['spectral_radius']:.4f} | "
                 f"{r1['verdict']}: {M.oscillation_text(r1)} |")
    from pneu_sim.studies import stability as S

    L.append(f"\nDelays swept: {', '.join(f'{d:g}' for d in SWEEP_DELAYS)} s; the slave is pressed on the obstacle "
             f"with {S.PRESS_FORCE_N:g} N; a run is unstable when the stability classifier finds a sustained "
             "oscillation (on any signal of either side, at least 5 times its measured floor at a phase's end and "
             "not decaying by 10 % a second; `pneu_sim/analysis/oscillation.py`). The boundary of the 500 Hz loop is "
             "in C_f and nearly independent of the delay:\n")
    L.append("| env | delay (s) | predicted critical C_f (V/N) | predicted unstable from | observed unstable from "
             "| agree (one step of 0.1) |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for sw in stab["cf_sweeps"]:
        L.append(f"| {sw['environment']} | {sw['delay_s']:g} | {_fmt(sw['predicted_critical_V_per_N'], '.3f')} | "
                 f"{_fmt(sw['predicted_first_unstable_V_per_N'], 'g')} | {_fmt(sw['observed_first_unstable_V_per_N'], 'g')} | "
                 f"{'yes' if sw['agree_within_one_step'] else 'no'} |")
    soft = next(sw for sw in stab["cf_sweeps"] if sw["environment"] == "soft")
    bounce = [r["contact_fraction_last_s"] for r in soft["rows"] if r["observed"] == "unstable"]
    envs = model.environments
    if not soft["agree_within_one_step"] and bounce:
        L.append("\nWhere it does not agree: the soft environment. The linear model holds the slave in permanent "
                 f"contact; in the simulator the slave, pressed with {S.PRESS_FORCE_N:g} N on a "
                 f"{envs['soft'].mass_kg:g} kg body, bounces: the local force loop (C_5 f_e) pulls it off the surface, "
                 "the force reading drops to zero, the loop pushes it back. In the last second of the runs found "
                 f"unstable the slave touched {100 * min(bounce):.0f}-{100 * max(bounce):.0f} % of the time. That "
                 "limit cycle of the unilateral contact starts from the impact, below the linear boundary, and no "
                 "linearization about permanent contact can predict it. The stiff body "
                 f"({envs['stiff'].mass_kg:g} kg) is not pulled along, and there the prediction holds.\n")
    L.append("![stability.png](stability.png)\n")
    n_runs = sum(len(sw["rows"]) for sw in stab["delay_sweeps"] + stab["cf_sweeps"])
    L.append(f"The {n_runs} persistent-contact runs took {stab['sweep_cpu_s']:.0f} s of computing in all, each a "
             "cell of the sweep (`pneu_sim.studies.sweep.cell_point`) on the report's Dask workers.\n")
    return "\n".join(L)


MARKER = ".pneu_report"
"""File that marks a directory as written by this tool (only such a directory is ever replaced)."""


def _check_out(out: Path) -> None:
    here = Path.cwd().resolve()
    target = out.resolve()
    if target == here or target in here.parents:
        raise ScenarioError("--out", f"{out} is the working directory or holds it; choose a new directory")
    if out.exists() and not (out.is_dir() and ((out / MARKER).is_file() or not any(out.iterdir()))):
        raise ScenarioError("--out", f"{out} exists and is not a report of this tool; choose another directory")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise ScenarioError("--out", f"directory {parent} does not exist")


def make_report(out: Path, params_dir: str | None = None, jobs: int | None = None, quick: bool = False) -> dict:
    """Build the report into ``out``; returns the JSON summary.

    ``quick``: the same sections on coarser grids (:data:`pneu_sim.studies.rig_study.QUICK`, :data:`QUICK_DISPLAYED`):
    a first look in about half the time, and what the test suite runs; the figures of the guide come from the
    whole report.

    ``jobs``: worker processes for its independent pieces (default one per
    CPU, :func:`pneu_sim.base.parallel.executor`; 1: one after another). The
    results are the same whatever the number.

    Written into a temporary sibling directory and swapped in at the end
    (:func:`write_replacing`); an existing ``out`` is replaced only if it is
    empty or carries :data:`MARKER`.
    """
    from pneu_sim.config.loader import load_model

    out = Path(out)
    _check_out(out)
    model = load_model(params_dir)

    def build(tmp: Path) -> dict:
        from pneu_sim.base.parallel import executor
        from pneu_sim.studies import rig_study as R

        t0 = time.perf_counter()
        with executor(jobs) as pool:  # independent pieces, the longest first; the same results on any count
            study = R.submit_study(model, _progress, pool, quick=quick)
            shown = _submit_displayed(model, pool, quick)
            stab_cells = _submit_stability(model, params_dir, pool)
            rows_f = pool.submit(_scenarios, model, tmp)
            cmps_f = pool.submit(_transparency, model, tmp)
            hybrid_f = pool.submit(R.hybrid, model, progress=_progress)
            figures_f = pool.submit(_beyond_figures, model, tmp)
            rows, cmps, stab = rows_f.result(), cmps_f.result(), _stability(model, stab_cells, tmp)
            beyond = _beyond(R.gather_study(study), hybrid_f.result(), figures_f.result(), tmp)
            displayed = _gather_displayed(shown, tmp)
        claims = _claims(rows, cmps, stab, model, beyond)
        elapsed = time.perf_counter() - t0
        (tmp / "report.md").write_text(_markdown(rows, cmps, stab, claims, model, elapsed)
                                       + ("\n*Quick grid (`--quick`): fewer cells than the whole report.*\n"
                                          if quick else "")
                                       + "\n" + "\n".join(_beyond_markdown(beyond, model))
                                       + "\n" + "\n".join(_displayed_markdown(displayed)))
        summary = {"elapsed_s": elapsed, "quick": quick, "scenarios": rows, "hybrid": [c.to_json() for c in cmps],
                   "stability": stab, "beyond": beyond, "displayed": displayed,
                   "claims": [c.__dict__ for c in claims]}
        (tmp / "report.json").write_text(json.dumps(json_safe(summary), indent=1, allow_nan=False))
        return summary

    return write_replacing(out, build)


QUICK_DISPLAYED = {"delays": (FINGERTIP_FAILURE_DELAY_S,), "environments": ("soft",)}
"""``--quick``: the displayed-impedance table at the fingertip grip's failure delay (0.13 s) on the soft obstacle only
(both grips, every architecture)."""


def _submit_displayed(model: Model, pool, quick: bool) -> list:
    """The cells of :func:`pneu_sim.studies.displayed.table`, each a piece of the pool: ``(key, future)`` pairs."""
    from pneu_sim.studies import displayed as D

    return [(k, pool.submit(D.cell, model, *k)) for k in D.cells(**(QUICK_DISPLAYED if quick else {}))]


def _gather_displayed(submitted: list, out: Path) -> list[dict]:
    from pneu_sim.analysis.plots import plot_displayed

    rows = []
    for k, fut in submitted:
        rows.append(fut.result())
        _progress(f"displayed impedance {k[0]}, {k[1]} grip, {k[2]}, {k[3]:g} s: {rows[-1]['observed']}")
    from pneu_sim.studies.displayed import HOSE_M, PROBE_HZ
    plot_displayed(rows, out / "displayed.png",
                   title=f"Displayed impedance in contact, rig model, {HOSE_M:g} m hoses, probed at {PROBE_HZ:g} Hz")
    return rows


def _displayed_markdown(rows: list[dict]) -> list[str]:
    from pneu_sim.studies.displayed import HOSE_M, PROBE_FORCE_N, PROBE_HZ, markdown

    return ["## Displayed impedance in contact", "",
            f"Rig model, {HOSE_M:g} m hoses, experimental gains. Pressed on the obstacle (3 N), the operator probes "
            f"it at {PROBE_HZ:g} Hz (a swing of {PROBE_FORCE_N:g} N if the teleoperator were ideal); k_d and b_d "
            "are Re and Im/w of f_h / y_m at that frequency (`python -m pneu_sim.displayed`), against the "
            "environment's own Z_e (Eq. 18: K_e - M_e w^2, B_e). Verdict: the held contact's; force RMS: "
            "f_h - f_e while probing; free RMS: the standard scenario's free-motion tracking.", "",
            *markdown(rows), "", "![Displayed impedance](displayed.png)", ""]


def write_replacing(out: Path, build) -> dict:
    """Run ``build(tmp)`` into a temporary sibling of ``out``, mark it (:data:`MARKER`) and swap it in.

    An existing ``out`` is replaced only if it is empty or a previous report; if
    ``build`` fails, nothing is left behind and a previous report stays.
    Returns what ``build`` returned.
    """
    out = Path(out)
    _check_out(out)
    parent = out.parent if str(out.parent) else Path(".")
    tmp = Path(tempfile.mkdtemp(prefix="." + out.name + ".", dir=parent))
    old = None
    try:
        tmp.chmod(0o755)
        summary = build(tmp)
        (tmp / MARKER).write_text("written by python -m pneu_sim.report; the directory is replaced on the next run\n")
        _check_out(out)  # again: nothing may have appeared meanwhile
        if out.exists():
            old = parent / f".{out.name}.old.{os.getpid()}"
            out.rename(old)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and not out.exists():
            old.rename(out)  # put the previous report back
            old = None
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return summary


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.report", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="report", help="output directory (default: ./report)")
    parser.add_argument("--params-dir", default=None)
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help="worker processes (default: one per CPU; 1: one after another, the same results)")
    parser.add_argument("--quick", action="store_true",
                        help="coarser grids, about half the time (the test suite's); the guide's figures need the whole run")
    args = parser.parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        raise ScenarioError("--jobs", f"must be >= 1, got {args.jobs}")
    summary = make_report(Path(args.out), args.params_dir, args.jobs, quick=args.quick)
    held = {k: sum(1 for c in summary["claims"] if c["holds"] == k) for k in ("yes", "partly", "no")}
    print(f"report written to {Path(args.out) / 'report.md'} in {summary['elapsed_s']:.0f} s: "
          f"{len(summary['claims'])} claims, {held['yes']} hold, {held['partly']} partly, {held['no']} do not")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
