"""Channel node: relays the two state streams with delay, jitter and loss.

``pneu_channel [--ros-args -p delay_s:=0.1 -p jitter_s:=0.0 -p loss:=0.0 ...]``

``/master/state`` -> ``/slave/master_state`` and ``/slave/state`` ->
``/master/slave_state``.  Each sample is scheduled by :class:`pneu_sim.delay.DelayLine`
at ``header.stamp + delay`` (so the delay actually experienced,
receive time - stamp, is the one asked for, plus the last hop's latency) and
republished byte for byte, ``header.stamp`` unchanged.  A sample already late
on arrival goes out at once.  Statistics on ``/channel/status`` (10 Hz).

Parameters: ``delay_s``, ``jitter_s``, ``loss``, ``order`` (``fifo``/``latest``),
``seed``, ``duration_s`` (0: until stopped), ``start`` (``auto``/``stdin``),
``outage_start_s`` and ``outage_length_s`` (a cut link: every sample stamped in
that window after the run's start is dropped, both directions).
While running, ``delay_s``, ``jitter_s`` and ``loss`` can be changed: on
ROS 2 with ``ros2 param set /pneu_channel delay_s 0.05``; on plain DDS, with
``start:=stdin``, by the line ``SET <name> <value>`` on stdin (the
orchestrator's protocol).  New values apply to samples received afterwards.
"""
from __future__ import annotations

import dataclasses
import json
import struct
import sys
import threading
import time

import numpy as np

from pneu_msgs_py import topics as T
from pneu_msgs_py.middleware import create_node
from pneu_msgs_py.node_runtime import DelayStats, NodeArgumentError, Parameters, StartGate, log, node_main, \
    parse_ros_args, say, set_realtime, status_message

from pneu_sim.delay import ORDER_POLICIES, ChannelParams, DelayLine
from pneu_sim.params import InvalidField

_STAMP = struct.Struct("<iI")  # header.stamp right after the 4-byte encapsulation header
STATUS_PERIOD_S = 0.1
MAX_NAP_S = 0.001


def stamp_ns(data: bytes) -> int:
    """``header.stamp`` (ns) of a CDR-serialized stamped message."""
    sec, nsec = _STAMP.unpack_from(data, 4)
    return sec * 1_000_000_000 + nsec


class _Direction:
    """One direction: its delay line, its publisher, its counters."""

    def __init__(self, label: str, line: DelayLine, publish) -> None:
        self.label = label
        self.line = line
        self.publish = publish
        self.on_arrival = 0  # samples already due when they arrived (all of them at zero delay)
        self.release_late = DelayStats()


class ChannelNode:
    """The channel process."""

    def __init__(self, argv: list[str]) -> None:
        name, given, _rest = parse_ros_args(argv, "pneu_channel")
        p = Parameters(name, given)
        p.declare({"delay_s": 0.0, "jitter_s": 0.0, "loss": 0.0, "order": "fifo", "seed": 0,
                   "duration_s": 0.0, "start": "auto", "rt_priority": 0, "outage_start_s": 0.0,
                   "outage_length_s": 0.0})
        p.check_unknown()
        self.rt_priority = p.int("rt_priority", 0, 99)
        set_realtime(self.rt_priority, name)
        self.name = name
        self.params = self._channel_params(p)
        self.outage_s = (p.float("outage_start_s", 0.0, 1e6), p.float("outage_length_s", 0.0, 1e6))
        seed = p.int("seed", 0)
        self.duration_s = p.float("duration_s", 0.0, 1e6)
        self.stop = threading.Event()
        self.lock = threading.Lock()
        node = create_node(name)
        self.node = node
        rng_ms, rng_sm = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
        pub_s = node.publisher(T.TOPICS[T.SLAVE_MASTER_STATE])
        pub_m = node.publisher(T.TOPICS[T.MASTER_SLAVE_STATE])
        self.pub_status = node.publisher(T.TOPICS[T.CHANNEL_STATUS])
        self.to_slave = _Direction("to_slave", DelayLine(self.params, rng_ms), pub_s.publish)
        self.to_master = _Direction("to_master", DelayLine(self.params, rng_sm), pub_m.publish)
        self._pubs = (pub_s, pub_m)
        self.sub_m = node.subscribe(T.TOPICS[T.MASTER_STATE], lambda d, rx: self._on_sample(self.to_slave, d, rx))
        self.sub_s = node.subscribe(T.TOPICS[T.SLAVE_STATE], lambda d, rx: self._on_sample(self.to_master, d, rx))
        self.start_mode = p.str("start", ("auto", "stdin"))
        self.gate = StartGate(self.start_mode, self._peers_ready)
        node.watch_parameters({"delay_s": self.params.delay_ns / 1e9, "jitter_s": self.params.jitter_ns / 1e9,
                               "loss": self.params.loss}, self.set_parameter)

    @staticmethod
    def _channel_params(p: Parameters) -> ChannelParams:
        try:
            return ChannelParams(int(round(p.float("delay_s", 0.0, 60.0) * 1e9)),
                                 int(round(p.float("jitter_s", 0.0, 60.0) * 1e9)),
                                 p.float("loss", 0.0, 1.0), p.str("order", ORDER_POLICIES))
        except InvalidField as exc:
            raise NodeArgumentError(f"pneu_channel: parameter {exc.field.replace('_ns', '_s')}: {exc.reason}") from None

    def _peers_ready(self) -> bool:
        return all(x.matched() > 0 for x in (self.sub_m, self.sub_s, *self._pubs))

    def _on_sample(self, direction: _Direction, data: bytes, received_ns: int) -> None:
        with self.lock:
            release = direction.line.push(stamp_ns(data), data)
            if release is None:
                return
            if release <= received_ns:
                direction.on_arrival += 1
                for _, item in direction.line.pop_due(received_ns):
                    direction.publish(item)


    def _release_loop(self) -> None:
        """Publish each sample when it falls due.

        Sleeps with ``time.sleep`` (clock_nanosleep) up to the earliest
        deadline, at most ``MAX_NAP_S`` at a time so a new earliest deadline
        is noticed; the lock is not held while sleeping, so the receiving
        callbacks are never blocked by this thread.
        """
        if self.rt_priority > 0:
            set_realtime(min(99, self.rt_priority + 1), self.name)  # above the receiving threads
        while not self.stop.is_set():
            with self.lock:
                due = [d.line.next_release_ns() for d in (self.to_slave, self.to_master)]
            due = [x for x in due if x is not None]
            now = time.time_ns()
            if not due or min(due) > now:
                nap = (min(due) - now) / 1e9 if due else MAX_NAP_S
                time.sleep(min(nap, MAX_NAP_S))
                continue
            with self.lock:
                now = time.time_ns()
                for d in (self.to_slave, self.to_master):
                    for release, item in d.line.pop_due(now):
                        d.publish(item)
                        d.release_late.add(time.time_ns() - release)

    def set_parameter(self, name: str, value: str) -> bool:
        """Change ``delay_s``, ``jitter_s`` or ``loss`` while running; False if refused."""
        cur = self.params
        try:
            v = float(value)
            if name == "delay_s":
                new = dataclasses.replace(cur, delay_ns=int(round(v * 1e9)))
            elif name == "jitter_s":
                new = dataclasses.replace(cur, jitter_ns=int(round(v * 1e9)))
            elif name == "loss":
                new = dataclasses.replace(cur, loss=v)
            else:
                raise NodeArgumentError(f"cannot change {name!r} while running")
        except (ValueError, InvalidField, NodeArgumentError) as exc:
            log(self.name, f"SET {name} {value} refused: {exc}")
            return False
        with self.lock:
            self.params = new
            self.to_slave.line.set_params(new)
            self.to_master.line.set_params(new)
        log(self.name, f"{name} set to {value}")
        return True

    def _stdin_commands(self) -> None:
        for line in sys.stdin:
            parts = line.split()
            if len(parts) == 3 and parts[0] == "SET":
                self.set_parameter(parts[1], parts[2])
            elif parts[:1] == ["STOP"]:
                self.stop.set()
                return

    def _stats(self) -> dict[str, object]:
        out: dict[str, object] = {"delay_s": self.params.delay_ns / 1e9, "jitter_s": self.params.jitter_ns / 1e9,
                                  "loss": self.params.loss, "order": self.params.order}
        for d in (self.to_slave, self.to_master):
            st = d.line.stats
            out.update({f"{d.label}_release_late_" + k: v for k, v in d.release_late.summary_ms().items()})
            out.update({f"{d.label}_received": st.pushed, f"{d.label}_lost": st.lost, f"{d.label}_cut": st.cut,
                        f"{d.label}_released": st.released, f"{d.label}_stale": st.stale,
                        f"{d.label}_released_on_arrival": d.on_arrival, f"{d.label}_pending": len(d.line)})
        return out

    def run(self) -> int:
        t0 = self.gate.wait(self.stop)
        if t0 is None:
            return 0
        start, length = self.outage_s
        if length > 0.0:  # the outage window is relative to the run's start
            with self.lock:
                self.params = dataclasses.replace(self.params, outage_start_ns=t0 + int(round(start * 1e9)),
                                                  outage_length_ns=int(round(length * 1e9)))
                self.to_slave.line.set_params(self.params)
                self.to_master.line.set_params(self.params)
        releaser = threading.Thread(target=self._release_loop, name="release", daemon=True)
        releaser.start()
        if self.start_mode == "stdin":
            threading.Thread(target=self._stdin_commands, name="stdin", daemon=True).start()
        end = t0 + int(self.duration_s * 1e9) if self.duration_s > 0 else None
        next_status = t0
        while not self.stop.is_set():
            now = time.time_ns()
            if end is not None and now >= end:
                break
            if now >= next_status:
                with self.lock:
                    stats = self._stats()
                self.pub_status.publish(status_message(now, self.name, "running",
                                                       {k: str(v) for k, v in stats.items()}))
                next_status += int(STATUS_PERIOD_S * 1e9)
            self.stop.wait(min(0.02, max(0.0, (next_status - now) / 1e9)))
        self.stop.set()
        with self.lock:
            stats = self._stats()
        releaser.join(timeout=1.0)
        self.pub_status.publish(status_message(time.time_ns(), self.name, "stopped",
                                               {k: str(v) for k, v in stats.items()}))
        say("DONE " + json.dumps({"node": self.name, **stats}))
        return 0


def main(argv: list[str] | None = None) -> None:
    node_main(ChannelNode, "pneu_channel", argv)


if __name__ == "__main__":
    main()
