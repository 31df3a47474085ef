"""Benchmark of the node graph on rclpy, beside a bare rclpy pair in the same run.

    bash scripts/dev.sh python bench/bench_graph.py [--duration S] [--repeat N] [--load] [--configs I,J] [--no-write]

Runs, side by side in one invocation, on the nodes' middleware (rclpy, the
RMW ``RMW_IMPLEMENTATION`` selects, Fast DDS by default):

* the floor: the bare one-hop publisher/subscriber pair of
  ``bench/bare_pair.py`` (same middleware, QoS and priority), and an empty
  500 Hz loop;
* ``python -m pneu_sim.orchestrate`` for ``free 0`` (zero-delay latency of the
  two hops master -> channel -> slave), ``stiff 0.01`` and ``stiff 0.1``, with
  the default priorities (``--rt-priority 20``) and with the normal scheduler
  (``--rt-priority 0``), on both cores and pinned to one core (``taskset -c 0``).

First the two goals against the floor: in rounds, the bare pair, ``free 0``
and ``stiff 0.1`` back to back (with ``--load``, quiet and under a CPU hog in
alternate rounds): the zero-delay two-hop p99 at the slave and the delay
error p99 at 0.1 s, each over the floor's one-hop p99 of its round.

Per configuration, medians over ``--repeat`` runs of each run's figures:

* control period of master and slave (p50/p99/max of the differences of the
  ``/master/state`` and ``/slave/state`` stamps, from the bag) and the mean
  rate;
* how late the loops woke after their deadlines (reported by the nodes);
* the delay actually experienced at the slave (the middleware's reception
  time of ``/slave/master_state`` minus the stamp) minus the requested delay;
* CPU of each node, fraction of one core during the run;
* messages lost: published minus recorded over every topic, and what the
  readers' sequence numbers say they lost.

Writes its section of ``BENCHMARKS.md`` (between its markers).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from benchmarks_md import markers, write_section

BEGIN, END = markers("bench_graph")
NODES = ("pneu_master", "pneu_slave", "pneu_channel", "pneu_recorder")
CONFIGS = [("free", "0", 20, None), ("stiff", "0.01", 20, None), ("stiff", "0.1", 20, None),
           ("free", "0", 0, None), ("stiff", "0.1", 0, None), ("free", "0", 20, "0"), ("stiff", "0.1", 20, "0")]


def baseline_env(commit: str, tmp: Path) -> dict[str, str]:
    """The environment that runs the code of ``commit`` (a git worktree in ``tmp``) instead of this tree's.

    Used to measure a backend this tree no longer has, side by side: e.g. the
    direct Cyclone DDS path of commit d8d0735 (``PNEU_MIDDLEWARE=cyclonedds``;
    it needs ``pip install cyclonedds==11.0.1`` in the venv).
    """
    root = Path(__file__).resolve().parents[1]
    tree = tmp / f"baseline_{commit}"
    subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", "-f", str(tree), commit],
                   check=True, capture_output=True)
    src = [str(tree / "src" / p) for p in ("pneu_msgs_py", "pneu_sim", "pneu_master", "pneu_slave", "pneu_channel")]
    return dict(os.environ, PYTHONPATH=os.pathsep.join(src), PNEU_MIDDLEWARE="cyclonedds")


def run_graph(env: str, delay: str, rt: int, taskset: str | None, duration: float, tmp: Path, tag: str,
              environ: dict[str, str] | None = None) -> dict:
    """One orchestrated run; the figures this benchmark reports."""
    bag = tmp / f"{env}_{delay}_rt{rt}_{taskset or 'all'}_{tag}"
    pre = ["taskset", "-c", taskset] if taskset else []
    res = subprocess.run([*pre, sys.executable, "-m", "pneu_sim.orchestrate", env, delay, "--duration", str(duration),
                          "--rt-priority", str(rt), "--out", str(bag), "--json"],
                         capture_output=True, text=True, timeout=duration + 180, env=environ)
    if res.returncode != 0:
        raise SystemExit(f"orchestrate {env} {delay} failed: {res.stderr[-800:]}")
    out = json.loads(res.stdout)
    from pneu_msgs_py.bag import read_arrays

    arrays = read_arrays(bag, ["/master/state", "/slave/state", "/slave/master_state"])
    fig: dict = {}
    for side in ("master", "slave"):
        st = np.sort(np.asarray(arrays[f"/{side}/state"].stamp_ns))
        per = np.diff(st) / 1e6
        fig[f"{side}_period"] = [float(np.percentile(per, 50)), float(np.percentile(per, 99)), float(per.max())]
        fig[f"{side}_rate_Hz"] = float((len(st) - 1) / ((st[-1] - st[0]) / 1e9))
        n = out["nodes"][f"pneu_{side}"]
        fig[f"{side}_late"] = [n["late_p50_ms"], n["late_p99_ms"], n["late_max_ms"]]
    s = out["nodes"]["pneu_slave"]
    req = float(delay) * 1e3
    fig["delay_error_slave"] = [s["delay_p50_ms"] - req, s["delay_p99_ms"] - req, s["delay_max_ms"] - req]
    b = out["recorded_delay_ms"]["master_to_slave"]
    fig["delay_error_bag"] = [b["p50"] - req, b["p99"] - req, b["max"] - req]
    fig["cpu"] = {k: out["nodes"][k].get("cpu_fraction", float("nan")) for k in NODES}
    pub = sum(c["published"] for c in out["counts"].values())
    rec = sum(c["recorded"] for c in out["counts"].values())
    fig["published"], fig["lost"] = pub, pub - rec
    fig["reader_lost"] = sum(out["nodes"]["pneu_recorder"].get("lost", {}).values()) + \
        sum(out["nodes"][k].get("lost", 0) for k in ("pneu_master", "pneu_slave"))
    fig["overruns"] = max(out["nodes"][k].get("overruns", 0) for k in ("pneu_master", "pneu_slave"))
    fig["rmw"] = out["nodes"]["pneu_recorder"].get("rmw", "cyclonedds (direct)")
    fig["free_tracking_rms_mm"] = out.get("free_tracking_rms_mm")
    return fig


def hog() -> list[subprocess.Popen]:
    """A busy loop per core on the normal scheduler: a loaded machine (the graph's loops are real-time)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(os.cpu_count() or 2)]


def measure_ratios(duration: float, repeat: int, load: bool, run_pair) -> list[tuple[str, dict]]:
    """The two goals against the floor, quiet (and, with ``load``, under a CPU hog), side by side.

    Per round and condition: the bare pair, ``free 0`` and ``stiff 0.1`` (rt 20, both cores), back to back,
    the conditions interleaved round by round.  Returns, per condition, the medians over the rounds of the
    floor's one-hop p99, the zero-delay two-hop p99 at the slave and the delay error p99 at 0.1 s (ms).
    """
    rounds: dict[str, list[dict]] = {"quiet": [], "under load": []} if load else {"quiet": []}
    with tempfile.TemporaryDirectory(prefix="bench_graph_ratio_") as tmp:
        for i in range(repeat):
            for cond in rounds:
                print(f"ratios {cond} {i + 1}/{repeat} ...", file=sys.stderr)
                hogs = hog() if cond == "under load" else []
                try:
                    floor = run_pair(duration, 20)["subscriber"]["latency_ms"]
                    free = run_graph("free", "0", 20, None, duration, Path(tmp), f"{cond[0]}f{i}")
                    stiff = run_graph("stiff", "0.1", 20, None, duration, Path(tmp), f"{cond[0]}s{i}")
                finally:
                    for h in hogs:
                        h.kill()
                        h.wait()
                rounds[cond].append({"floor_p50": floor["p50"], "floor_p99": floor["p99"],
                                     "free_p50": free["delay_error_slave"][0], "free_p99": free["delay_error_slave"][1],
                                     "stiff_p99": stiff["delay_error_slave"][1],
                                     "free_ratio": free["delay_error_slave"][1] / floor["p99"],
                                     "stiff_ratio": stiff["delay_error_slave"][1] / floor["p99"],
                                     "lost": free["lost"] + stiff["lost"]})
    return [(cond, {k: statistics.median(r[k] for r in runs) for k in runs[0]}) for cond, runs in rounds.items()]


def _median(runs: list[dict], key: str, i: int | None = None, sub: str | None = None) -> float:
    vals = []
    for r in runs:
        v = r[key]
        if sub is not None:
            v = v[sub]
        if i is not None:
            v = v[i]
        vals.append(float(v))
    return statistics.median(vals)


def _triple(runs: list[dict], key: str) -> str:
    return " / ".join(f"{_median(runs, key, i):.3f}" for i in range(3))


def machine() -> str:
    try:
        model = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                     if line.startswith("model name"))
    except (OSError, StopIteration):
        model = platform.processor() or "?"
    return f"{os.cpu_count()} cores ({model}), Linux {platform.release()}, Python {platform.python_version()}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3, help="runs per configuration (medians are reported)")
    parser.add_argument("--configs", default="all", help="comma-separated indices into the configuration list")
    parser.add_argument("--baseline", default=None, metavar="COMMIT",
                        help="also run free 0 and stiff 0.1 (rt 20) on the code of COMMIT, interleaved, e.g. "
                             "d8d0735: the direct Cyclone DDS backend this tree dropped (needs "
                             "pip install cyclonedds==11.0.1)")
    parser.add_argument("--load", action="store_true",
                        help="also measure the floor, free 0 and stiff 0.1 (rt 20, both cores) under a CPU hog "
                             "(a busy loop per core on the normal scheduler), interleaved with the quiet runs")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bare_pair import run_pair

    ratios = measure_ratios(args.duration, args.repeat, args.load, run_pair)

    configs = CONFIGS if args.configs == "all" else [CONFIGS[int(i)] for i in args.configs.split(",")]
    floors = {}
    for taskset in (None, "0"):
        runs = []
        for i in range(args.repeat):
            print(f"bare pair{' pinned to cpu ' + taskset if taskset else ''} {i + 1}/{args.repeat} ...",
                  file=sys.stderr)
            runs.append(run_pair(args.duration, 20, taskset=taskset))
        floors[taskset] = runs
    results, baseline = [], []
    with tempfile.TemporaryDirectory(prefix="bench_graph_") as tmp:
        for env, delay, rt, taskset in configs:
            runs = []
            for i in range(args.repeat):
                print(f"running {env} {delay} rt {rt}{' taskset ' + taskset if taskset else ''} "
                      f"{i + 1}/{args.repeat} ...", file=sys.stderr)
                runs.append(run_graph(env, delay, rt, taskset, args.duration, Path(tmp), str(i)))
            results.append(((env, delay, rt, taskset), runs))
        if args.baseline:
            try:
                import cyclonedds  # noqa: F401
            except ImportError:
                raise SystemExit("--baseline needs the direct backend's package: pip install cyclonedds==11.0.1") from None
            benv = baseline_env(args.baseline, Path(tmp))
            for env, delay in (("free", "0"), ("stiff", "0.1")):
                pair = {"rclpy": [], "direct": []}
                for i in range(args.repeat):
                    print(f"baseline {env} {delay} {i + 1}/{args.repeat} ...", file=sys.stderr)
                    pair["rclpy"].append(run_graph(env, delay, 20, None, args.duration, Path(tmp), f"bn{i}"))
                    pair["direct"].append(run_graph(env, delay, 20, None, args.duration, Path(tmp), f"bo{i}", benv))
                baseline.append(((env, delay), pair))
            subprocess.run(["git", "-C", str(Path(__file__).resolve().parents[1]), "worktree", "prune"],
                           capture_output=True)

    def med(runs, path):
        vals = []
        for r in runs:
            v = r
            for p in path:
                v = v[p]
            vals.append(float(v))
        return statistics.median(vals)

    rmw = results[0][1][0]["rmw"] if results else "?"
    lines = [BEGIN, "## Node graph on rclpy (`bench/bench_graph.py`)", "",
             f"Measured {time.strftime('%Y-%m-%d')} on {machine()}, middleware rclpy "
             f"(ROS 2 Jazzy wheels from PyPI) on `{rmw}`, one invocation of "
             f"`bash scripts/dev.sh python bench/bench_graph.py --duration {args.duration:g} --repeat {args.repeat}`"
             f": every configuration below ran {args.repeat} times side by side with the floor, {args.duration:g} s "
             "each; the figures are medians over the runs of each run's p50 / p99 / max. `rt`: "
             "`--rt-priority` (master and slave loops at rt, channel at rt + 2, the middleware threads one above "
             "their loop, the recorder's at rt - 10; 0: the normal scheduler). `cpu 0`: the whole graph pinned to "
             "one core (`taskset -c 0`).", "",
             "**Floor** (`bench/bare_pair.py`): one JointState publisher at 500 Hz and one subscriber that wakes "
             "on each sample, same middleware, QoS and priority (20):", "",
             "| floor | one-hop latency p50 / p99 / max (ms) | lost | publisher CPU | subscriber CPU | "
             "empty 500 Hz loop CPU |", "| --- | --- | --- | --- | --- | --- |"]
    for taskset, runs in floors.items():
        lines.append(
            f"| bare pair{' (cpu 0)' if taskset else ''} | "
            + " / ".join(f"{med(runs, ('subscriber', 'latency_ms', k)):.3f}" for k in ("p50", "p99", "max"))
            + f" | {med(runs, ('subscriber', 'lost')):.0f} | {med(runs, ('publisher', 'cpu_fraction')):.3f} | "
              f"{med(runs, ('subscriber', 'cpu_fraction')):.3f} | {med(runs, ('empty_loop', 'cpu_fraction')):.3f} |")
    floor_p99 = med(floors[None], ("subscriber", "latency_ms", "p99"))
    lines += ["", "**The two goals against the floor**, each round the bare pair, `free 0` and `stiff 0.1` (rt 20, "
              "both cores) back to back" + (", quiet and under a CPU hog (a busy loop per core on the normal "
              "scheduler) in alternate rounds" if args.load else "") + f"; medians over {args.repeat} rounds of "
              "each round's figures and ratios. Goal: both ratios <= 2.", "",
              "| condition | floor one hop p50 / p99 (ms) | free 0: two hops at the slave p50 / p99 (ms) | "
              "two-hop p99 / floor p99 | stiff 0.1: delay error p99 at the slave (ms) | delay error p99 / floor p99 "
              "| lost |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for cond, r in ratios:
        lines.append(f"| {cond} | {r['floor_p50']:.3f} / {r['floor_p99']:.3f} | {r['free_p50']:.3f} / "
                     f"{r['free_p99']:.3f} | **{r['free_ratio']:.2f}** | {r['stiff_p99']:.3f} | "
                     f"**{r['stiff_ratio']:.2f}** | {r['lost']:.0f} |")
    lines += ["", "**Timing** (ms):", "",
              "| run | rt | cpu | master period | slave period | rate (Hz) | master wake late | slave wake late "
              "| overruns |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (env, delay, rt, taskset), runs in results:
        lines.append(f"| {env} {delay} | {rt} | {taskset or 'both'} | {_triple(runs, 'master_period')} | "
                     f"{_triple(runs, 'slave_period')} | {_median(runs, 'master_rate_Hz'):.2f} | "
                     f"{_triple(runs, 'master_late')} | {_triple(runs, 'slave_late')} | "
                     f"{_median(runs, 'overruns'):.0f} |")
    lines += ["", "**Delay** experienced at the slave minus the delay requested (ms; the slave's middleware "
              "reception time of `/slave/master_state` minus its stamp; in the bag: the recorder's). For `free 0` "
              "this is the zero-delay latency of the two hops master -> channel -> slave. Messages: published, "
              "and lost (published - recorded; readers' sequence gaps):", "",
              "| run | rt | cpu | at the slave p50 / p99 / max | in the bag p50 / p99 / max | p99 / floor p99 | "
              "published | lost | seq. gaps |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (env, delay, rt, taskset), runs in results:
        lines.append(f"| {env} {delay} | {rt} | {taskset or 'both'} | {_triple(runs, 'delay_error_slave')} | "
                     f"{_triple(runs, 'delay_error_bag')} | {_median(runs, 'delay_error_slave', 1) / floor_p99:.1f} | "
                     f"{_median(runs, 'published'):.0f} | {_median(runs, 'lost'):.0f} | "
                     f"{_median(runs, 'reader_lost'):.0f} |")
    lines += ["", "**CPU** per node, fraction of one core during the run:", "",
              "| run | rt | cpu | master | slave | channel | recorder | total |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (env, delay, rt, taskset), runs in results:
        cells = [statistics.median(r["cpu"][k] for r in runs) for k in NODES]
        lines.append(f"| {env} {delay} | {rt} | {taskset or 'both'} | " + " | ".join(f"{c:.3f}" for c in cells)
                     + f" | {sum(cells):.3f} |")
    if baseline:
        lines += ["", f"**Against the direct Cyclone DDS backend** this tree dropped (the code of commit "
                  f"`{args.baseline}`, `PNEU_MIDDLEWARE=cyclonedds`, Python `cyclonedds` 11.0.1, its own QoS: "
                  "reliable streams), each pair of runs back to back, rt 20, both cores:", "",
                  "| run | backend | delay error at the slave p50 / p99 / max (ms) | period p99 (ms) | CPU master / "
                  "slave / channel / recorder | total CPU | lost |", "| --- | --- | --- | --- | --- | --- | --- |"]
        for (env, delay), pair in baseline:
            for name, runs in pair.items():
                cells = [statistics.median(r["cpu"][k] for r in runs) for k in NODES]
                lines.append(f"| {env} {delay} | {'rclpy (this tree)' if name == 'rclpy' else 'direct Cyclone DDS'} | "
                             f"{_triple(runs, 'delay_error_slave')} | {_median(runs, 'master_period', 1):.3f} | "
                             + " / ".join(f"{c:.3f}" for c in cells) + f" | {sum(cells):.3f} | "
                             f"{_median(runs, 'lost'):.0f} |")
    lines += ["", END]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        path = write_section("bench_graph", text)
        print(f"updated {path}", file=sys.stderr)
    json.dump({"floors": {str(k): v for k, v in floors.items()},
               "results": [[list(c), r] for c, r in results]}, sys.stderr if False else open(
                   Path(tempfile.gettempdir()) / "bench_graph_last.json", "w"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
