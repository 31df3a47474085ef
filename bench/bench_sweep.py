"""Benchmark of the sweep on Dask: cells per second with 1 and with 2 local workers, and the speed-up.

    bash scripts/dev.sh python bench/bench_sweep.py [--cells N] [--no-write]

Runs the same sweep of held-contact cells (stiff, exp gains, rig plant, delays 0 to 0.1 s in 2 ms steps
times 4ch/tdpa, the first N) twice, in fresh output directories: on a ``LocalCluster`` of one single-threaded
worker process, then of two (``pneu_sim.studies.sweep.local_cluster``: BLAS on one thread per worker; the
cluster's start-up and the workers' first imports and JIT compilation are
paid before the clock starts, by one warm-up cell per worker).  Writes the figures and the machine into
``BENCHMARKS.md`` between the markers of its section.  The goal on two cores: a speed-up of at least 1.7.
"""
from __future__ import annotations

import argparse
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

from benchmarks_md import markers, write_section

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = markers("bench_sweep")
GOAL = 1.7


def _axes(n: int) -> dict:
    delays = [round(0.002 * i, 3) for i in range(51)]
    axes = {"environment": ["stiff"], "delay_s": delays, "architecture": ["4ch", "tdpa"], "gains": ["exp"],
            "grip": ["eq17"], "hose_slave_m": [0.0], "plant": ["rig"]}
    from pneu_sim.studies.sweep import cells

    while len(cells(axes)) > n and len(axes["delay_s"]) > 1:
        axes["delay_s"] = axes["delay_s"][:-1]
    return axes


def _timed(workers: int, axes: dict, tmp: Path) -> tuple[float, int]:
    from distributed import Client

    from pneu_sim.studies.sweep import local_cluster, run_cell, sweep

    warm = {**axes, "delay_s": [0.3]}
    with local_cluster(workers) as cluster, Client(cluster) as client:
        client.run(lambda: None)
        client.gather([client.submit(run_cell, None, {a: v[0] for a, v in warm.items()}, pure=False,
                                     workers=[w]) for w in client.scheduler_info()["workers"]])
        t0 = time.perf_counter()
        res = sweep(axes, tmp / f"w{workers}", client=client)
        return time.perf_counter() - t0, res["computed"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, default=24)
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    axes = _axes(args.cells)
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    try:
        t1, n1 = _timed(1, axes, tmp)
        t2, n2 = _timed(2, axes, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    r1, r2 = n1 / t1, n2 / t2
    speedup = r2 / r1
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    text = "\n".join([
        BEGIN,
        "## Sweeps on Dask (`bench/bench_sweep.py`)",
        "",
        f"Measured {time.strftime('%Y-%m-%d')} on this machine ({os.cpu_count()} cores, {cpu}, Python "
        f"{platform.python_version()}): the same {n1} held-contact cells (stiff, exp gains, rig plant, 4ch and "
        "tdpa over delays from 0 in 2 ms steps) on a `LocalCluster` of single-threaded worker processes, each "
        "worker warmed up first (imports, JIT).",
        "",
        "| workers | time (s) | cells/s |",
        "| --- | --- | --- |",
        f"| 1 | {t1:.1f} | {r1:.2f} |",
        f"| 2 | {t2:.1f} | {r2:.2f} |",
        "",
        f"Speed-up with 2 workers: {speedup:.2f}x (goal on two cores: at least {GOAL:g}x: "
        f"{'met' if speedup >= GOAL else 'NOT met'}).",
        END,
    ])
    print(text)
    if not args.no_write:
        write_section("bench_sweep", text)


if __name__ == "__main__":
    main()
