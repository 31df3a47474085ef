"""Replay a bag on the middleware with its recorded timing, like ``ros2 bag play``.

``python -m pneu_sim.replay BAG [--rate R] [--topics T ...] [--domain-id N] [--loop] [--start stdin]``

Republishes every message of the contract's topics in the bag (CDR bytes
untouched, so stamps are the recorded ones) at its log time, scaled by
``--rate`` (2: twice as fast), on ``ROS_DOMAIN_ID`` or ``--domain-id``, so live
tools (Foxglove, PlotJuggler, rqt, ``ros2 topic echo``) can watch a run.
Topics not in the contract are skipped and listed.  The publishing itself goes
through :mod:`pneu_msgs_py.middleware` (imported only when replaying); discovery
is the orchestrator's (:func:`pneu_msgs_py.fastdds.discovery_env`: this host
only) unless your environment chose a range or a Fast DDS profile.

By default it waits up to 2 s for a reader of each topic, then
:data:`MATCH_SETTLE_S`, and plays.  ``--start stdin`` is for a program that must
see every sample: the replay prints ``READY`` once each of its publishers has a
reader, and plays when ``START`` arrives on its stdin (the program sends it once
its own readers have matched the replay's writers).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

from pneu_sim.analysis.bagdata import BagError
from pneu_sim.base.cli import run_command
from pneu_sim.base.errors import ScenarioError

MATCH_SETTLE_S = 0.5
"""After the publishers have matched their readers, wait this long before the first sample, s."""


def at_recorded_timing(messages: Iterable[tuple[str, int, bytes]], rate: float, clock_ns: Callable[[], int],
                       sleep_s: Callable[[float], object], min_wait_ns: int = 0) -> Iterator[tuple[str, int, bytes, int]]:
    """``(topic, log_ns, data, due_ns)`` of each of ``messages`` (log order) when it falls due.

    A message is due its log time after the first message's, divided by ``rate``, after the start
    (``clock_ns()`` when the first is read, ns); a wait longer than ``min_wait_ns`` is slept with
    ``sleep_s(seconds)`` before it is yielded.
    """
    start, first = clock_ns(), None
    for topic, log_ns, data in messages:
        if first is None:
            first = log_ns
        due = start + int((log_ns - first) / rate)
        wait = due - clock_ns()
        if wait > min_wait_ns:
            sleep_s(wait / 1e9)
        yield topic, log_ns, data, due


def replay(bag: Path, rate: float = 1.0, topics: list[str] | None = None, loop: bool = False,
           progress: bool = False, match_timeout_s: float = 2.0, wait_start=None) -> dict[str, int]:
    """Publish the bag's messages with their recorded timing; return the count per topic.

    ``wait_start``: None (wait up to ``match_timeout_s`` for a reader of each
    topic, then :data:`MATCH_SETTLE_S`), or a callable that blocks until the
    caller says start, called once every publisher has a reader.
    """
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.bag import BagReader
    from pneu_msgs_py.middleware import create_node

    if not (bag / "metadata.yaml").is_file():
        raise BagError(f"{bag}: not a rosbag2 directory (no metadata.yaml)")
    reader = BagReader(bag)
    info = reader.topics()
    if topics:
        unknown = [t for t in topics if t not in info]
        if unknown:
            raise ScenarioError("--topics", f"not in {bag}: {', '.join(unknown)}")
    chosen = [t for t in (topics or info) if t in T.TOPICS]
    skipped = [t for t in (topics or info) if t not in T.TOPICS]
    if skipped:
        print(f"skipping topics outside the contract: {', '.join(skipped)}", file=sys.stderr)
    from pneu_msgs_py.fastdds import discovery_env
    from pneu_sim.model.params import params_dir

    os.environ.update(discovery_env(dict(os.environ), params_dir()))  # like orchestrate: this host only
    node = create_node("pneu_replay")
    counts = {t: 0 for t in chosen}
    try:
        pubs = {t: node.publisher(T.TOPICS[t]) for t in chosen}
        if wait_start is not None:  # the caller knows when its readers have matched: wait for its word
            while not all(p.matched() for p in pubs.values()):
                time.sleep(0.02)
            wait_start()
        else:
            end = time.monotonic() + match_timeout_s  # give subscribers a moment to match
            while time.monotonic() < end and not all(p.matched() for p in pubs.values()):
                time.sleep(0.02)
            # a best-effort reader takes samples only from writers it has matched too, which can come a
            # little after the writer has matched it: wait that out, or the first samples are lost
            time.sleep(MATCH_SETTLE_S)
        while True:
            for topic, _log_ns, data, _due in at_recorded_timing(reader.raw_messages(chosen), rate, time.monotonic_ns,
                                                                  time.sleep):
                pubs[topic].publish(data)
                counts[topic] += 1
            if not loop:
                break
        time.sleep(MATCH_SETTLE_S)  # the last samples still in flight reach their readers before the writer goes
    finally:
        node.close()
    return counts


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.replay", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", type=Path, metavar="BAG")
    parser.add_argument("--rate", default="1.0", help="playback speed factor (default 1)")
    parser.add_argument("--topics", nargs="+", default=None, help="only these topics")
    parser.add_argument("--domain-id", default=None, metavar="N", help="DDS domain (default ROS_DOMAIN_ID)")
    parser.add_argument("--loop", action="store_true", help="play again and again until Ctrl-C")
    parser.add_argument("--start", choices=("auto", "stdin"), default="auto",
                        help="auto (default): play once readers had 2 s to match; stdin: print READY when each "
                             "topic has a reader, play on START")
    args = parser.parse_args(argv)
    try:
        rate = float(args.rate)
    except ValueError:
        raise ScenarioError("--rate", f"not a number: {args.rate!r}") from None
    if not (rate > 0 and rate < 1e6):
        raise ScenarioError("--rate", f"must be > 0, got {args.rate}")
    if args.domain_id is not None:
        if not args.domain_id.isdigit() or not 0 <= int(args.domain_id) <= 232:
            raise ScenarioError("--domain-id", f"must be an integer in [0, 232], got {args.domain_id!r}")
        os.environ["ROS_DOMAIN_ID"] = args.domain_id
    counts = replay(args.bag, rate, args.topics, args.loop, wait_start=_stdin_start if args.start == "stdin" else None)
    print(f"replayed {sum(counts.values())} messages on {len(counts)} topics from {args.bag}")
    return 0


def _stdin_start() -> None:
    print("READY", flush=True)
    for line in sys.stdin:
        if line.strip() == "START":
            return
    raise ScenarioError("--start", "stdin closed before START")


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
