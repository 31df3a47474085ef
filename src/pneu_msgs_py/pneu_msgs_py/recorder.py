"""Recorder node: every topic of the contract into a rosbag2 MCAP directory.

``pneu_recorder --ros-args -p output:=DIR [-p scenario_file:=FILE] [-p start:=stdin]``

The DDS-side equivalent of ``ros2 bag record -s mcap`` for the contract:
each message is written as received (CDR bytes untouched), log time = receive
time on this host's clock.  With ``scenario_file`` it also publishes that
file's YAML once on ``/scenario`` (transient local), so the bag and late
joiners get it.  SIGINT, SIGTERM or ``STOP`` on stdin finalize the bag
(summary, ``metadata.yaml``); it then prints ``DONE {"recorded": {...}}``.
With ``start:=stdin`` it prints ``READY`` once every expected topic has a
matched publisher (the orchestrator waits for that before starting the run).
``rt_priority`` runs the receiving threads under SCHED_FIFO (the bag writing
stays on the normal scheduler), so that log times are arrival times even
when the control nodes run under SCHED_FIFO too.
"""
from __future__ import annotations

import collections
import json
import sys
import threading
import time
from pathlib import Path

from . import cdr, topics as T
from .bag import BagWriter
from .middleware import create_node
from .node_runtime import NodeArgumentError, Parameters, node_main, parse_ros_args, say, set_realtime


class RecorderNode:
    """Subscribes to every contract topic and writes what it receives."""

    def __init__(self, argv: list[str]) -> None:
        name, given, _rest = parse_ros_args(argv, "pneu_recorder")
        p = Parameters(name, given)
        p.declare({"output": "", "scenario_file": "", "start": "auto", "rt_priority": 0})
        p.check_unknown()
        rt = p.int("rt_priority", 0, 98)
        self.name = name
        out = p.str("output")
        if not out:
            raise NodeArgumentError(f"{name}: parameter output: a bag directory is required")
        self.path = Path(out)
        if self.path.exists():
            raise NodeArgumentError(f"{name}: parameter output: {out} exists")
        scen = p.str("scenario_file")
        self.scenario = None
        if scen:
            try:
                self.scenario = Path(scen).read_text()
            except OSError as exc:
                raise NodeArgumentError(f"{name}: parameter scenario_file: cannot read {scen} ({exc.strerror})") from None
        self.start_mode = p.str("start", ("auto", "stdin"))
        self.stop = threading.Event()
        self.queue: collections.deque[tuple[str, int, bytes]] = collections.deque()
        self.counts = {t: 0 for t in T.TOPICS}
        # receiving threads (created with the participant) under SCHED_FIFO, so that messages are
        # stamped on arrival; the thread that writes the bag goes back to the normal scheduler
        set_realtime(rt, name)
        self.node = create_node(name)
        set_realtime(0, name)
        self.subs = {}
        for topic, spec in T.TOPICS.items():
            self.subs[topic] = self.node.subscribe(spec, lambda d, rx, t=topic: self.queue.append((t, rx, d)))
        self.pub_scenario = self.node.publisher(T.TOPICS[T.SCENARIO]) if self.scenario is not None else None
        # every stream has a publisher before the run; /scenario is ours, /slave/enable an operator's event
        self.expect = [t for t in T.TOPICS if t not in (T.SCENARIO, T.SLAVE_ENABLE)]

    def _ready(self) -> bool:
        return all(self.subs[t].matched() > 0 for t in self.expect)

    def run(self) -> int:
        bag = BagWriter(self.path)
        bag.open()
        try:
            if self.pub_scenario is not None:
                self.pub_scenario.publish(cdr.serialize_string(self.scenario))
            if self.start_mode == "stdin":
                threading.Thread(target=self._announce, daemon=True).start()
            while not self.stop.is_set() or self.queue:
                if not self.queue:
                    self.stop.wait(0.005)
                    continue
                topic, rx, data = self.queue.popleft()
                bag.write(topic, rx, data)
                self.counts[topic] += 1
        finally:
            bag.close()
        say("DONE " + json.dumps({"node": self.name, "bag": str(self.path), "recorded": self.counts}))
        return 0

    def _announce(self) -> None:
        while not self.stop.is_set() and not self._ready():
            time.sleep(0.01)
        if not self.stop.is_set():
            say("READY")
        for line in sys.stdin:
            if line.strip() == "STOP":
                break
        self.stop.set()


def main(argv: list[str] | None = None) -> None:
    node_main(RecorderNode, "pneu_recorder", argv)


if __name__ == "__main__":
    main()
