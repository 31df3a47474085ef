"""Link cut -> safe hold: latency, drift while held, recovery; in process and on the graph.

    bash scripts/dev.sh python bench/bench_faults.py [--sim-trials N] [--graph-trials N] [--no-write]

Each trial cuts the link (``--outage START:1.5``) at a different moment of the
stiff 0.1 s scenario (free motion, contact, release) and re-enables the slave
1 s after the link is back.  Read from each bag (``bagdata.safe_hold_summary``):

* cut -> hold: from the cut at the channel to the slave's safe hold; on the
  graph, from the outage start (run start + START) to the hold's status stamp;
* silent -> hold: from the last master sample the slave got to the hold
  (watchdog timeout plus at most a period by design);
* drift: range of y_s from 0.2 s into the hold to the re-enable;
* recovery: re-enable to ``running`` (the ramp), and the largest valve-input
  step in the second after the re-enable.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from benchmarks_md import markers, write_section

BEGIN, END = markers("bench_faults")
CUT_LENGTH_S = 1.5


def _trial(kind: str, cut_s: float, out: Path) -> dict:
    from pneu_sim.analysis.bagdata import mode_timeline, safe_hold_summary

    enable = cut_s + CUT_LENGTH_S + 1.0
    args = ["stiff", "0.1", "--duration", f"{enable + 2.0:g}", "--outage", f"{cut_s:g}:{CUT_LENGTH_S:g}",
            "--enable-at", f"{enable:g}", "--out", str(out)]
    mod = "pneu_sim.studies.simulate" if kind == "sim" else "pneu_sim.tools.orchestrate"
    res = subprocess.run([sys.executable, "-m", mod, *args, "--json"], capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"{mod} failed: {res.stderr[-500:]}")
    s = safe_hold_summary(out)
    t0 = mode_timeline(out, "slave")[0][0]  # first status: the run's start (tick 0)
    s["cut_to_hold_ms"] = (s["hold_ns"] - (t0 + int(cut_s * 1e9))) / 1e6
    s["enable_to_running_ms"] = None if s["running_ns"] is None else (s["running_ns"] - s["resumed_ns"]) / 1e6
    return s


def _stats(rows: list[dict], key: str) -> str:
    v = [r[key] for r in rows if r[key] is not None]
    if not v:
        return "n/a"
    return f"{statistics.median(v):.2f} / {max(v):.2f}"


def main() -> int:
    from pneu_sim.config.loader import load_model

    parser = argparse.ArgumentParser()
    parser.add_argument("--sim-trials", type=int, default=20)
    parser.add_argument("--graph-trials", type=int, default=5)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    model = load_model()
    rng = np.random.default_rng(0)
    results: dict[str, list[dict]] = {"sim": [], "graph": []}
    with tempfile.TemporaryDirectory() as tmp:
        for kind, n in (("sim", args.sim_trials), ("graph", args.graph_trials)):
            for i in range(n):
                cut = float(np.round(rng.uniform(0.5, 4.0), 3))
                results[kind].append(_trial(kind, cut, Path(tmp) / f"{kind}{i}"))
                print(f"{kind} trial {i + 1}/{n}: cut at {cut:g} s -> {json.dumps(results[kind][-1])}",
                      file=sys.stderr)
    lines = [BEGIN, "## Link cut and safe hold (`bench/bench_faults.py`)", "",
             f"Stiff, 0.1 s delay, watchdog timeout {model.safety.timeout_s * 1e3:g} ms, control period "
             f"{model.period_ns / 1e6:g} ms, hold force limit {model.safety.hold_force_limit_N:g} N. Each trial cuts "
             f"the link for {CUT_LENGTH_S:g} s at a random moment (0.5-4 s: free motion, contact, release) and "
             "re-enables 1 s after it is back. Median / max over the trials:", "",
             "| run | trials | cut -> hold (ms) | last sample -> hold (ms) | drift in hold (mm) | "
             "re-enable -> running (ms) | largest valve step after re-enable (V) |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for kind, rows in results.items():
        if rows:
            lines.append(f"| {'in process' if kind == 'sim' else 'graph (4 processes, loopback)'} | {len(rows)} | "
                         f"{_stats(rows, 'cut_to_hold_ms')} | {_stats(rows, 'latency_ms')} | {_stats(rows, 'drift_mm')} | "
                         f"{_stats(rows, 'enable_to_running_ms')} | {_stats(rows, 'max_step_V')} |")
    lines += ["", "Cut -> hold is the delay still in flight (0.1 s: the last samples sent before the cut keep "
              "arriving) plus the timeout plus at most a period. The drift is the hold's yield to the "
              "environment (the actuator's force is capped) and the stop of a slave that was moving. Recovery "
              f"takes the ramp ({model.safety.resume_s:g} s) and needs no step: the reference moves from the "
              "hold position to the master's.", END]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        print(f"updated {write_section('bench_faults', text)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
