"""Recorder node: every topic of the contract into a rosbag2 MCAP directory.

``pneu_recorder --ros-args -p output:=DIR [-p scenario_file:=FILE] [-p start:=stdin] [-p flush_every_s:=0.25]``

The equivalent of ``ros2 bag record -s mcap`` for the contract: each message
is written as received (CDR bytes untouched) with log time = its reception
time, as the middleware stamped it on arrival (its receive thread, this
host's clock).  The loop takes what arrived every :data:`POLL_S` and writes it;
each subscription keeps :data:`HISTORY_DEPTH` samples, so a slow disk or a
busy core delays the writing, never the nodes, and loses nothing unless the
loop falls that far behind.  Every ``flush_every_s`` (0.25 s) it closes the
MCAP chunk and hands the bytes to the operating system, so a recorder killed at
any moment leaves a file that :mod:`pneu_msgs_py.recover` rebuilds, short of at
most the last ``flush_every_s`` + :data:`POLL_S` of messages.  A writer's
sequence numbers tell what was lost
(``lost`` per topic in ``DONE``).  With ``scenario_file`` it also publishes that
file's YAML once on ``/scenario`` (transient local), so the bag and late
joiners get it.  SIGINT, SIGTERM or ``STOP`` on stdin finalize the bag
(summary, ``metadata.yaml``); it then prints ``DONE {"recorded": {...}}``.
With ``start:=stdin`` it prints ``READY`` once every expected topic has a
matched publisher (the orchestrator waits for that before starting the run).
"""
from __future__ import annotations

import json
import threading
import time
from pathlib import Path

from . import cdr
from . import topics as T
from .bag import BagWriter
from .node_runtime import (
    NodeArgumentError,
    NodeProcess,
    Parameters,
    StdinCommands,
    log,
    node_main,
    say,
    set_priorities,
)
from .parameters import RECORDER_PARAMETERS

POLL_S = 0.01
"""The recorder takes and writes what arrived every this many seconds."""
QUIET_S = 0.2
"""At the end the recorder writes what still arrives until nothing has for this long, s."""
END_DRAIN_MAX_S = 2.0
"""... but for no longer than this, s (a publisher still running would keep it forever)."""

HISTORY_DEPTH = 1000
"""Reader history per topic, samples (2 s of a 500 Hz stream)."""
STATUS_EVERY_S = 1.0
"""Period of ``/recorder/status`` (and once more, ``stopped``, at the end), s."""



class RecorderNode(NodeProcess):
    """Subscribes to every contract topic and writes what it receives."""

    PARAMETERS = RECORDER_PARAMETERS

    def __init__(self, argv: list[str]) -> None:
        super().__init__("pneu_recorder", argv, RECORDER_PARAMETERS)

    def _setup(self, p: Parameters) -> None:
        name = self.name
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
        self.start_mode = p.str("start")
        self.flush_every_s = p.float("flush_every_s")
        self.commands = StdinCommands()
        self.hardware_id = str(self.path)
        self.counts = {t: 0 for t in T.TOPICS}
        self.subs = {topic: self.node.subscription(spec, HISTORY_DEPTH) for topic, spec in T.TOPICS.items()}
        self.pub_scenario = self.node.publisher(T.TOPICS[T.SCENARIO]) if self.scenario is not None else None
        self.pub_status = self.node.publisher(T.TOPICS[T.RECORDER_STATUS])
        # every stream has a publisher before the run; /scenario and /recorder/status are ours,
        # /slave/enable an operator's event
        self.expect = [t for t in T.TOPICS if t not in (T.SCENARIO, T.SLAVE_ENABLE, T.RECORDER_STATUS)]
        # the middleware's threads stamp arrivals: real-time; the thread that writes the bag: normal
        set_priorities(0, name, p.int("rt_priority"))

    def _ready(self) -> bool:
        return all(self.subs[t].matched() > 0 for t in self.expect)

    def ready(self) -> bool:
        return self._ready()

    def _drain(self, bag: BagWriter) -> int:
        """Write what arrived; how many messages that was."""
        write, counts, n = bag.write, self.counts, 0
        for topic, sub in self.subs.items():
            got = sub.take()
            if got:
                for data, received_ns in got:
                    write(topic, received_ns, data)
                counts[topic] += len(got)
                n += len(got)
        return n

    def _drain_until_quiet(self, bag: BagWriter) -> None:
        """At the end: write what arrives until nothing has for :data:`QUIET_S` (at most :data:`END_DRAIN_MAX_S`),
        so the samples still in flight when the recorder was told to stop are in the bag (a loaded machine
        delivers them late)."""
        now = time.monotonic()
        quiet_until, deadline = now + QUIET_S, now + END_DRAIN_MAX_S
        while (now := time.monotonic()) < min(quiet_until, deadline):
            time.sleep(POLL_S)
            if self._drain(bag):
                quiet_until = time.monotonic() + QUIET_S

    def run(self) -> int:
        bag = BagWriter(self.path)
        bag.open()
        log(self.name, f"recording to {self.path}")
        if self.start_mode != "lifecycle":
            self.started()  # it records from its start: active at once (lifecycle: a client activates it)
        try:
            if self.pub_scenario is not None and self.scenario is not None:
                self.pub_scenario.publish(cdr.serialize_string(self.scenario))
            if self.start_mode == "stdin":
                threading.Thread(target=self._announce, daemon=True).start()
            next_serve = next_status = next_flush = time.monotonic()
            while not self.stop.is_set():
                self.stop.wait(POLL_S)
                self._drain(bag)
                if self.flush_every_s > 0.0 and time.monotonic() >= next_flush:
                    bag.flush()
                    next_flush = time.monotonic() + self.flush_every_s
                if time.monotonic() >= next_serve:
                    self.node.serve()
                    next_serve += 0.1
                if time.monotonic() >= next_status:
                    self._status("recording")
                    next_status += STATUS_EVERY_S
            self._drain_until_quiet(bag)
            self._status("stopped")
            time.sleep(POLL_S)
            self._drain(bag)  # its own last status, into the bag
        finally:
            bag.close()
        lost = {t: s.lost for t, s in self.subs.items() if s.lost}
        say("DONE " + json.dumps({"node": self.name, "bag": str(self.path), "recorded": self.counts,
                                  "lost": lost, "lost_total": sum(lost.values()), **self.node.info}))
        return 0

    def _status(self, mode: str) -> None:
        """``/recorder/status``: what was recorded, and lost (a writer's sequence gaps), in total and per topic."""
        lost = {t: s.lost for t, s in self.subs.items() if s.lost}
        self.publish_status(self.pub_status, time.time_ns(), mode, {
            "recorded_total": str(sum(self.counts.values())), "lost_total": str(sum(lost.values())),
            **{f"lost {t}": str(n) for t, n in lost.items()}, **self.node.info},
            reason="messages lost" if lost else "", level=1 if lost and mode != "stopped" else None)

    def _announce(self) -> None:
        while not self.stop.is_set() and not self._ready():
            time.sleep(0.01)
        if not self.stop.is_set():
            say("READY")
        self.commands.on_stop(self.stop.set)
        self.commands.start()


def main(argv: list[str] | None = None) -> None:
    node_main(RecorderNode, "pneu_recorder", argv)


if __name__ == "__main__":
    main()
