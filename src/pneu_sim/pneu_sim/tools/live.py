"""Live view in Foxglove: the contract's topics over the Foxglove WebSocket protocol.

``python -m pneu_sim.live [BAG] [--host H] [--port P] [--display-rate HZ] [--rate R] [--loop] [--now] [--domain-id N]``

Without ``BAG`` it joins the ROS graph (``ROS_DOMAIN_ID`` or ``--domain-id``,
the orchestrator's discovery by default) as the node ``pneu_live`` and serves
what the graph publishes; with ``BAG`` it serves a recorded bag at its
recorded timing (``--rate`` 2: twice as fast; ``--loop``: again and again),
from the first client's first subscription (it says so on the console;
``--now``: at once).
Open ``ws://127.0.0.1:8765`` (the default; another address or port only with
``--host``/``--port``) in the Foxglove app: "Open connection", "Foxglove
WebSocket", and import the layout ``src/pneu_sim/foxglove/pneu_teleop.json``
(positions, forces, valve inputs, pressures, modes, experienced delay).

Each contract topic is a channel with its ROS 2 type as a ``ros2msg`` schema
(the Jazzy definition) and the CDR bytes as they were on the wire, so the
app decodes them without plugins.  Two derived channels,
``/live/delay_master_to_slave_ms`` and ``/live/delay_slave_to_master_ms``
(``std_msgs/msg/Float64``), give the delay each relayed sample experienced
(reception time - its stamp).

A well-behaved watcher: it is its own process, subscribes best effort to the
streams (a reader that cannot hold a writer up, see
:mod:`pneu_msgs_py.fastdds`), takes what arrived at the display rate
(``--display-rate``, default 50 Hz; 0: every sample) and forwards the latest
sample of each stream (:class:`Decimator`; status, ``/scenario`` and
``/slave/enable`` are never decimated), and the server keeps at most
:data:`BACKLOG` messages per client, dropping the oldest for a slow client.
``orchestrate --live`` runs it beside the graph, on the run's domain.
"""
from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from pneu_sim.analysis.bagdata import BagError
from pneu_sim.base.cli import run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.tools.replay import at_recorded_timing

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
DEFAULT_DISPLAY_HZ = 50.0
BACKLOG = 256
"""Messages kept per connected client; beyond that the oldest data message is dropped."""
DELAY_TOPICS = {"/slave/master_state": "/live/delay_master_to_slave_ms",
                "/master/slave_state": "/live/delay_slave_to_master_ms"}
LAYOUT = Path(__file__).resolve().parents[2] / "foxglove" / "pneu_teleop.json"


@dataclass
class Decimator:
    """What to forward for display: the latest sample of each stream per display period, every event.

    Parameters
    ----------
    display_hz : float
        Display rate, Hz (0: forward every sample).
    events : iterable of str
        Topics never decimated (status, ``/scenario``, ``/slave/enable``).
    """

    display_hz: float
    events: Iterable[str] = ()
    _latest: dict[str, tuple[bytes, int, int]] = field(default_factory=dict)
    _queue: list[tuple[str, bytes, int, int]] = field(default_factory=list)
    _next_ns: int | None = None
    offered: int = 0
    forwarded: int = 0

    def __post_init__(self) -> None:
        if not (self.display_hz >= 0.0 and self.display_hz < 1e6):
            raise ValueError(f"display_hz must be >= 0, got {self.display_hz!r}")
        self.events = frozenset(self.events)

    def offer(self, topic: str, data: bytes, t_ns: int, received_ns: int | None = None) -> None:
        """A sample arrived: ``t_ns`` its display time, ``received_ns`` its reception time (default ``t_ns``)."""
        self.offered += 1
        item = (data, t_ns, t_ns if received_ns is None else received_ns)
        if self.display_hz == 0.0 or topic in self.events:
            self._queue.append((topic, *item))
        else:
            self._latest[topic] = item

    def emit(self, now_ns: int) -> list[tuple[str, bytes, int, int]]:
        """What to forward at ``now_ns``, as ``(topic, data, t_ns, received_ns)``: events at once, the
        streams' latest once per display period."""
        out, self._queue = self._queue, []
        if self._latest:
            if self._next_ns is None or now_ns >= self._next_ns:
                out += [(t, d, ts, rx) for t, (d, ts, rx) in self._latest.items()]
                self._latest = {}
                period = int(1e9 / self.display_hz)
                self._next_ns = now_ns + period if self._next_ns is None else max(self._next_ns + period, now_ns)
        self.forwarded += len(out)
        return out


class FoxgloveSink:
    """A Foxglove WebSocket server with one channel per contract topic and the derived delay channels."""

    def __init__(self, host: str, port: int, topics: Iterable[str]) -> None:
        import foxglove
        from rosbags.typesys import Stores, get_typestore

        from pneu_msgs_py import topics as T

        ts = get_typestore(Stores.ROS2_JAZZY)

        def schema(ros_type: str):
            text, _ = ts.generate_msgdef(ros_type, ros_version=2)
            return foxglove.Schema(name=ros_type, encoding="ros2msg", data=text.encode())

        self.subscribed = threading.Event()
        """Set at a client's first subscription to a channel."""
        subscribed = self.subscribed

        class Listener(foxglove.ServerListener):
            def on_subscribe(self, client, channel) -> None:
                subscribed.set()

        try:
            self.server = foxglove.start_server(name="pneu_live", host=host, port=port, message_backlog_size=BACKLOG,
                                                server_listener=Listener())
        except Exception as exc:  # the SDK raises its own error types (address in use, bad host)
            raise ScenarioError("--port", f"cannot serve on {host}:{port}: {exc}") from None
        self.channels = {t: foxglove.Channel(t, schema=schema(T.TOPICS[t].ros_type), message_encoding="cdr")
                         for t in topics}
        f64 = schema("std_msgs/msg/Float64")
        self.delay_channels = {src: foxglove.Channel(dst, schema=f64, message_encoding="cdr")
                               for src, dst in DELAY_TOPICS.items() if src in self.channels}
        self.port = self.server.port

    def log(self, topic: str, data: bytes, log_ns: int, received_ns: int | None = None) -> None:
        """Forward one message at ``log_ns``; for a relayed state, also the delay it experienced
        (``received_ns`` - its stamp)."""
        from pneu_msgs_py import cdr

        self.channels[topic].log(data, log_time=log_ns)
        ch = self.delay_channels.get(topic)
        if ch is not None:
            stamp = cdr.header_stamp_ns(data)
            if stamp is not None:
                ch.log(cdr.serialize_float64(((received_ns or log_ns) - stamp) / 1e6), log_time=log_ns)

    def close(self) -> None:
        for ch in (*self.channels.values(), *self.delay_channels.values()):
            ch.close()
        self.server.stop()


def _events() -> set[str]:
    from pneu_msgs_py import topics as T

    return {T.SCENARIO, T.SLAVE_ENABLE, T.MASTER_STATUS, T.SLAVE_STATUS, T.CHANNEL_STATUS, T.RECORDER_STATUS}


def serve_graph(sink: FoxgloveSink, topics: list[str], display_hz: float, stop: threading.Event,
                announce: bool = False) -> Decimator:
    """Serve the live graph until ``stop``: take at the display rate, forward what :class:`Decimator` says."""
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.fastdds import discovery_env
    from pneu_msgs_py.middleware import create_node
    from pneu_msgs_py.node_runtime import say
    from pneu_sim.model.params import params_dir

    os.environ.update(discovery_env(dict(os.environ), params_dir()))
    node = create_node("pneu_live")
    dec = Decimator(display_hz, _events())
    try:
        subs = {t: node.subscription(T.TOPICS[t], depth=200) for t in topics}
        period = 1.0 / display_hz if display_hz > 0 else 0.005
        said = False
        while not stop.is_set():
            stop.wait(period)
            now = time.time_ns()
            for topic, sub in subs.items():
                for data, received in sub.take():
                    dec.offer(topic, data, received)
            for topic, data, t, received in dec.emit(now):
                sink.log(topic, data, t, received)
            node.serve()
            if announce and not said and all(subs[t].matched() for t in topics if t in (T.MASTER_STATE,
                                                                                        T.SLAVE_STATE)):
                say("READY")
                said = True
    finally:
        node.close()
    return dec


def bag_messages(bag: Path, topics: list[str]) -> Iterator[tuple[str, int, bytes]]:
    from pneu_msgs_py.bag import BagReader

    yield from BagReader(bag).raw_messages(topics)


def serve_bag(sink: FoxgloveSink, bag: Path, topics: list[str], display_hz: float, rate: float, loop: bool,
              stop: threading.Event, wait_for_client: bool = True) -> Decimator:
    """Serve ``bag`` at its recorded timing (scaled by ``rate``), log times shifted to now; from a client's
    first subscription (``wait_for_client``), so that a viewer who connects late sees the bag from its start."""
    dec = Decimator(display_hz, _events())
    if wait_for_client:
        print("waiting for a Foxglove client: the playback starts at its first subscription", file=sys.stderr,
              flush=True)
        while not stop.is_set() and not sink.subscribed.wait(0.1):
            pass
        if stop.is_set():
            return dec
    print(f"playing {bag}" + (" (again and again)" if loop else ""), file=sys.stderr, flush=True)
    while not stop.is_set():
        for topic, log_ns, data, due in at_recorded_timing(bag_messages(bag, topics), rate, time.time_ns, stop.wait,
                                                           min_wait_ns=1_000_000):
            if stop.is_set():
                break
            dec.offer(topic, data, due, log_ns)  # the delay shown is the recorded one: log time - stamp
            for t, d, ts, received in dec.emit(due):
                sink.log(t, d, ts, received)
        for t, d, ts, received in dec.emit(time.time_ns() + 10**12):
            sink.log(t, d, ts, received)
        if not loop:
            break
    return dec


def _topics(bag: Path | None, asked: list[str] | None) -> list[str]:
    from pneu_msgs_py import topics as T

    if bag is None:
        chosen = asked or [t for t in T.TOPICS]
        unknown = [t for t in chosen if t not in T.TOPICS]
        if unknown:
            raise ScenarioError("--topics", f"not topics of the contract: {', '.join(unknown)}")
        return chosen
    from pneu_msgs_py.bag import BagReader

    if not (bag / "metadata.yaml").is_file():
        raise BagError(f"{bag}: not a rosbag2 directory (no metadata.yaml)")
    info = BagReader(bag).topics()
    chosen = asked or [t for t in info if t in T.TOPICS]
    unknown = [t for t in chosen if t not in info or t not in T.TOPICS]
    if unknown:
        raise ScenarioError("--topics", f"not contract topics of {bag}: {', '.join(unknown)}")
    return chosen


def _number(name: str, text: str, lo: float, hi: float) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ScenarioError(name, f"not a number: {text!r}") from None
    if not lo <= v < hi:
        raise ScenarioError(name, f"must be in [{lo:g}, {hi:g}), got {text}")
    return v


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.live", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", nargs="?", type=Path, default=None, metavar="BAG",
                        help="serve this bag at its recorded timing (default: the live graph)")
    parser.add_argument("--host", default=DEFAULT_HOST, help=f"address to serve on (default {DEFAULT_HOST})")
    parser.add_argument("--port", default=str(DEFAULT_PORT), help=f"port (default {DEFAULT_PORT}; 0: any free one)")
    parser.add_argument("--display-rate", default=str(DEFAULT_DISPLAY_HZ), metavar="HZ",
                        help=f"streams forwarded at most this often, Hz (default {DEFAULT_DISPLAY_HZ:g}; 0: every sample)")
    parser.add_argument("--rate", default="1.0", help="bag playback speed factor (default 1)")
    parser.add_argument("--loop", action="store_true", help="play the bag again and again until Ctrl-C")
    parser.add_argument("--now", action="store_true",
                        help="play the bag at once (default: at the first client's first subscription)")
    parser.add_argument("--topics", nargs="+", default=None, help="only these topics")
    parser.add_argument("--domain-id", default=None, metavar="N", help="ROS 2 domain (default ROS_DOMAIN_ID)")
    parser.add_argument("--stdin", action="store_true",
                        help="the orchestrator's protocol: READY once matched, STOP on stdin ends")
    args = parser.parse_args(argv)
    port = int(_number("--port", args.port, 0, 65536))
    display = _number("--display-rate", args.display_rate, 0.0, 1e4)
    rate = _number("--rate", args.rate, 1e-3, 1e6)
    if args.domain_id is not None:
        if not args.domain_id.isdigit() or not 0 <= int(args.domain_id) <= 232:
            raise ScenarioError("--domain-id", f"must be an integer in [0, 232], got {args.domain_id!r}")
        os.environ["ROS_DOMAIN_ID"] = args.domain_id
    if args.bag is None and (args.rate != "1.0" or args.loop or args.now):
        raise ScenarioError("--rate" if args.rate != "1.0" else "--loop" if args.loop else "--now", "only with a BAG")
    topics = _topics(args.bag, args.topics)
    stop = threading.Event()
    import signal

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    if args.stdin:
        def read_stdin() -> None:
            for line in sys.stdin:
                if line.strip() == "STOP":
                    break
            stop.set()

        threading.Thread(target=read_stdin, daemon=True).start()
    sink = FoxgloveSink(args.host, port, topics)
    where = f"ws://{args.host}:{sink.port}"
    print(f"serving {'the live graph' if args.bag is None else args.bag} on {where} "
          f"({len(topics)} topics, display rate {display:g} Hz); layout: {LAYOUT}", file=sys.stderr, flush=True)
    try:
        if args.bag is None:
            dec = serve_graph(sink, topics, display, stop, announce=args.stdin)
        else:
            dec = serve_bag(sink, args.bag, topics, display, rate, args.loop, stop, wait_for_client=not args.now)
    finally:
        sink.close()
    print(f"forwarded {dec.forwarded} of {dec.offered} messages", file=sys.stderr)
    if args.stdin:
        import json

        from pneu_msgs_py.node_runtime import say

        say("DONE " + json.dumps({"node": "pneu_live", "url": where, "offered": dec.offered,
                                  "forwarded": dec.forwarded}))
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
