"""Pre-flight: measure the link between the two hosts as the nodes will use it, and answer go or no-go.

``python -m pneu_sim.preflight --serve --interface ADDR --peers A,B --domain-id N`` on one host (the slave's),
``python -m pneu_sim.preflight --peer ADDR --interface ADDR --domain-id N [--duration S]
[--expected-delay S] [--json]`` on the other.

The prober sends a ``sensor_msgs/msg/JointState`` sample at the control rate (500 Hz) with the nodes' QoS
(best effort, depth 10, :data:`pneu_msgs_py.topics.QOS_STREAM`), stamped with a session of its own
(``header.frame_id``: the responder counts and answers each prober apart), and the deployment's discovery profile
(UDP on ``--interface`` only, unicast to the peers); the responder answers each at once.  Four time stamps a
sample (sent and received on each side, the receptions stamped by the middleware on arrival, as the nodes'
delays are) give, as NTP does:

* the round trip ``(t4 - t1) - (t3 - t2)``, and the clock offset of the responder's host
  ``((t2 - t1) + (t3 - t4)) / 2`` from the samples of least round trip (the least queueing, so the least
  asymmetry);
* the one-way delay each way (each sample's, the offset removed): mean, p50, p99, max, its standard
  deviation, and its jitter: the standard deviation of the samples between p1 and p99 (the tails, a
  host's hiccups, are in p99 and max; they do not swamp the link's own spread);
* the loss each way (the responder counts what it received; the prober, what came back), and the longest
  run of consecutive losses.

Go, when for the configured expected delay (``--expected-delay``, default ``params/teleop.yaml``'s
``expected_delay_s`` of the slave) and the safety limits (``params/safety.yaml``) every one of these holds:
the one-way p99 below ``expected_delay_s + stale_margin_s`` (else samples are rejected as stale); the
longest loss run shorter than ``timeout_s`` (else the watchdog holds the slave); the clock offset below
``future_tolerance_s`` (else samples are rejected as from the future); the loss below 5 % either way.  Exit
code 0 for go, 1 for no-go (the failed checks are named), 2 for a bad argument.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from pneu_sim.base.cli import integer_in, number_in, run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.loader import load_model

RATE_HZ = 500.0
MAX_LOSS = 0.05
"""Largest loss either way a go allows (beyond it the control loops run on every other sample)."""
DRAIN_S = 1.0
"""After the last probe, how long the prober waits for the answers still in flight, s."""


def _ipv4(flag: str, text: str) -> str:
    import ipaddress

    try:
        return str(ipaddress.IPv4Address(text.strip()))
    except ValueError:
        raise ScenarioError(flag, f"{text!r} is not an IPv4 address") from None


def _node(name: str, interface: str, peers: list[str], domain: int, tmp: str) -> Any:
    """A middleware node on ``domain`` with the deployment's profile for ``interface`` and ``peers``."""
    from pneu_msgs_py.fastdds import profile_xml
    from pneu_msgs_py.middleware import create_node

    profile = Path(tmp) / "fastdds.xml"
    profile.write_text(profile_xml(interface, peers))
    os.environ.pop("ROS_STATIC_PEERS", None)
    os.environ.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="SYSTEM_DEFAULT",
                      FASTRTPS_DEFAULT_PROFILES_FILE=str(profile))
    return create_node(name, [])


def serve(interface: str, peers: list[str], domain: int, duration_s: float = 0.0, progress: bool = True) -> int:
    """Answer probes until stopped (SIGINT/SIGTERM) or ``duration_s`` (0: forever); return how many."""
    from pneu_msgs_py import cdr
    from pneu_msgs_py import topics as T

    stop = {"now": False}

    def on_signal(*_: Any) -> None:
        stop["now"] = True

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    with tempfile.TemporaryDirectory(prefix="pneu_preflight_") as tmp:
        node = _node("pneu_preflight_responder", interface, peers, domain, tmp)
        try:
            sub = node.subscription(T.PREFLIGHT_PING_TOPIC)
            pub = node.publisher(T.PREFLIGHT_PONG_TOPIC)
            ros_type = T.PREFLIGHT_PING_TOPIC.ros_type
            counts: dict[str, int] = {}  # probes received, per prober's session (header.frame_id)
            answered = 0
            if progress:
                print(f"pre-flight responder on {interface} (domain {domain}): answering probes", file=sys.stderr,
                      flush=True)
            end = time.monotonic() + duration_s if duration_s > 0 else math.inf
            while not stop["now"] and time.monotonic() < end:
                node.wait([sub], 100_000_000)
                while (got := sub.take_one()) is not None:
                    data, t2 = got
                    try:
                        msg: Any = cdr.deserialize(data, ros_type)
                        session, seq = str(msg.header.frame_id), float(msg.position[0])
                    except (cdr.CdrError, IndexError, AttributeError):
                        continue
                    counts[session] = counts.get(session, 0) + 1
                    answered += 1
                    t3 = time.time_ns()
                    pub.publish(cdr.joint_state_serializer("pong", session)(t2, seq, (t3 - t2) / 1e9,
                                                                            float(counts[session])))
        finally:
            node.close()
    return answered


def probe(peer: str, interface: str, domain: int, duration_s: float, discovery_s: float = 30.0,
          progress: bool = True) -> dict[str, Any]:
    """Probe ``peer`` at :data:`RATE_HZ` for ``duration_s``; the link's figures (:func:`link_figures`)."""
    from pneu_msgs_py import cdr
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.node_runtime import LoopClock

    peers = sorted({interface, peer})
    with tempfile.TemporaryDirectory(prefix="pneu_preflight_") as tmp:
        node = _node("pneu_preflight_prober", interface, peers, domain, tmp)
        try:
            import secrets

            session = secrets.token_hex(8)  # this probe's: the answers to another prober's are not counted
            pub = node.publisher(T.PREFLIGHT_PING_TOPIC)
            sub = node.subscription(T.PREFLIGHT_PONG_TOPIC, depth=1000)
            read = cdr.joint_state_reader("pong", session)
            ping = cdr.joint_state_serializer("ping", session)
            end = time.monotonic() + discovery_s
            while pub.matched() < 1 or sub.matched() < 1:
                if time.monotonic() > end:
                    raise ProbeError(f"no responder at {peer} within {discovery_s:g} s (is "
                                     "'python -m pneu_sim.preflight --serve' running there, on the same domain?)")
                time.sleep(0.01)
            time.sleep(0.5)  # the responder's writer matched us too
            if progress:
                print(f"probing {peer} at {RATE_HZ:g} Hz for {duration_s:g} s", file=sys.stderr, flush=True)
            period = int(round(1e9 / RATE_HZ))
            n = int(round(duration_s * RATE_HZ))
            sent = np.zeros(n, dtype=np.int64)
            rows: list[tuple[int, int, float, float, int]] = []  # seq, t2, t3 - t2 (s), count, t4

            def take() -> None:
                while (got := sub.take_one()) is not None:
                    data, t4 = got
                    s = read(data)
                    if s is not None and 0 <= s[1] < n:
                        rows.append((int(s[1]), s[0], s[2], s[3], t4))

            clock = LoopClock(time.time_ns() + period, period)
            import threading

            never = threading.Event()
            for k in range(n):
                clock.wait_next(never)
                t1 = time.time_ns()
                sent[k] = t1
                pub.publish(ping(t1, float(k), 0.0, 0.0))
                take()
            end = time.monotonic() + DRAIN_S
            while time.monotonic() < end:
                node.wait([sub], 10_000_000)
                take()
        finally:
            node.close()
    return link_figures(sent, rows)


class ProbeError(RuntimeError):
    """The pre-flight cannot measure (no responder)."""


def link_figures(sent_ns: np.ndarray, rows: list[tuple[int, int, float, float, int]]) -> dict[str, Any]:
    """The link's figures from the probes' send times and the answers.

    Parameters
    ----------
    sent_ns : ndarray of int
        t1 of probe k (the prober's clock), ns.
    rows : list of (seq, t2_ns, turnaround_s, responder_count, t4_ns)
        Each answer: the probe's number, its reception at the responder (the responder's clock), the
        responder's time from reception to answer, how many probes it had received, the answer's
        reception at the prober.
    """
    n = int(sent_ns.size)
    if not rows:
        return {"probes": n, "answers": 0, "loss_to_peer": 1.0, "loss_from_peer": 1.0}
    seq = np.array([r[0] for r in rows], dtype=np.int64)
    t1 = sent_ns[seq].astype(np.float64)
    t2 = np.array([r[1] for r in rows], dtype=np.float64)
    t3 = t2 + 1e9 * np.array([r[2] for r in rows])
    t4 = np.array([r[4] for r in rows], dtype=np.float64)
    received_by_peer = int(max(r[3] for r in rows))
    rtt = (t4 - t1) - (t3 - t2)
    best = rtt <= np.quantile(rtt, 0.05)
    offset = float(np.median(((t2 - t1) + (t3 - t4))[best]) / 2.0)  # responder's clock minus the prober's
    out_ms = (t2 - t1 - offset) / 1e6
    back_ms = (t4 - t3 + offset) / 1e6
    answered = np.zeros(n, dtype=bool)
    answered[seq] = True
    lost = ~answered
    runs, longest = 0, 0
    for x in lost:
        runs = runs + 1 if x else 0
        longest = max(longest, runs)

    def stats(v: np.ndarray) -> dict[str, float]:
        lo, hi = np.percentile(v, [1, 99])
        core = v[(v >= lo) & (v <= hi)]
        return {"mean_ms": float(np.mean(v)), "p50_ms": float(np.percentile(v, 50)),
                "p99_ms": float(hi), "max_ms": float(np.max(v)), "std_ms": float(np.std(v)),
                "jitter_ms": float(np.std(core))}

    return {"probes": n, "answers": len(rows), "received_by_peer": received_by_peer,
            "loss_to_peer": 1.0 - received_by_peer / n, "loss_from_peer": 1.0 - len(rows) / max(1, received_by_peer),
            "longest_loss_run_periods": longest, "round_trip_ms": stats(rtt / 1e6),
            "to_peer": stats(out_ms), "from_peer": stats(back_ms), "clock_offset_ms": offset / 1e6}


def verdict(fig: dict[str, Any], expected_delay_s: float, safety: Any, period_s: float) -> list[str]:
    """The checks a go needs that ``fig`` fails (empty: go), each one line with the figure and the limit."""
    failed = []
    if fig.get("answers", 0) == 0:
        return ["no answer came back"]
    stale_ms = 1e3 * (expected_delay_s + safety.stale_margin_s)
    for way in ("to_peer", "from_peer"):
        p99 = fig[way]["p99_ms"]
        if p99 > stale_ms:
            failed.append(f"one-way delay {way.replace('_', ' ')} p99 {p99:.2f} ms > expected_delay_s + "
                          f"stale_margin_s = {stale_ms:.1f} ms: samples would be rejected as stale")
        loss = fig[f"loss_{way}"]
        if loss > MAX_LOSS:
            failed.append(f"loss {way.replace('_', ' ')} {100 * loss:.2f} % > {100 * MAX_LOSS:g} %")
    run_ms = fig["longest_loss_run_periods"] * period_s * 1e3
    if run_ms >= safety.timeout_s * 1e3:
        failed.append(f"longest loss run {run_ms:.0f} ms >= timeout_s {1e3 * safety.timeout_s:.0f} ms: the "
                      "watchdog would hold the slave")
    if abs(fig["clock_offset_ms"]) >= 1e3 * safety.future_tolerance_s:
        failed.append(f"clock offset {fig['clock_offset_ms']:+.3f} ms >= future_tolerance_s "
                      f"{1e3 * safety.future_tolerance_s:g} ms: synchronize the clocks (chrony, PTP)")
    return failed


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.preflight",
                                     description="Measure the link between the two hosts (one-way delay, jitter, "
                                                 "loss, clock offset) at 500 Hz with the nodes' QoS; go or no-go.")
    parser.add_argument("--serve", action="store_true", help="answer probes (run this on the other host first)")
    parser.add_argument("--peer", default=None, metavar="ADDR", help="probe the responder at this address")
    parser.add_argument("--interface", required=True, metavar="ADDR", help="this host's IPv4 address on the link")
    parser.add_argument("--peers", default=None, metavar="A,B", help="--serve: the addresses of both hosts")
    parser.add_argument("--domain-id", default="0", metavar="N", help="DDS domain (default 0)")
    parser.add_argument("--duration", default=None, metavar="S", help="probing time, s (default 10; --serve: "
                                                                      "answering time, default 0: until Ctrl-C)")
    parser.add_argument("--expected-delay", default=None, metavar="S",
                        help="the channel's one-way delay the nodes will be given, s (default teleop.yaml's)")
    parser.add_argument("--params-dir", default=None, metavar="DIR", help="parameter directory")
    parser.add_argument("--json", action="store_true", help="print the figures and the verdict as one JSON object")
    args = parser.parse_args(argv)
    interface = _ipv4("--interface", args.interface)
    domain = integer_in("--domain-id", args.domain_id, 0, 230)
    duration_text = args.duration if args.duration is not None else (0 if args.serve else 10)
    if args.serve == (args.peer is not None):
        raise ScenarioError("--serve/--peer", "give one: --serve on one host, --peer ADDR on the other")
    if args.serve:
        duration = number_in("--duration", duration_text, 0.0, 86400.0, " s")
        peers = [_ipv4("--peers", a) for a in (args.peers or interface).split(",") if a.strip()]
        if interface not in peers:
            raise ScenarioError("--peers", f"must include this host's --interface {interface}")
        n = serve(interface, peers, domain, duration_s=duration, progress=not args.json)
        if args.json:
            print(json.dumps({"answered": n}))
        return 0
    peer = _ipv4("--peer", args.peer)
    duration = number_in("--duration", duration_text, 1.0, 3600.0, " s")
    model = load_model(args.params_dir)
    if args.expected_delay is not None:
        expected = number_in("--expected-delay", args.expected_delay, 0.0, 60.0, " s")
    else:
        from pneu_sim.model.params import read_parameter_file

        expected = float(read_parameter_file(Path(model.source) / "teleop.yaml", "pneu_slave")["expected_delay_s"])
    try:
        fig = probe(peer, interface, domain, duration, progress=not args.json)
    except ProbeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    failed = verdict(fig, expected, model.safety, model.period_ns / 1e9)
    result = {**fig, "peer": peer, "expected_delay_s": expected, "go": not failed, "failed": failed}
    if args.json:
        print(json.dumps(result, sort_keys=True))
    else:
        print(report(result))
    return 0 if not failed else 1


def report(r: dict[str, Any]) -> str:
    """The figures and the verdict as text."""
    lines = [f"link to {r['peer']}: {r['probes']} probes at {RATE_HZ:g} Hz, {r['answers']} answered"]
    if r.get("answers"):
        for way, label in (("to_peer", "one-way to peer  "), ("from_peer", "one-way from peer")):
            s = r[way]
            lines.append(f"{label}  mean {s['mean_ms']:.3f}  p50 {s['p50_ms']:.3f}  p99 {s['p99_ms']:.3f}  "
                         f"max {s['max_ms']:.3f} ms, jitter {s['jitter_ms']:.3f} ms (std within p1-p99)")
        lines.append(f"loss               to peer {100 * r['loss_to_peer']:.2f} %, from peer "
                     f"{100 * r['loss_from_peer']:.2f} %, longest run {r['longest_loss_run_periods']} periods")
        lines.append(f"clock offset       {r['clock_offset_ms']:+.3f} ms (the peer's clock minus this host's)")
    lines.append(f"expected delay     {r['expected_delay_s']:g} s")
    lines.append("GO" if r["go"] else "NO-GO: " + "; ".join(r["failed"]))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
