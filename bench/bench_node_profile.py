"""Where a node's CPU goes, on a running graph: per thread and per library (``perf``).

    bash scripts/dev.sh python bench/bench_node_profile.py [--scenario ENV DELAY] [--window S] [--no-write]

Starts ``python -m pneu_sim.orchestrate ENV DELAY`` (default ``stiff 0.1``),
waits until the run is under way, and over a window of ``--window`` seconds
(default 5) measures each node:

* CPU per thread, fraction of one core, from ``/proc/PID/task/*/schedstat``:
  the node's one Python thread (the loop) against the middleware's threads
  (Fast DDS's receive, event and flow-control threads);
* with ``perf record -e cpu-clock`` on the slave and the channel (when
  ``perf`` is installed and allowed), the share of the samples per shared
  object: the Python interpreter, Fast DDS and rcl/rmw/rclpy, the kernel
  (system calls, the scheduler, the UDP stack), numpy/numba and the C library;
  and the kernel's top symbols.

It answers "where would a faster node save": the interpreter's share is what
a compiled loop (rclcpp) would remove, the kernel's what fewer writes per
period would. Writes its section of ``BENCHMARKS.md``.
"""
from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "pneu_graph"))
from benchmarks_md import markers, write_section  # noqa: E402
from graph_procs import wait_nodes  # noqa: E402

BEGIN, END = markers("bench_node_profile")
NODES = {"pneu_master.node": "master", "pneu_slave.node": "slave", "pneu_channel.node": "channel",
         "pneu_msgs_py.recorder": "recorder"}
PROFILED = ("slave", "channel")
GROUPS = [  # (label, substrings of a shared object's name), first match wins
    ("Python interpreter", ("python3", "libpython")),
    ("Fast DDS (libfastrtps, libfastcdr)", ("fastrtps", "fastcdr", "fastdds")),
    ("rcl, rmw, rclpy, typesupport", ("librcl", "librmw", "_rclpy", "rosidl", "librcutils", "libtracetools")),
    ("kernel", ("[kernel",)),
    ("C/C++ runtime (libc, libstdc++)", ("libc.so", "libc-", "libstdc++", "libm.so", "libgcc", "ld-linux")),
    ("numpy, numba (the plant kernel)", ("numpy", "numba", "libopenblas", "_multiarray", "__pycache__", "llvm")),
]


def _threads(pid: int) -> dict[int, tuple[str, int]]:
    out = {}
    for t in os.listdir(f"/proc/{pid}/task"):
        try:
            name = Path(f"/proc/{pid}/task/{t}/comm").read_text().strip()
            run_ns = int(Path(f"/proc/{pid}/task/{t}/schedstat").read_text().split()[0])
        except OSError:
            continue
        out[int(t)] = (name, run_ns)
    return out


def thread_split(pid: int, before: dict, after: dict, window_s: float) -> dict[str, float]:
    """Core fraction per thread group: ``loop`` (the process's main thread) and each other thread name."""
    shares: dict[str, float] = defaultdict(float)
    for tid, (name, run_ns) in after.items():
        start = before.get(tid, (name, 0))[1]
        label = "loop (Python)" if tid == pid else re.sub(r"\.\d+$", ".PORT", name)
        shares[label] += (run_ns - start) / 1e9 / window_s
    return dict(shares)


def _perf_ok() -> bool:
    if shutil.which("perf") is None:
        return False
    res = subprocess.run(["perf", "stat", "-e", "cpu-clock", "true"], capture_output=True, text=True)
    return res.returncode == 0


def perf_dso_shares(data: Path) -> tuple[dict[str, float], list[tuple[str, float]], str]:
    """Share of samples per group of shared objects, the kernel's top symbols, and the sample count."""
    res = subprocess.run(["perf", "report", "-i", str(data), "--stdio", "--sort", "dso,sym", "--no-children",
                          "-q", "--percent-limit", "0"], capture_output=True, text=True)
    by_group: dict[str, float] = defaultdict(float)
    kernel_syms: dict[str, float] = defaultdict(float)
    for line in res.stdout.splitlines():
        parts = line.split()
        if len(parts) < 3 or not parts[0].endswith("%"):
            continue
        pct = float(parts[0].rstrip("%"))
        dso = parts[1]
        sym = " ".join(parts[3:]) if len(parts) > 3 else "?"
        group = next((g for g, keys in GROUPS if any(k in dso for k in keys)), "other")
        by_group[group] += pct
        if group == "kernel":
            kernel_syms[sym] += pct
    full = subprocess.run(["perf", "report", "-i", str(data), "--stdio", "--sort", "dso"],
                          capture_output=True, text=True).stdout
    found = re.search(r"^# Samples: (\S+) of event", full, re.M)
    count = found.group(1) if found else "?"
    top = sorted(kernel_syms.items(), key=lambda kv: -kv[1])[:6]
    return dict(by_group), top, count


def measure(env: str, delay: str, window_s: float, tmp: Path) -> dict:
    cmd = [sys.executable, "-m", "pneu_sim.orchestrate", env, delay, "--duration", str(2 * window_s + 8.0),
           "--out", str(tmp / "bag")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        pids = {NODES[m]: p for m, p in wait_nodes(proc.pid, tuple(NODES), timeout=60.0).items()}
        # the run starts once every node matched its peers; its progress lines say so
        end = time.monotonic() + 60.0
        while time.monotonic() < end:
            line = proc.stderr.readline()
            if "running" in line and "%" in line:
                break
        time.sleep(1.0)
        # first window: CPU per thread, undisturbed; second window: perf on the profiled nodes
        before = {role: _threads(pid) for role, pid in pids.items()}
        time.sleep(window_s)
        after = {role: _threads(pid) for role, pid in pids.items()}
        perf_runs = {}
        if _perf_ok():
            for role in PROFILED:
                out = tmp / f"perf_{role}.data"
                perf_runs[role] = (out, subprocess.Popen(
                    ["perf", "record", "-q", "-e", "cpu-clock", "-F", "4000", "-p", str(pids[role]), "-o", str(out),
                     "--", "sleep", str(window_s)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        for _, p in perf_runs.values():
            p.wait(timeout=60)
        proc.stderr.read()
        proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 15)
            proc.wait(timeout=30)
    threads = {role: thread_split(pids[role], before[role], after[role], window_s) for role in pids}
    perf = {role: perf_dso_shares(path) for role, (path, _) in perf_runs.items()}
    return {"threads": threads, "perf": perf, "exit": proc.returncode}


def render(env: str, delay: str, window_s: float, result: dict) -> str:
    cpu = platform.processor() or platform.machine()
    try:
        model = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                     if line.startswith("model name"))
    except (OSError, StopIteration):
        model = cpu
    lines = [BEGIN, "## Where a node's CPU goes (`bench/bench_node_profile.py`)", "",
             f"Measured {time.strftime('%Y-%m-%d')} on {os.cpu_count()} cores ({model}), Linux {platform.release()}, "
             f"Python {platform.python_version()}: `orchestrate {env} {delay}`, default priorities, two windows of "
             f"{window_s:g} s in the middle of the run. First window: CPU per thread from "
             "`/proc/PID/task/*/schedstat`, fraction of one core; the loop is the node's one Python thread, the "
             "others are Fast DDS's (`dds.udp.PORT`: the receive thread of a UDP port).", "",
             "| node | total | loop (Python) | middleware threads |", "| --- | --- | --- | --- |"]
    for role in ("master", "slave", "channel", "recorder"):
        t = result["threads"].get(role, {})
        loop = t.get("loop (Python)", 0.0)
        others = sorted(((n, c) for n, c in t.items() if n != "loop (Python)" and c >= 0.002), key=lambda kv: -kv[1])
        lines.append(f"| {role} | {sum(t.values()):.3f} | {loop:.3f} | "
                     + (", ".join(f"`{n}` {c:.3f}" for n, c in others) or "-") + " |")
    if result["perf"]:
        lines += ["", "Second window: share of the CPU samples (`perf record -e cpu-clock -F 4000`, the whole "
                  "process, every thread) per shared object:", "", "| group | " + " | ".join(result["perf"]) + " |",
                  "| --- |" + " --- |" * len(result["perf"])]
        groups = [g for g, _ in GROUPS] + ["other"]
        for g in groups:
            lines.append(f"| {g} | " + " | ".join(f"{result['perf'][r][0].get(g, 0.0):.1f} %"
                                                  for r in result["perf"]) + " |")
        lines.append("| samples | " + " | ".join(str(result["perf"][r][2]) for r in result["perf"]) + " |")
        for role, (_, top, _) in result["perf"].items():
            lines.append("")
            lines.append(f"Kernel's top symbols, {role}: " + ", ".join(f"`{s}` {p:.1f} %" for s, p in top) + ".")
    else:
        lines += ["", "(`perf` not available or not allowed here: no per-library split.)"]
    lines.append(END)
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", nargs=2, default=["stiff", "0.1"], metavar=("ENV", "DELAY"))
    parser.add_argument("--window", type=float, default=5.0, metavar="S")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    env, delay = args.scenario
    with tempfile.TemporaryDirectory(prefix="node_profile_") as tmp:
        result = measure(env, delay, args.window, Path(tmp))
    text = render(env, delay, args.window, result)
    print(text)
    if not args.no_write:
        print(f"wrote {write_section('bench_node_profile', text)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
