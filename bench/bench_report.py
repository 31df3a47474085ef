"""Wall time of the whole paper reproduction report, written into BENCHMARKS.md.

    bash scripts/dev.sh python bench/bench_report.py [--repeat N] [--base REV] [--no-write]

Runs ``python -m pneu_sim.report`` in a fresh process ``N`` times (default 1)
and records the median wall time with the machine it ran on.  ``--base REV``
times the report of another commit too (checked out into a temporary ``git
worktree``, its ``src/`` first on ``PYTHONPATH``), the two trees one after the other in each
repetition, so that both see the same machine: the time before and after a change.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks_md import markers, write_section

BEGIN, END = markers("bench_report")
REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("pneu_sim", "pneu_msgs_py", "pneu_master", "pneu_slave", "pneu_channel")


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _run(tree: Path, out: str) -> float:
    env = dict(os.environ, MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join(str(tree / "src" / p) for p in PACKAGES))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "pneu_sim.report", "--out", out], check=True, capture_output=True,
                   env=env, cwd=tree)
    return time.perf_counter() - t0


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--base", default=None, metavar="REV", help="also time this commit's report")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    times: list[float] = []
    base_times: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        base_tree = Path(tmp) / "base"
        if args.base:
            subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", "--quiet", str(base_tree),
                            args.base], check=True)
        try:
            for i in range(args.repeat):
                if args.base:
                    base_times.append(_run(base_tree, f"{tmp}/b{i}"))
                    print(f"base {args.base}: {base_times[-1]:.0f} s", file=sys.stderr, flush=True)
                times.append(_run(REPO, f"{tmp}/r{i}"))
                print(f"this tree: {times[-1]:.0f} s", file=sys.stderr, flush=True)
            claims = Path(f"{tmp}/r0/report.md").read_text().count("| **")
        finally:
            if args.base:
                subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(base_tree)])
    med = statistics.median(times)
    lines = [
        BEGIN,
        "## Paper reproduction report (`bench/bench_report.py`)",
        "",
        f"`python -m pneu_sim.report`, fresh process, {args.repeat} run(s) on {os.cpu_count()} cores ({_cpu()}): "
        f"median **{med:.0f} s** wall time ({', '.join(f'{t:.0f}' for t in times)} s), "
        f"{claims} claims checked, 8 scenarios, 4 hybrid-matrix identifications (2 experiments of 30 s each), "
        "4 delay sweeps of 7 persistent-contact runs and 2 C_f sweeps of 17 (each run a cell of the sweep, on "
        "the report's Dask workers), \"Beyond the paper\" and the displayed-impedance table (84 cells of 3 runs "
        "each), all in process."]
    if args.base:
        bmed = statistics.median(base_times)
        lines += ["", f"Before and after, the same machine, alternating: {args.base} **{bmed:.0f} s** "
                      f"({', '.join(f'{t:.0f}' for t in base_times)} s), this tree **{med:.0f} s**: "
                      f"{bmed / med:.2f}x."]
    text = "\n".join([*lines, END])
    print(text)
    if not args.no_write:
        print(f"updated {write_section('bench_report', text)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
