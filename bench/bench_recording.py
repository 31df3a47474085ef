"""What the recorder's short chunks cost, and what they bound: bag size, recorder CPU, the loss at a kill.

    bash scripts/dev.sh python bench/bench_recording.py [--duration S] [--repeat N] [--no-write]

Runs ``python -m pneu_sim.orchestrate stiff 0.1`` with the recorder's
``flush_every_s`` at 0.25 s (the default) and at 0 (chunks closed only at
1 MiB, as ``rosbags`` does by itself), alternating, ``--repeat`` times each.
Per setting, medians of:

* the bag's size (MB) and its number of MCAP chunks;
* the recorder's CPU (fraction of one core during the run, from the orchestrator);
* the worst loss a kill could cause: the longest stretch of log time, while
  the streams ran, up to the end of a chunk (a recorder killed just before a
  chunk closes loses that stretch), from the finished bag's chunk index.

Writes its section of ``BENCHMARKS.md`` (between its markers), naming the machine.
"""
from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from bench_graph import machine
from benchmarks_md import markers, write_section

BEGIN, END = markers("bench_recording")
SETTINGS = (0.25, 0.0)


def _params_dir(tmp: Path, flush_every_s: float) -> Path:
    """A copy of params/ whose teleop.yaml sets the recorder's ``flush_every_s``."""
    from pneu_sim.model.params import params_dir

    dst = tmp / f"params_{flush_every_s:g}"
    if dst.is_dir():
        return dst
    shutil.copytree(params_dir(), dst)
    teleop = dst / "teleop.yaml"
    text = teleop.read_text()
    old = "    flush_every_s: 0.25"
    if old not in text:
        raise SystemExit(f"{teleop}: no '{old.strip()}' line to change")
    teleop.write_text(text.replace(old, f"    flush_every_s: {float(flush_every_s)!r}"))
    return dst


def chunk_figures(bag: Path) -> tuple[int, float]:
    """Number of chunks, and the longest log-time stretch, while the streams ran (first to last
    ``/master/state``), up to the end of a chunk: what a kill at the worst moment loses, s."""
    from mcap.reader import make_reader

    from pneu_msgs_py.bag import read_arrays

    log = read_arrays(bag, ["/master/state"])["/master/state"].log_time_ns
    first, last = int(log.min()), int(log.max())
    (mcap_file,) = bag.glob("*.mcap")
    with open(mcap_file, "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    ends = sorted(c.message_end_time for c in chunks if first <= c.message_end_time <= last)
    marks = [first, *ends, last]
    return len(chunks), max(b - a for a, b in zip(marks, marks[1:])) / 1e9


def run(flush_every_s: float, duration_s: float, tmp: Path, tag: str) -> dict:
    bag = tmp / f"bag_{flush_every_s:g}_{tag}"
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0.1", "--duration",
                          str(duration_s), "--params-dir", str(_params_dir(tmp, flush_every_s)), "--out", str(bag),
                          "--json"], capture_output=True, text=True, timeout=duration_s + 180)
    if res.returncode != 0:
        raise SystemExit(f"orchestrate failed: {res.stderr[-800:]}")
    out = json.loads(res.stdout)
    n_chunks, worst = chunk_figures(bag)
    size = sum(f.stat().st_size for f in bag.iterdir())
    return {"size_MB": size / 1e6, "chunks": n_chunks, "worst_loss_s": worst,
            "cpu": out["nodes"]["pneu_recorder"].get("cpu_fraction", float("nan")),
            "recorded": sum(c["recorded"] for c in out["counts"].values())}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    runs: dict[float, list[dict]] = {s: [] for s in SETTINGS}
    with tempfile.TemporaryDirectory(prefix="bench_recording_") as tmp:
        for i in range(args.repeat):
            for s in SETTINGS:
                runs[s].append(run(s, args.duration, Path(tmp), str(i)))
                print(f"flush_every_s {s:g}, run {i + 1}: {runs[s][-1]}", file=sys.stderr)

    def med(s: float, key: str) -> float:
        return statistics.median(r[key] for r in runs[s])

    lines = [BEGIN, "## Recording (`bench/bench_recording.py`)", "",
             f"`orchestrate stiff 0.1`, {args.duration:g} s, the recorder's `flush_every_s` at 0.25 s (default) and "
             f"at 0 (chunks closed only at 1 MiB), alternating; medians of {args.repeat} runs each. "
             f"Machine: {machine()}.", "",
             "| flush_every_s | bag (MB) | chunks | recorder CPU (of a core) | worst loss at a kill (s) | "
             "messages recorded |",
             "| --- | --- | --- | --- | --- | --- |"]
    for s in SETTINGS:
        lines.append(f"| {s:g} | {med(s, 'size_MB'):.2f} | {med(s, 'chunks'):.0f} | {med(s, 'cpu'):.3f} | "
                     f"{med(s, 'worst_loss_s'):.2f} | {med(s, 'recorded'):.0f} |")
    lines += ["", "The worst loss at a kill is the longest stretch of log time, while the streams ran, up to the end "
              "of a chunk: what a recorder killed just before that chunk closed would have lost. The recorder tests kill it at "
              "0.3, 2.1 and 4.7 s into a run and check at most 0.5 s lost on every 500 Hz topic "
              "(`tests/pneu_graph/test_graph_recording.py`).", END]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        print(f"updated {write_section('bench_recording', text)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
