"""Where the zero-delay path master -> channel -> slave spends its time, sample by sample.

    bash scripts/dev.sh python bench/bench_latency_path.py [--duration S] [--repeat N] [--load] [--no-write]

Runs ``python -m pneu_sim.orchestrate free 0`` with the nodes' latency trace on
(``PNEU_LATENCY_TRACE=DIR``, :class:`pneu_msgs_py.node_runtime.LatencyTrace`):
the master marks each state sample before and after its publish call, the
channel marks when its middleware received it, when its loop woke, when it
had the sample in hand, and around its own publish call, and the slave marks
its middleware's reception.  Joined by stamp, each sample's two hops split
into:

* ``master read``: from the stamp (the master's wake) to its publish call;
* ``master publish -> channel rx``: from the publish call's start to the
  channel's middleware reception (Fast DDS, UDP loopback, the receive thread);
* ``channel wake-up``: from that reception to the channel's loop waking from
  its wait set (0 when it was already awake);
* ``channel take + schedule``: from its wake-up to the publish call;
* ``channel publish -> slave rx``: from the channel's publish call's start to
  the slave's middleware reception.

Side by side, in the same invocation: the floor (``bench/bare_pair.py``, one
hop).  ``--load`` adds a CPU hog on every core (normal scheduler, busy
loops), for both the floor and the graph.  Writes its section of
``BENCHMARKS.md`` (between its markers).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from bench_graph import machine
from benchmarks_md import markers, write_section

PARTS = ("master read", "master publish -> channel rx", "channel wake-up", "channel take + schedule",
         "channel publish -> slave rx", "two hops at the slave")
PERIOD_NS = 2_000_000


def hog(n: int) -> list[subprocess.Popen]:
    """``n`` busy loops on the normal scheduler (a busy machine's background)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def parts_us(trace: Path) -> np.ndarray:
    """One row per sample that made both hops: the parts of :data:`PARTS`, microseconds."""
    master = json.loads((trace / "pneu_master.json").read_text())
    channel = json.loads((trace / "pneu_channel.json").read_text())
    slave = json.loads((trace / "pneu_slave.json").read_text())
    read = {st: t for kind, st, t in (r[:3] for r in master) if kind == "read"}
    chan = {r[1]: r[2:] for r in channel if r[0] == "to_slave"}
    rows = []
    for kind, st, rx in (r[:3] for r in slave):
        if kind != "rx" or st not in read or st not in chan:
            continue
        ch_rx, woke, in_hand, pub0, _pub1 = chan[st]
        wake = max(0, woke - ch_rx)
        rows.append((read[st] - st, ch_rx - read[st], wake, pub0 - max(woke, ch_rx), rx - pub0, rx - st))
    return np.array(rows, dtype=float) / 1e3


def run_graph(duration_s: float, tmp: Path, tag: str) -> np.ndarray:
    trace = tmp / f"trace_{tag}"
    trace.mkdir()
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "free", "0", "--duration", str(duration_s),
                          "--out", str(tmp / f"bag_{tag}"), "--json"], capture_output=True, text=True,
                         timeout=duration_s + 180, env=dict(os.environ, PNEU_LATENCY_TRACE=str(trace)))
    if res.returncode != 0:
        raise SystemExit(f"orchestrate failed: {res.stderr[-800:]}")
    return parts_us(trace)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--load", action="store_true", help="a busy loop on every core, normal scheduler")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bare_pair import run_pair

    hogs = hog(os.cpu_count() or 2) if args.load else []
    floors, rows = [], []
    try:
        with tempfile.TemporaryDirectory(prefix="bench_latency_") as tmp:
            for i in range(args.repeat):
                print(f"floor {i + 1}/{args.repeat} ...", file=sys.stderr)
                floors.append(run_pair(args.duration, 20)["subscriber"]["latency_ms"])
                print(f"free 0 with the trace {i + 1}/{args.repeat} ...", file=sys.stderr)
                rows.append(run_graph(args.duration, Path(tmp), str(i)))
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    section = "bench_latency_path" + ("_load" if args.load else "")
    begin, end = markers(section)
    floor = {k: statistics.median(f[k] for f in floors) * 1e3 for k in ("p50", "p99", "max")}
    every = np.vstack(rows)
    total = every[:, -1]
    worst = every[total >= np.percentile(total, 99)]
    lines = [begin, f"## The zero-delay path, part by part (`bench/bench_latency_path.py{' --load' if args.load else ''}`)",
             "", f"`orchestrate free 0`, {args.duration:g} s, {args.repeat} runs"
             f"{' under a CPU hog on every core' if args.load else ''}, "
             f"the nodes' latency trace on, {every.shape[0]} samples joined by stamp; the floor "
             f"(`bench/bare_pair.py`, one hop, take time - stamp) in the same invocation: p50 {floor['p50']:.0f}, "
             f"p99 {floor['p99']:.0f} us. Machine: {machine()}.", "",
             "| part | p50 (us) | p90 (us) | p99 (us) | mean in the worst 1 % of samples (us) |",
             "| --- | --- | --- | --- | --- |"]
    for i, name in enumerate(PARTS):
        col = every[:, i]
        lines.append(f"| {name} | {np.percentile(col, 50):.0f} | {np.percentile(col, 90):.0f} | "
                     f"{np.percentile(col, 99):.0f} | {worst[:, i].mean():.0f} |")
    lines += ["", f"Two hops at the slave: p99 {np.percentile(total, 99):.0f} us = "
              f"{np.percentile(total, 99) / floor['p99']:.2f}x the floor's one-hop p99 (all samples of the "
              "runs pooled). The parts overlap where the channel was already awake (its wake-up is then 0).", end]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        print(f"updated {write_section(section, text)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
