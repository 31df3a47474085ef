"""Paper reproduction report: scenario table, transparency, stability, each claim beside our figure.

``python -m pneu_sim.report [--out DIR] [--params-dir DIR]``

Runs, in process:

1. the paper's scenario table (stiff and soft; 0, 0.01 and 0.1 s; simulation
   gains; plus the experimental gains at 0.1 s), each drawn in the style of
   Fig. 8-11, with the metrics of :mod:`pneu_sim.metrics`;
2. the hybrid matrix identified on the simulator against Eq. (12) for the
   linearized plant and the paper's Eq. (13)/(15)
   (:mod:`pneu_sim.transparency`);
3. Eq. (14)/(16): Nyquist plots, margins and the largest stable delay; the
   500 Hz sampled-data prediction against persistent-contact runs over delay
   and over C_f (:mod:`pneu_sim.stability`);

and writes ``DIR/report.md`` with the figures (PNG) beside it and
``DIR/report.json`` with every number.  The directory is built under a
temporary name and renamed at the end: no partial report.  An existing
``DIR`` is replaced only if it holds a previous report.
"""
from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import metrics as M
from .cli import run_command
from .errors import ScenarioError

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


def _scenarios(model, out: Path) -> list[dict]:
    from .plots import plot_run
    from .scenario import Scenario
    from .simulate import Simulation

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


def _transparency(model, out: Path) -> list:
    from .plots import plot_hybrid
    from .transparency import compare

    cmps = []
    for gains, delay in H_CONFIGS:
        cmps.append(compare(model, gains, delay))
        _progress(f"hybrid matrix, {gains} gains, delay {delay:g} s")
    plot_hybrid([c for c in cmps if c.delay_s == 0.0], out / "hybrid_no_delay.png",
                title="Hybrid matrix without delay: identified on the simulator vs Eq. (12) and Eq. (13)")
    plot_hybrid([c for c in cmps if c.delay_s > 0.0], out / "hybrid_delay_0.1.png",
                title="Hybrid matrix with a 0.1 s delay: identified vs Eq. (12) and Eq. (15)")
    return cmps


def _stability(model, out: Path) -> dict:
    from . import stability as S
    from .plots import plot_nyquist, plot_stability

    res: dict = {"delay_sweeps": [], "cf_sweeps": [], "continuous": []}
    for env in ("stiff", "soft"):
        for gains in ("sim", "exp"):
            res["delay_sweeps"].append(S.delay_sweep(model, env, gains, SWEEP_DELAYS))
            _progress(f"delay sweep {env}, {gains} gains")
            res["continuous"].append({
                "environment": env, "gains": gains,
                "largest_stable_delay_s": S.largest_stable_delay_continuous(model, env, gains),
                "largest_stable_delay_pade6_s": S.largest_stable_delay_continuous(model, env, gains, pade_order=6),
                "rhp_roots": {f"{d:g}": S.continuous_rhp_roots(model, env, gains, d) for d in (0.0, 0.01, 0.1)},
                "margins": [S.margins(model, env, gains, d) for d in (0.0, 0.01, 0.1)]})
    cy = model.gain_sets["sim"].position_gain_V_per_m
    for env in ("stiff", "soft"):
        res["cf_sweeps"].append(S.force_gain_sweep(model, env, CF_SWEEP_DELAY_S, cy, CF_GRID))
        _progress(f"C_f sweep {env}")
    curves = []
    for env in ("stiff", "soft"):
        curves += S.nyquist_curves(model, env, "sim", [0.0, 0.1])
    plot_nyquist(curves, out / "nyquist.png")
    plot_stability(res["delay_sweeps"], res["cf_sweeps"], out / "stability.png",
                   title="Stability in persistent contact: 500 Hz linear prediction vs the simulator")
    return res


def _fmt(x, f=".3g") -> str:
    return "n/a" if x is None else format(x, f)


def _claims(rows: list[dict], cmps: list, stab: dict, model) -> list[Claim]:
    c = []
    v0 = {env: _find(rows, env, 0.0)["stability"]["verdict"] for env in ("stiff", "soft")}
    c.append(Claim("§II-D, Fig. 8-9", "Without delay the system is stable with both environments",
                   f"verdict stiff: {v0['stiff']}, soft: {v0['soft']}",
                   "yes" if all(v in ("stable", "settling") for v in v0.values()) else "no"))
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
    cf_rms = {env: _find(rows, env, 0.0)["contact_force_rms_N"] for env in ("stiff", "soft")}
    cf_mean = {env: _find(rows, env, 0.0)["contact_force_mean_N"] for env in ("stiff", "soft")}
    stiff_cf = next(s for s in stab["cf_sweeps"] if s["environment"] == "stiff")
    c.append(Claim("§II-D", "The force faithfully tracks that of the master while touching the obstacle",
                   f"f_h - f_e RMS in contact {cf_rms['stiff']:.2f} N (stiff, mean f_e {cf_mean['stiff']:.1f} N), "
                   f"{cf_rms['soft']:.2f} N (soft)", "partly",
                   f"bounded, but a 250 Hz chatter: C_f = 4 V/N is above the critical "
                   f"{_fmt(stiff_cf['predicted_critical_V_per_N'], '.2f')} V/N of the 500 Hz loop in contact"))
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
    c.append(Claim("§II-D, Fig. 11", "At 100 ms, a transient of about one second at start with bad tracking",
                   f"y_m - y_s RMS over the first second {s100['start_tracking_rms_mm']:.3f} mm, over free motion "
                   f"{s100['free_tracking_rms_mm']:.3f} mm", "no",
                   "both sides start at rest with the delay lines holding the rest state: nothing to recover from"))
    v100 = [_find(rows, env, 0.1)["stability"]["verdict"] for env in ("stiff", "soft")]
    c.append(Claim("§II-D", "No instability in simulation in this range of delays (paper's scenario)",
                   f"verdicts at 0.1 s: stiff {v100[0]}, soft {v100[1]}",
                   "yes" if all(v in ("stable", "settling") for v in v100) else "no",
                   "in the paper's push-and-release scenario; held in contact the sim gains chatter (below)"))
    vexp = [_find(rows, env, 0.1, "exp")["stability"]["verdict"] for env in ("stiff", "soft")]
    exp_sweeps = [s for s in stab["delay_sweeps"] if s["gains"] == "exp"]
    c.append(Claim("§II-E, Fig. 14", "With the experimental gains and 100 ms, contact (even soft) is unstable on the rig",
                   f"simulator at 0.1 s: stiff {vexp[0]}, soft {vexp[1]}; linear model stable up to "
                   f"{max(s['delays_s'][-1] for s in exp_sweeps):g} s", "no",
                   "not reproduced: the paper blames friction and leakage that neither its model nor ours has; "
                   "with C_f = 0.5 V/N our loop is stable for every delay (radius < 1 up to 1 s)"))
    free0 = next(x for x in cmps if x.gains == "sim" and x.delay_s == 0.0)
    f = free0.identified.frequencies_Hz
    low = f <= 2.0
    h12, h21, h22 = (free0.identified.element(n) for n in ("h12", "h21", "h22"))
    h11_err = np.abs(free0.identified.element("h11") / free0.ideal.element("h11") - 1)
    c.append(Claim("Eq. (13)", "h11 = Z_s/C_f, h12 = 1, h21 = -1, h22 = 0 (sim gains, no delay)",
                   f"identified up to 2 Hz: max |h12 - 1| {np.max(np.abs(h12[low] - 1)):.3f}, "
                   f"max |h21 + 1| {np.max(np.abs(h21[low] + 1)):.3f}, max |h22| {np.max(np.abs(h22[low])):.2g} m/N, "
                   f"h11 within {100 * np.max(h11_err[low]):.1f} % of Z_s/C_f; at 20 Hz |h12| {abs(h12[-1]):.2f}",
                   "yes" if np.max(np.abs(h12[low] - 1)) < 0.05 and np.max(h11_err[low]) < 0.1 else "no",
                   "over the operator's band; above a few Hz the valve dynamics and the 500 Hz hold show"))
    d01 = next(x for x in cmps if x.gains == "exp" and x.delay_s == 0.1)
    a12 = np.abs(d01.identified.element("h12"))
    i = int(np.argmax(a12))
    c.append(Claim("Eq. (15)", "With delay, ideally h12 = e^{-sT_d}, h21 = -e^{-sT_d} (|h| = 1)",
                   f"exp gains, 0.1 s: |h12| peaks at {a12[i]:.1f} at {d01.identified.frequencies_Hz[i]:.1f} Hz; "
                   f"at low frequency h12 = 1/cos(ωT_d) (Eq. 12 with the delays)", "no",
                   "Eq. (15) is the ideal, not what this 4-channel law gives: its delayed position loops "
                   "resonate near 1/(4 T_d)"))
    cont = next(x for x in stab["continuous"] if x["environment"] == "stiff" and x["gains"] == "sim")
    c.append(Claim("Eq. (14)", "Without delay L(s) has no right-half-plane zeros: the closed loop is stable",
                   f"right-half-plane roots of 1 + L: {cont['rhp_roots']['0']}; 500 Hz sampled-data model "
                   f"(sim gains): spectral radius "
                   f"{next(s for s in stab['delay_sweeps'] if s['gains'] == 'sim' and s['environment'] == 'stiff')['rows'][0]['spectral_radius']:.3f}",
                   "partly", "true of the continuous model; sampled at 500 Hz the sim gains' force loop is unstable "
                   "(250 Hz), bounded by the valve's saturation"))
    lsd = {(x["environment"], x["gains"]): x["largest_stable_delay_s"] for x in stab["continuous"]}
    c.append(Claim("Eq. (16)", "With delay the closed loop could be unstable depending on Z_h, Z_m, Z_e and T_d",
                   "largest stable delay of Eq. (16): " + ", ".join(f"{e}/{g} {1e6 * v:.3g} µs"
                                                                   for (e, g), v in lsd.items() if v is not None)
                   + f"; sampled-data: delay-independent, critical C_f {_fmt(stiff_cf['predicted_critical_V_per_N'], '.2f')} V/N "
                   "(stiff, 0.1 s)", "partly",
                   "the continuous model's instability lives above 1e4 rad/s, beyond a 500 Hz loop; "
                   "the sampled loop's boundary is in C_f, not in T_d"))
    return c


def _markdown(rows, cmps, stab, claims, model, elapsed_s: float) -> str:
    L = []
    L.append("# Paper reproduction report\n")
    L.append(f"Generated by `python -m pneu_sim.report` in {elapsed_s:.0f} s; parameters from `{model.source}`; "
             f"controller {1e9 / model.period_ns:g} Hz, {model.substeps} RK4 substeps per period. Every number is "
             "computed in this run; `report.json` holds them all.\n")
    L.append("## Claims\n")
    L.append("| source | the paper says | our figure | holds | why |")
    L.append("| --- | --- | --- | --- | --- |")
    for cl in claims:
        cells = [x.replace("|", "\\|") for x in (cl.source, cl.statement, cl.ours)]
        L.append(f"| {cells[0]} | {cells[1]} | {cells[2]} | **{cl.holds}** | {cl.why} |")
    L.append("\n## Scenario table (10 s, seed 0, 4-channel)\n")
    L.append("| env | delay (s) | gains | verdict | free tracking RMS (mm) | free peak f_h (N) | contact f_h-f_e RMS (N) "
             "| mean f_e (N) | contact tracking RMS (mm) | HF y_s RMS (mm) | HF peak (Hz) | figure |")
    L.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        m, st = r["metrics"], r["metrics"]["stability"]
        L.append(f"| {r['environment']} | {r['delay_s']:g} | {r['gains']} | {st['verdict']} | "
                 f"{_fmt(m['free_tracking_rms_mm'], '.3f')} | {_fmt(m['free_force_peak_N'], '.2f')} | "
                 f"{_fmt(m['contact_force_rms_N'], '.2f')} | {_fmt(m['contact_force_mean_N'], '.1f')} | "
                 f"{_fmt(m['contact_tracking_rms_mm'], '.2f')} | {_fmt(st['hf_position_rms_mm'], '.3f')} | "
                 f"{_fmt(st['hf_peak_Hz'], '.1f')} | [{r['figure']}]({r['figure']}) |")
    L.append("")
    for r in rows:
        if r["gains"] == "sim" and r["delay_s"] in (0.0, 0.1) or r["gains"] == "exp" and r["environment"] == "soft":
            L.append(f"![{r['figure']}]({r['figure']})\n")
    L.append("## Transparency: the hybrid matrix\n")
    L.append("Two experiments per configuration on the nonlinear simulator (slave free with the hand on a "
             "multisine; master held by a stiff grip with a shaker on the slave), 27 lines from 0.1 to 20 Hz, "
             "H = F U⁻¹ per line. Agreement with the linearized model, Eq. (12) (median over the lines):\n")
    L.append("| gains | delay (s) | h11 | h12 | h21 | h22 |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for cmp in cmps:
        e = cmp.errors()
        L.append(f"| {cmp.gains} | {cmp.delay_s:g} | " + " | ".join(
            f"{100 * e[n]['median_rel_error']:.2f} %, {e[n]['median_phase_error_deg']:.2f}°" for n in ("h11", "h12", "h21", "h22"))
            + " |")
    L.append("\nWith the sim gains and a delay the master-locked experiment is not linear: the slave, loaded by "
             "the shaker's spring, falls into the 250 Hz limit cycle of the stability section, and h12, h22 "
             "carry its distortion (the standard errors in `report.json` show it). With the exp gains the "
             "identification agrees with Eq. (12) to a fraction of a per cent.\n")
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
    L.append("\nThe continuous loop is stable without delay and loses stability for delays of microseconds: the "
             "delayed inertia M_e s² of the environment outweighs the master's s³/(Λ C_f) up to about "
             "M_e Λ C_f rad/s. A 500 Hz loop has no such frequencies, so this is no prediction for the sampled "
             "system; the next table is.\n")
    L.append("![nyquist.png](nyquist.png)\n")
    L.append("### The 500 Hz sampled-data prediction against the simulator (slave held pressed on the obstacle)\n")
    L.append("| env | gains | predicted unstable from | observed unstable from | agree (one step) | "
             "radius at 0 / 0.1 s | observed peak (Hz) at 0.1 s |")
    L.append("| --- | --- | --- | --- | --- | --- | --- |")
    for sw in stab["delay_sweeps"]:
        r0, r1 = sw["rows"][0], next(r for r in sw["rows"] if r["delay_s"] == 0.1)
        pb, ob = (("none (stable)" if b is None else f"{b:g} s") for b in (sw["predicted_boundary_s"],
                                                                            sw["observed_boundary_s"]))
        L.append(f"| {sw['environment']} | {sw['gains']} | {pb} | {ob} | {'yes' if sw['agree_within_one_step'] else 'no'} | "
                 f"{r0['spectral_radius']:.3f} / {r1['spectral_radius']:.4f} | {_fmt(r1['peak_Hz'], '.0f')} |")
    L.append(f"\nDelays swept: {', '.join(f'{d:g}' for d in SWEEP_DELAYS)} s. With the sim gains the 500 Hz loop "
             "is unstable at every delay (a 250 Hz mode) and the simulator keeps oscillating (at 250 Hz on the "
             "stiff body; on the soft one the slave also bounces, see below); with the exp gains both are stable "
             "at every delay. The boundary of this loop is in C_f, nearly independent of the delay:\n")
    L.append("| env | delay (s) | predicted critical C_f (V/N) | predicted unstable from | observed unstable from | agree (one step of 0.1) |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for sw in stab["cf_sweeps"]:
        L.append(f"| {sw['environment']} | {sw['delay_s']:g} | {_fmt(sw['predicted_critical_V_per_N'], '.3f')} | "
                 f"{_fmt(sw['predicted_first_unstable_V_per_N'], 'g')} | {_fmt(sw['observed_first_unstable_V_per_N'], 'g')} | "
                 f"{'yes' if sw['agree_within_one_step'] else 'no'} |")
    soft = next(s for s in stab["cf_sweeps"] if s["environment"] == "soft")
    bounce = [r["contact_fraction_last_s"] for r in soft["rows"] if r["observed"] == "unstable"]
    L.append("\nWhere it does not agree: the soft environment. The linear model holds the slave in permanent "
             "contact; in the simulator the slave, pressed with 3 N on a 10 kg body, bounces: the local force "
             "loop (C_5 f_e) pulls it off the surface, the force reading drops to zero, the loop pushes it back. "
             f"In the last second of the runs found unstable the slave touched only "
             f"{100 * min(bounce) if bounce else 100:.0f}-{100 * max(bounce) if bounce else 100:.0f} % of the time. "
             "That limit cycle of the unilateral contact starts from the impact, below the linear boundary, and "
             "no linearization about permanent contact can predict it. With the 1000 kg stiff body the slave "
             "cannot pull it along, and the prediction holds to one step.\n")
    L.append("![stability.png](stability.png)\n")
    L.append("Each simulated run takes about 0.1 s; the sweeps run one after the other, since batching runs "
             "in one vectorized kernel would not pay at this size.\n")
    return "\n".join(L)


def make_report(out: Path, params_dir: str | None = None) -> dict:
    """Build the report into ``out``; returns the JSON summary."""
    from .scenario import load_model

    out = Path(out)
    if out.exists() and not (out.is_dir() and ((out / "report.md").exists() or not any(out.iterdir()))):
        raise ScenarioError("--out", f"{out} exists and holds no previous report; choose another directory")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise ScenarioError("--out", f"directory {parent} does not exist")
    model = load_model(params_dir)
    t0 = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="." + out.name + ".", dir=parent))
    try:
        rows = _scenarios(model, tmp)
        cmps = _transparency(model, tmp)
        stab = _stability(model, tmp)
        claims = _claims(rows, cmps, stab, model)
        elapsed = time.perf_counter() - t0
        (tmp / "report.md").write_text(_markdown(rows, cmps, stab, claims, model, elapsed))
        summary = {"elapsed_s": elapsed, "scenarios": rows, "hybrid": [c.to_json() for c in cmps],
                   "stability": stab, "claims": [c.__dict__ for c in claims]}
        (tmp / "report.json").write_text(json.dumps(summary, indent=1, default=_json_default))
        if out.exists():
            shutil.rmtree(out)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return summary


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, float) and math.isinf(x):
        return None
    raise TypeError(type(x))


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.report", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="report", help="output directory (default: ./report)")
    parser.add_argument("--params-dir", default=None)
    args = parser.parse_args(argv)
    summary = make_report(Path(args.out), args.params_dir)
    held = {k: sum(1 for c in summary["claims"] if c["holds"] == k) for k in ("yes", "partly", "no")}
    print(f"report written to {Path(args.out) / 'report.md'} in {summary['elapsed_s']:.0f} s: "
          f"{len(summary['claims'])} claims, {held['yes']} hold, {held['partly']} partly, {held['no']} do not")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))


if __name__ == "__main__":
    main()
