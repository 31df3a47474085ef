"""Benchmark: watched runs and a run under a CPU hog, beside an unobserved run.

    bash scripts/dev.sh python bench/bench_watchers.py [--repeat N] [--no-write]

``orchestrate stiff 0.1 --duration 8`` (default priorities) with, in turn:

* nobody watching;
* (a) two watchers stopped with SIGSTOP once matched (reliable and best effort, every topic);
* (b) two watchers taking 50 ms per message (reliable and best effort, every topic);
* (c) a best-effort watcher at full rate on every topic;
* (d) ``--live`` with a Foxglove WebSocket client subscribed to every channel;
* (a) again with the graph on ROS 2's ``LOCALHOST`` range instead of the project's Fast DDS profile
  (shared memory among the processes): what the profile prevents;
* a CPU hog, one busy process per core at normal priority, with the default priorities and with the
  normal scheduler (``--rt-priority 0``: what a machine without the privilege gets).

The watchers are ``tests/pneu_graph/watcher.py`` (plain rclpy, LOCALHOST). Figures per case, medians over
``--repeat`` runs: the longest publish call of any node, period p99 and max, delay error p99 at the slave,
free-motion tracking, messages lost.  Writes its section of ``BENCHMARKS.md``.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks_md import markers, write_section

ROOT = Path(__file__).resolve().parents[1]
WATCHER = ROOT / "tests" / "pneu_graph" / "watcher.py"
BEGIN, END = markers("bench_watchers")
ARGS = ["stiff", "0.1", "--duration", "8"]


def _watcher(domain: int, *args: str) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.Popen([sys.executable, str(WATCHER), *args], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=env, start_new_session=True)


def _matched(w: subprocess.Popen) -> None:
    end = time.monotonic() + 90
    while time.monotonic() < end:
        line = w.stdout.readline()
        if not line or line.strip() == "MATCHED":
            return


def _hog() -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True)
            for _ in range(os.cpu_count() or 2)]


def _kill(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGCONT)
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait(10)


def run_case(case: str, tmp: Path, tag: str) -> dict:
    from pneu_sim.tools.orchestrate import free_domain

    domain = free_domain()
    extra, env = [], dict(os.environ)
    watchers: list[subprocess.Popen] = []
    hogs: list[subprocess.Popen] = []
    client = None
    if case in ("stopped", "stopped_shm"):
        watchers = [_watcher(domain, "--reliability", r, "--topics", "all") for r in ("reliable", "best_effort")]
    elif case == "slow":
        watchers = [_watcher(domain, "--reliability", r, "--topics", "all", "--sleep-ms", "50")
                    for r in ("reliable", "best_effort")]
    elif case == "full_rate":
        watchers = [_watcher(domain, "--reliability", "best_effort", "--topics", "all")]
    if case == "stopped_shm":
        env = {k: v for k, v in env.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    if case == "live":
        import socket

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        extra = ["--live", f"127.0.0.1:{port}"]
    if case == "hog_rt0":
        extra = ["--rt-priority", "0"]
    if case.startswith("hog"):
        hogs = _hog()
    run = subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", *ARGS, "--domain-id", str(domain),
                            "--out", str(tmp / f"{case}_{tag}"), "--json", *extra],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        for w in watchers:
            _matched(w)
        if case.startswith("stopped"):
            for w in watchers:
                os.killpg(w.pid, signal.SIGSTOP)
        if case == "live":
            sys.path.insert(0, str(ROOT / "tests"))
            from foxglove_client import FoxgloveClient

            from pneu_msgs_py import topics as T

            client = FoxgloveClient(f"ws://{extra[1]}", timeout_s=90)
            client.read_until_advertised(list(T.TOPICS), timeout_s=90)
            client.subscribe(sorted(client.channels))
            client.receive(300, timeout_s=60)
        out, err = run.communicate(timeout=300)
    finally:
        if client is not None:
            client.close()
        _kill([run, *watchers, *hogs])
    if run.returncode != 0:
        raise SystemExit(f"case {case} failed: {err[-800:]}")
    r = json.loads(out)
    nodes = r["nodes"]
    worst = max((n for k, n in nodes.items() if "publish_max_ms" in n and k != "pneu_live"),
                key=lambda n: n["publish_max_ms"])
    return {"publish_max_ms": worst["publish_max_ms"], "publish_max_where": f"{worst['node']} {worst['publish_max_topic']}",
            "period_p99_ms": max(r["period_ms"][s]["p99"] for s in ("master", "slave")),
            "period_max_ms": max(r["period_ms"][s]["max"] for s in ("master", "slave")),
            "delay_error_p99_ms": nodes["pneu_slave"]["delay_p99_ms"] - 100.0,
            "free_tracking_rms_mm": r["free_tracking_rms_mm"],
            "lost": sum(c["published"] - c["recorded"] for c in r["counts"].values())
            + nodes["pneu_recorder"].get("lost_total", 0)}


CASES = [("unobserved", "nobody watching"),
         ("stopped", "(a) two watchers SIGSTOPped (reliable, best effort), every topic"),
         ("slow", "(b) two watchers at 50 ms per message (reliable, best effort), every topic"),
         ("full_rate", "(c) a best-effort watcher at full rate, every topic"),
         ("live", "(d) `--live` with a Foxglove client on every channel"),
         ("stopped_shm", "(a) with the graph on `LOCALHOST` (shared memory), not the project's profile"),
         ("hog", "CPU hog: a busy process per core, default priorities (rt 20)"),
         ("hog_rt0", "CPU hog, normal scheduler (`--rt-priority 0`)")]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--cases", default=",".join(c for c, _ in CASES))
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_graph import machine

    chosen = args.cases.split(",")
    results: dict[str, list[dict]] = {c: [] for c in chosen}
    with tempfile.TemporaryDirectory(prefix="bench_watch_") as tmp:
        for i in range(args.repeat):
            for case in chosen:
                print(f"{case} {i + 1}/{args.repeat} ...", file=sys.stderr)
                results[case].append(run_case(case, Path(tmp), str(i)))
    lines = [BEGIN, "## Watchers and a CPU hog (`bench/bench_watchers.py`)", "",
             f"Measured {time.strftime('%Y-%m-%d')} on {machine()}, one invocation of "
             f"`bash scripts/dev.sh python bench/bench_watchers.py --repeat {args.repeat}`: "
             f"`orchestrate {' '.join(ARGS)}` per case, the cases interleaved, medians over {args.repeat} runs. "
             "Watchers: `tests/pneu_graph/watcher.py`, plain rclpy with ROS 2's `LOCALHOST` range. Longest publish: "
             "the longest single publish call of any node over the run (the median run's; where).", "",
             "| case | longest publish (ms) | where | period p99 / max (ms) | delay error p99 (ms) | free tracking (mm) | lost |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for case, label in CASES:
        if case not in results:
            continue
        runs = results[case]
        def med(k: str, runs=runs) -> float:
            return statistics.median(r[k] for r in runs)
        where = sorted(runs, key=lambda r: r["publish_max_ms"])[len(runs) // 2]["publish_max_where"]
        lines.append(f"| {label} | {med('publish_max_ms'):.2f} | {where} | {med('period_p99_ms'):.2f} / "
                     f"{med('period_max_ms'):.1f} | {med('delay_error_p99_ms'):.2f} | "
                     f"{med('free_tracking_rms_mm'):.4f} | {med('lost'):.0f} |")
    lines += ["", END]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        print(f"updated {write_section('bench_watchers', text)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
