"""Channel node: relays the two state streams with delay, jitter and loss.

``pneu_channel [--ros-args -p delay_s:=0.1 -p jitter_s:=0.0 -p loss:=0.0 ...]``

``/master/state`` -> ``/slave/master_state`` and ``/slave/state`` ->
``/master/slave_state``.  Each sample is scheduled by :class:`pneu_sim.control.delay.DelayLine`
at ``header.stamp + delay`` (so the delay actually experienced,
receive time - stamp, is the one asked for, plus the last hop's latency) and
republished byte for byte, ``header.stamp`` unchanged.  A sample already due
when it is taken (every sample at zero delay) goes out at once.  Statistics
on ``/channel/status`` (10 Hz).

One thread does everything: it blocks in the middleware's wait set until a
sample arrives or the earliest release falls due, takes one sample of each
direction in turn and schedules it (one due on arrival, as every sample at zero
delay, goes out at once, :meth:`pneu_sim.control.delay.DelayLine.offer`), releases
what fell due, and every 0.1 s publishes its status and answers the parameter
services.

Parameters: ``delay_s``, ``jitter_s``, ``loss``, ``order`` (``fifo``/``latest``),
``seed``, ``duration_s`` (0: until stopped), ``start`` (``auto``/``stdin``),
``rt_priority``, ``outage_start_s`` and ``outage_length_s`` (a cut link: every
sample stamped in that window after the run's start is dropped, both
directions).  ``delay_s``, ``jitter_s`` and ``loss`` can be changed while
running through the standard parameter services
(``ros2 param set /pneu_channel delay_s 0.05``, or a ``SetParameters`` call on
``/pneu_channel/set_parameters``); an invalid value is refused with its reason
and the running value stays.  New values apply to samples taken afterwards.
"""
from __future__ import annotations

import dataclasses
import gc
import json
import struct
import time

import numpy as np

from pneu_msgs_py import cdr
from pneu_msgs_py import topics as T
from pneu_msgs_py.middleware import publish_report
from pneu_msgs_py.node_runtime import (
    SERVE_EVERY_S,
    DelayStats,
    LatencyTrace,
    NodeArgumentError,
    NodeProcess,
    Parameters,
    StartGate,
    log,
    node_main,
    say,
    set_priorities,
)
from pneu_msgs_py.parameters import ParamSpec
from pneu_sim.config.node_params import declarations
from pneu_sim.control.delay import ChannelParams, DelayLine
from pneu_sim.model.params import InvalidField

STATUS_PERIOD_S = 0.1
MAX_WAIT_S = 0.02
"""Longest single wait, s (a stop request is noticed within it)."""

CHANNEL_PARAMETERS: tuple[ParamSpec, ...] = declarations("pneu_channel")
"""Every parameter of the node: the scenario's that reach it and its own (:mod:`pneu_sim.config.node_params`)."""
CHANGEABLE = ("delay_s", "jitter_s", "loss")


def stamp_ns(data: bytes) -> int:
    """``header.stamp`` (ns) of a CDR-serialized stamped message (:func:`pneu_msgs_py.cdr.header_stamp_ns`)."""
    stamp = cdr.header_stamp_ns(data)
    if stamp is None:
        raise struct.error(f"{len(data)} bytes hold no header stamp")
    return stamp


class _Direction:
    """One direction: its delay line, its publisher, its counters."""

    def __init__(self, label: str, line: DelayLine, publish) -> None:
        self.label = label
        self.line = line
        self.publish = publish
        self.on_arrival = 0  # samples already due when they arrived (all of them at zero delay)
        self.release_late = DelayStats()


class ChannelNode(NodeProcess):
    """The channel process."""

    PARAMETERS = CHANNEL_PARAMETERS
    hardware_id = "delay channel"

    def __init__(self, argv: list[str]) -> None:
        super().__init__("pneu_channel", argv, CHANNEL_PARAMETERS)

    def _setup(self, p: Parameters) -> None:
        node = self.node
        self.params = self._channel_params(p)
        self.outage_s = (p.float("outage_start_s"), p.float("outage_length_s"))
        seed = p.int("seed")
        self.duration_s = p.float("duration_s")
        rng_ms, rng_sm = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
        pub_s = node.publisher(T.TOPICS[T.SLAVE_MASTER_STATE])
        pub_m = node.publisher(T.TOPICS[T.MASTER_SLAVE_STATE])
        self.pub_status = node.publisher(T.TOPICS[T.CHANNEL_STATUS])
        self.to_slave = _Direction("to_slave", DelayLine(self.params, rng_ms), pub_s.publish)
        self.to_master = _Direction("to_master", DelayLine(self.params, rng_sm), pub_m.publish)
        self._pubs = (pub_s, pub_m)
        self.sub_m = node.subscription(T.TOPICS[T.MASTER_STATE])
        self.sub_s = node.subscription(T.TOPICS[T.SLAVE_STATE])
        self._inputs = ((self.sub_m, self.to_slave), (self.sub_s, self.to_master))
        self.trace = LatencyTrace.from_env(self.name)
        self.start_mode = p.str("start")
        self.gate = StartGate(self.start_mode, self._peers_ready, serve=node.serve, node=self.name,
                              on_start=self.started, lifecycle=self.lifecycle_start)
        self.gate.commands.on_stop(self._stop)
        set_priorities(p.int("rt_priority"), self.name)

    @staticmethod
    def _channel_params(p: Parameters) -> ChannelParams:
        try:
            return ChannelParams(int(round(p.float("delay_s") * 1e9)),
                                 int(round(p.float("jitter_s") * 1e9)),
                                 p.float("loss"), p.str("order"))
        except InvalidField as exc:
            raise NodeArgumentError(f"pneu_channel: parameter {exc.field.replace('_ns', '_s')}: {exc.reason}") from None

    def _peers_ready(self) -> bool:
        """Both inputs matched, and each relay matched its readers: one alone, all of the graph's when
        orchestrated (:data:`pneu_msgs_py.topics.GRAPH_READERS`)."""
        need = (lambda p: T.GRAPH_READERS[p.topic]) if self.start_mode != "auto" else (lambda p: 1)
        return self.sub_m.matched() > 0 and self.sub_s.matched() > 0 and all(
            p.matched() >= need(p) for p in (*self._pubs, self.pub_status))

    def ready(self) -> bool:
        return self._peers_ready()

    def _relay_arrivals(self, woke_ns: int) -> None:
        """Take what arrived, one sample of each direction in turn (the master's first), and schedule each;
        one already due (every sample at zero delay, or a late one) goes out at once, after a single take
        call, not after every pending sample was taken."""
        trace = self.trace
        pending = True
        while pending:
            pending = False
            for sub, d in self._inputs:
                got = sub.take_one()
                if got is None:
                    continue
                pending = True
                data, received = got
                now = time.time_ns()
                due = d.line.offer(stamp_ns(data), data, now)
                if due:
                    d.on_arrival += 1
                for _, item in due:
                    t_pub = time.time_ns() if trace else 0
                    d.publish(item)
                    if trace:
                        trace.mark(d.label, stamp_ns(item), received, woke_ns, now, t_pub, time.time_ns())

    def _release_due(self) -> None:
        for d in (self.to_slave, self.to_master):
            if d.line.next_release_ns() is None:
                continue
            for release, item in d.line.pop_due(time.time_ns()):
                d.publish(item)
                d.release_late.add(time.time_ns() - release)

    def _set_live(self, name: str, value: object) -> str | None:
        return self.set_parameter(name, value)

    def set_parameter(self, name: str, value: object) -> str | None:
        """Change ``delay_s``, ``jitter_s`` or ``loss`` while running; the reason if refused, else None."""
        cur = self.params
        try:
            if name not in CHANGEABLE:
                raise NodeArgumentError(f"cannot change {name!r} while running")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise NodeArgumentError(f"expected a number, got {value!r}")
            v = float(value)
            if name == "delay_s":
                new = dataclasses.replace(cur, delay_ns=int(round(v * 1e9)))
            elif name == "jitter_s":
                new = dataclasses.replace(cur, jitter_ns=int(round(v * 1e9)))
            else:
                new = dataclasses.replace(cur, loss=v)
        except (ValueError, OverflowError, InvalidField, NodeArgumentError) as exc:
            log(self.name, f"{name} := {value!r} refused: {exc}")
            return str(exc)
        self.params = new
        self.to_slave.line.set_params(new)
        self.to_master.line.set_params(new)
        log(self.name, f"{name} set to {value!r}")
        return None

    def _stop(self) -> None:
        self.stop.set()
        self.node.wake()

    def _stats(self, final: bool = False) -> dict[str, object]:
        out: dict[str, object] = {"delay_s": self.params.delay_ns / 1e9, "jitter_s": self.params.jitter_ns / 1e9,
                                  "loss": self.params.loss, "order": self.params.order}
        for d, sub in ((self.to_slave, self.sub_m), (self.to_master, self.sub_s)):
            st = d.line.stats
            out.update({f"{d.label}_release_late_" + k: v
                        for k, v in d.release_late.summary_ms(recent=not final).items()})
            out.update({f"{d.label}_received": st.pushed, f"{d.label}_lost": st.lost, f"{d.label}_cut": st.cut,
                        f"{d.label}_released": st.released, f"{d.label}_stale": st.stale,
                        f"{d.label}_released_on_arrival": d.on_arrival, f"{d.label}_pending": len(d.line),
                        f"{d.label}_lost_before": sub.lost})
        out.update(publish_report((*self._pubs, self.pub_status)))
        return out

    def _publish_status(self, now: int, mode: str) -> dict[str, object]:
        stats = self._stats(final=mode == "stopped")
        outage = self.params.outage_length_ns > 0 and 0 <= now - self.params.outage_start_ns < self.params.outage_length_ns
        self.publish_status(self.pub_status, now, mode, {**{k: str(v) for k, v in stats.items()}, **self.node.info},
                            reason="link cut (outage)" if outage and mode == "running" else "",
                            level=1 if outage and mode == "running" else None)
        return stats

    def run(self) -> int:
        t0 = self.gate.wait(self.stop)
        if t0 is None:
            return 0
        start, length = self.outage_s
        if length > 0.0:  # the outage window is relative to the run's start
            self.params = dataclasses.replace(self.params, outage_start_ns=t0 + int(round(start * 1e9)),
                                              outage_length_ns=int(round(length * 1e9)))
            self.to_slave.line.set_params(self.params)
            self.to_master.line.set_params(self.params)
        end = t0 + int(self.duration_s * 1e9) if self.duration_s > 0 else None
        status_ns, serve_ns = int(STATUS_PERIOD_S * 1e9), int(SERVE_EVERY_S * 1e9)
        next_status, next_serve = t0, t0 + serve_ns // 2
        subs = (self.sub_m, self.sub_s)
        wait, max_wait = self.node.wait, int(MAX_WAIT_S * 1e9)
        gc.collect()
        gc.freeze()
        while not self.stop.is_set():
            now = time.time_ns()
            if end is not None and now >= end:
                break
            deadline = min(next_status, next_serve, now + max_wait)
            for d in (self.to_slave, self.to_master):
                due = d.line.next_release_ns()
                if due is not None and due < deadline:
                    deadline = due
            if deadline > now:
                wait(subs, deadline - now)
            now = time.time_ns()
            self._relay_arrivals(now)
            self._release_due()
            if now >= next_status:
                self._publish_status(now, "running")
                next_status += status_ns
            if now >= next_serve:
                self.node.serve()
                next_serve += serve_ns
        self.stop.set()
        if self.trace:
            self.trace.save()
        stats = self._publish_status(time.time_ns(), "stopped")
        say("DONE " + json.dumps({"node": self.name, **stats, **self.node.info}))
        return 0


def main(argv: list[str] | None = None) -> None:
    node_main(ChannelNode, "pneu_channel", argv)


if __name__ == "__main__":
    main()
