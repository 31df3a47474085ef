"""The floor of the graph's figures: a bare one-hop publisher/subscriber pair on the same middleware.

    bash scripts/dev.sh python bench/bare_pair.py [--duration S] [--rt-priority N] [--json]

Two processes on the nodes' middleware (:mod:`pneu_msgs_py.middleware`), the
nodes' QoS for the streams and the nodes' priorities: a publisher that wakes
every 2 ms at an absolute deadline and publishes one ``/master/state``
JointState (stamped at the wake), the way the master does; a subscriber that
blocks in the middleware's wait set and takes each sample as it arrives, the
way the channel does.  Reported: one-hop latency (take time - stamp, and the
middleware's reception time - stamp) p50/p99/max, samples lost, and the CPU
of each process (fraction of one core), plus the CPU of an empty 500 Hz loop
that publishes nothing (the cost of waking up alone).  Used by
``bench/bench_graph.py`` as the noise floor of the graph's figures.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time

PERIOD_NS = 2_000_000


def _cpu_s() -> float:
    t = os.times()
    return t.user + t.system


def _priorities(rt: int) -> None:
    from pneu_msgs_py.node_runtime import set_priorities

    set_priorities(rt, "bare_pair")


def publisher(duration_s: float, rt: int) -> dict:
    from pneu_msgs_py import cdr
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.middleware import create_node

    node = create_node("bare_pub")
    try:
        pub = node.publisher(T.TOPICS[T.MASTER_STATE])
        _priorities(rt)
        end = time.monotonic() + 20.0
        while pub.matched() < 1 and time.monotonic() < end:
            time.sleep(0.01)
        time.sleep(0.5)
        ser = cdr.joint_state_serializer("master", "")
        c0, t0, k = _cpu_s(), time.time_ns(), 0
        n = int(duration_s * 1e9 / PERIOD_NS)
        while k < n:
            due = t0 + k * PERIOD_NS
            now = time.time_ns()
            if due > now:
                time.sleep((due - now) / 1e9)
            now = time.time_ns()
            pub.publish(ser(now, 0.05, 0.0, 0.0))
            k += 1
        return {"sent": k, "cpu_fraction": (_cpu_s() - c0) / duration_s}
    finally:
        node.close()


def subscriber(duration_s: float, rt: int) -> dict:
    import numpy as np

    from pneu_msgs_py import topics as T
    from pneu_msgs_py.middleware import create_node

    node = create_node("bare_sub")
    try:
        sub = node.subscription(T.TOPICS[T.MASTER_STATE])
        _priorities(rt)
        took, rx, n = [], [], 0
        end = time.monotonic() + 20.0
        while sub.matched() < 1 and time.monotonic() < end:
            time.sleep(0.01)
        c0, t_end = _cpu_s(), time.monotonic() + duration_s + 1.5
        while time.monotonic() < t_end:
            node.wait([sub], 20_000_000)
            now = time.time_ns()
            for data, received in sub.take():
                sec, nsec = int.from_bytes(data[4:8], "little", signed=True), int.from_bytes(data[8:12], "little")
                stamp = sec * 1_000_000_000 + nsec
                took.append(now - stamp)
                rx.append(received - stamp)
                n += 1
        cpu = (_cpu_s() - c0) / (duration_s + 1.5)

        def pct(v: list[int]) -> dict:
            a = np.asarray(v, dtype=float) / 1e6
            return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)), "max": float(a.max())}

        return {"received": n, "lost": sub.lost, "cpu_fraction": cpu, "latency_ms": pct(took),
                "reception_latency_ms": pct(rx)}
    finally:
        node.close()


def empty_loop(duration_s: float, rt: int) -> dict:
    """A 500 Hz loop that only sleeps to its deadlines: the CPU of waking up."""
    _priorities(rt)
    c0, t0, k = _cpu_s(), time.time_ns(), 0
    while k < int(duration_s * 1e9 / PERIOD_NS):
        due = t0 + k * PERIOD_NS
        now = time.time_ns()
        if due > now:
            time.sleep((due - now) / 1e9)
        k += 1
    return {"cpu_fraction": (_cpu_s() - c0) / duration_s}


def run_pair(duration_s: float = 10.0, rt: int = 20, env: dict | None = None, taskset: str | None = None) -> dict:
    """Start the pair (and the empty loop) as processes; return their figures."""
    from pneu_sim.tools.orchestrate import free_domain, node_environment

    env = node_environment(free_domain(), env)
    pre = ["taskset", "-c", taskset] if taskset else []
    cmd = [*pre, sys.executable, __file__, "--role"]
    procs = {role: subprocess.Popen([*cmd, role, "--duration", str(duration_s), "--rt-priority", str(rt)],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
             for role in ("subscriber", "publisher")}
    out: dict = {}
    try:
        for role, p in procs.items():
            stdout, stderr = p.communicate(timeout=duration_s + 60)
            if p.returncode != 0:
                raise RuntimeError(f"bare pair {role} failed: {stderr[-400:]}")
            out[role] = json.loads(stdout)
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    loop = subprocess.run([*cmd, "empty_loop", "--duration", str(min(duration_s, 5.0)), "--rt-priority", str(rt)],
                          capture_output=True, text=True, env=env, timeout=60, check=True)
    out["empty_loop"] = json.loads(loop.stdout)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--rt-priority", type=int, default=20)
    parser.add_argument("--role", choices=("publisher", "subscriber", "empty_loop"))
    parser.add_argument("--taskset", default=None, help="CPU list for taskset (e.g. 0)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.role:
        fn = {"publisher": publisher, "subscriber": subscriber, "empty_loop": empty_loop}[args.role]
        print(json.dumps(fn(args.duration, args.rt_priority)))
        return 0
    res = run_pair(args.duration, args.rt_priority, taskset=args.taskset)
    if args.json:
        print(json.dumps(res))
    else:
        s = res["subscriber"]
        lat, rx = s["latency_ms"], s["reception_latency_ms"]
        print(f"one hop: take - stamp p50 {lat['p50']:.3f} p99 {lat['p99']:.3f} max {lat['max']:.3f} ms; "
              f"reception - stamp p50 {rx['p50']:.3f} p99 {rx['p99']:.3f} ms; "
              f"{s['received']} received, {s['lost']} lost")
        print(f"CPU: publisher {res['publisher']['cpu_fraction']:.3f}, subscriber {s['cpu_fraction']:.3f}, "
              f"empty 500 Hz loop {res['empty_loop']['cpu_fraction']:.3f} of a core")
    return 0


if __name__ == "__main__":
    threading.current_thread().name = "bare_pair"
    sys.exit(main())
