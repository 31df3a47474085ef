"""Benchmark of the node graph on loopback (issue: graph, "Timing").

    bash scripts/dev.sh python bench/bench_graph.py [--duration S] [--no-write]

Runs ``python -m pneu_sim.orchestrate`` (separate processes, Cyclone DDS on
loopback, real time) for ``free 0`` (zero-delay latency), ``stiff 0.01`` and
``stiff 0.1`` with the default SCHED_FIFO priority, and ``stiff 0.1`` with the
normal scheduler (``--rt-priority 0``), and reports, per run:

* control period of master and slave: p50/p99/max of the differences of the
  ``/master/state`` and ``/slave/state`` stamps (from the bag), and how late
  each loop woke after its deadline (reported by the nodes);
* delay actually experienced by the consumer (slave: receive time of
  ``/slave/master_state`` in its own callback minus stamp) vs the request:
  p50/p99/max of the error; and the same measured by the recorder (bag);
* messages lost: published minus recorded, over every topic;
* CPU of each node, as a fraction of one core during the run.

Writes its section of ``BENCHMARKS.md`` (between its markers).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks_md import markers, write_section

import numpy as np

BEGIN, END = markers("bench_graph")
RUNS = [("free", "0", 20), ("stiff", "0.01", 20), ("stiff", "0.1", 20), ("stiff", "0.1", 0)]


def _run(env: str, delay: str, rt: int, duration: float, tmp: Path) -> dict:
    bag = tmp / f"{env}_{delay}_rt{rt}"
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", env, delay, "--duration", str(duration),
                          "--rt-priority", str(rt), "--out", str(bag), "--json"],
                         capture_output=True, text=True, timeout=duration + 120)
    if res.returncode != 0:
        raise SystemExit(f"orchestrate {env} {delay} failed: {res.stderr[-500:]}")
    out = json.loads(res.stdout)
    from pneu_msgs_py.bag import read_arrays

    arrays = read_arrays(bag, ["/master/state", "/slave/state"])
    out["bag_periods_ms"] = {t: np.diff(np.sort(a.stamp_ns)) / 1e6 for t, a in arrays.items()}
    return out


def _pct(v: np.ndarray) -> str:
    return f"{np.percentile(v, 50):.3f} / {np.percentile(v, 99):.3f} / {np.max(v):.3f}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    results = []
    with tempfile.TemporaryDirectory(prefix="bench_graph_") as tmp:
        for env, delay, rt in RUNS:
            print(f"running {env} {delay} rt {rt} ...", file=sys.stderr)
            results.append(((env, delay, rt), _run(env, delay, rt, args.duration, Path(tmp))))
    lines = [BEGIN, "## Node graph on loopback (`bench/bench_graph.py`)", "",
             f"Measured {time.strftime('%Y-%m-%d')} on this machine ({os.cpu_count()} cores, Python "
             f"{platform.python_version()}, Cyclone DDS on loopback), one run of "
             f"`bash scripts/dev.sh python bench/bench_graph.py --duration {args.duration:g}`: four orchestrated "
             f"runs of {args.duration:g} s, recorder, channel, slave and master as separate processes on 2 cores. "
             "`rt` is the SCHED_FIFO priority of master, slave and channel (`--rt-priority`, default 20; 0 = "
             "the normal scheduler). Figures are p50 / p99 / max.", "",
             "| run | rt | master period (ms) | slave period (ms) | master wake late (ms) | slave wake late (ms) |",
             "| --- | --- | --- | --- | --- | --- |"]
    for (env, delay, rt), r in results:
        n = r["nodes"]
        per = r["bag_periods_ms"]
        lines.append(f"| {env} {delay} | {rt} | {_pct(per['/master/state'])} | {_pct(per['/slave/state'])} | "
                     f"{n['pneu_master']['late_p50_ms']:.3f} / {n['pneu_master']['late_p99_ms']:.3f} / "
                     f"{n['pneu_master']['late_max_ms']:.3f} | {n['pneu_slave']['late_p50_ms']:.3f} / "
                     f"{n['pneu_slave']['late_p99_ms']:.3f} / {n['pneu_slave']['late_max_ms']:.3f} |")
    lines += ["", "Delay actually experienced minus the delay requested, master to slave (ms; at the slave: its "
              "own receive time; in the bag: the recorder's). For `free 0` this is the zero-delay latency of the "
              "two hops master -> channel -> slave:", "",
              "| run | rt | requested (ms) | error at the slave p50 / p99 / max | error in the bag p50 / p99 / max "
              "| messages published | recorded | lost |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (env, delay, rt), r in results:
        req = float(delay) * 1e3
        s = r["nodes"]["pneu_slave"]
        b = r["delay_ms"]["master_to_slave"]
        pub = sum(c["published"] for c in r["counts"].values())
        rec = sum(c["recorded"] for c in r["counts"].values())
        lines.append(f"| {env} {delay} | {rt} | {req:g} | {s['delay_p50_ms'] - req:.3f} / {s['delay_p99_ms'] - req:.3f} / "
                     f"{s['delay_max_ms'] - req:.3f} | {b['p50'] - req:.3f} / {b['p99'] - req:.3f} / {b['max'] - req:.3f} "
                     f"| {pub} | {rec} | {pub - rec} |")
    lines += ["", "CPU per node, fraction of one core during the run:", "",
              "| run | rt | recorder | channel | slave | master |", "| --- | --- | --- | --- | --- | --- |"]
    for (env, delay, rt), r in results:
        n = r["nodes"]
        lines.append(f"| {env} {delay} | {rt} | " + " | ".join(
            f"{n[k].get('cpu_fraction', float('nan')):.2f}" for k in
            ("pneu_recorder", "pneu_channel", "pneu_slave", "pneu_master")) + " |")
    lines += ["", END]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        path = write_section("bench_graph", text)
        print(f"updated {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
