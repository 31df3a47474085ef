"""Build :class:`~pneu_sim.analysis.metrics.RunData` from a rosbag2 bag of the topic contract.

Works on bags written by ``simulate``, by the graph's recorder, or by
``ros2 bag record -s mcap``: it only reads the contract's topics.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from pneu_msgs_py import topics as T
from pneu_sim.analysis.metrics import RunData, SideSeries
from pneu_sim.base.errors import PneuError

if TYPE_CHECKING:
    from pneu_msgs_py.bag import JointStateArrays

REQUIRED = (T.MASTER_STATE, T.SLAVE_STATE, T.SLAVE_CONTACT)
CHANNEL = (T.SLAVE_MASTER_STATE, T.MASTER_SLAVE_STATE)
"""Optional: a run shorter than the delay has no sample through the channel."""


class BagError(PneuError):
    """A bag cannot be read or lacks topics the analysis needs."""


def _contact_stamps(state_log_ns: np.ndarray, state_stamp_ns: np.ndarray, contact_log_ns: np.ndarray) -> np.ndarray:
    """Sample time of each ``/slave/contact`` message: the stamp of the ``/slave/state`` logged nearest to it.

    ``std_msgs/Bool`` has no header.  The slave publishes its state and its
    contact flag back to back in each period, so the two arrive within
    microseconds of each other and periods apart from the neighbours'; the
    flag then describes that state sample (in a graph bag the log times are the
    recorder's receive times, later than the stamps, so comparing a log time
    with a stamp would shift the flags by a period).
    """
    if state_log_ns.size == 0 or contact_log_ns.size == 0:
        return contact_log_ns.copy()
    order = np.argsort(state_log_ns, kind="stable")
    logs, stamps = state_log_ns[order], state_stamp_ns[order]
    right = np.clip(np.searchsorted(logs, contact_log_ns), 0, logs.size - 1)
    left = np.clip(right - 1, 0, logs.size - 1)
    nearest = np.where(np.abs(logs[left] - contact_log_ns) <= np.abs(logs[right] - contact_log_ns), left, right)
    return stamps[nearest]


STREAMS = {
    "/master/status": (T.MASTER_STATE, T.MASTER_PRESSURE_P, T.MASTER_PRESSURE_N, T.MASTER_VALVE_CMD),
    "/slave/status": (T.SLAVE_STATE, T.SLAVE_PRESSURE_P, T.SLAVE_PRESSURE_N, T.SLAVE_VALVE_CMD, T.SLAVE_CONTACT),
}
"""Topics each side publishes once per control cycle."""


def final_reports(path: str | Path, recorded: dict[str, int]) -> tuple[dict[str, dict[str, str]], str | None]:
    """The nodes' last status (mode ``stopped``) per status topic, and where the statuses came from:
    ``graph`` (the nodes name their ``middleware``), ``in-process`` (the simulator's statuses, which do
    not), None (no status in the bag)."""
    from pneu_msgs_py.bag import BagReader

    last: dict[str, dict[str, str]] = {}
    origin = None
    wanted = [t for t in (T.MASTER_STATUS, T.SLAVE_STATUS, T.CHANNEL_STATUS) if recorded.get(t)]
    for topic, _t, msg in BagReader(path).messages(wanted):
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if "middleware" in values:
                origin = "graph"
            elif origin is None:
                origin = "in-process"
            if values.get("mode") == "stopped":
                last[topic] = values
    return last, origin


DELAY_KEYS = {"mean": "delay_mean_ms", "p50": "delay_p50_ms", "p99": "delay_p99_ms", "max": "delay_max_ms",
              "count": "delay_samples"}
"""Figure of :func:`pneu_sim.analysis.metrics.compute`'s ``delay_ms`` -> key of a side node's last status."""


def reported_delays(last: dict[str, dict[str, str]]) -> dict[str, dict[str, float | int]] | None:
    """The delay each side experienced, from its last status: ``master_to_slave`` (the slave's report),
    ``slave_to_master`` (the master's); None unless both sides reported it."""
    out = {}
    for direction, topic in (("master_to_slave", T.SLAVE_STATUS), ("slave_to_master", T.MASTER_STATUS)):
        values = last.get(topic, {})
        if not all(k in values for k in DELAY_KEYS.values()):
            return None
        try:
            out[direction] = {fig: (int(values[k]) if fig == "count" else float(values[k]))
                              for fig, k in DELAY_KEYS.items()}
        except ValueError:
            return None
    return out


def published_counts(path: str | Path, recorded: dict[str, int],
                     last: dict[str, dict[str, str]] | None = None) -> dict[str, int]:
    """Messages published per topic, from the nodes' last status (mode ``stopped``) in the bag.

    A node's final ``/…/status`` carries its ``cycles`` (one message of each
    of its streams per cycle) and the channel's its ``*_released`` counts.
    Topics without such a report count as published what was recorded.
    ``last``: :func:`final_reports`' first value, if already read.
    """
    if last is None:
        last, _origin = final_reports(path, recorded)
    out = dict(recorded)
    for status, streams in STREAMS.items():
        if status in last and last[status].get("cycles", "").isdigit():
            for topic in streams:
                out[topic] = int(last[status]["cycles"])
    ch = last.get(T.CHANNEL_STATUS, {})
    for key, topic in (("to_slave_released", T.SLAVE_MASTER_STATE), ("to_master_released", T.MASTER_SLAVE_STATE)):
        if ch.get(key, "").isdigit():
            out[topic] = int(ch[key])
    return out


SIDE_EXTRA = {role: (t.pressure_p, t.pressure_n, t.valve_cmd) for role, t in T.SIDE_TOPICS.items()}


def run_data_from_bag(path: str | Path) -> RunData:
    """Read the series the metrics need; raise :class:`BagError` naming what is missing."""
    from pneu_msgs_py.bag import BagReader, read_arrays

    path = Path(path)
    if not (path / "metadata.yaml").is_file():
        raise BagError(f"{path}: not a rosbag2 directory (no metadata.yaml)")
    try:
        info = BagReader(path).topics()
    except Exception as exc:  # rosbags raises several types for corrupt bags
        raise BagError(f"{path}: cannot read bag ({exc})") from None
    missing = [t for t in REQUIRED if t not in info or info[t].count == 0]
    if missing:
        raise BagError(f"{path}: bag lacks topics {', '.join(missing)}")
    present = [t for t in CHANNEL if t in info and info[t].count > 0]
    joints = [*REQUIRED[:2], *present]
    try:
        arrays = read_arrays(path, [*REQUIRED, *present])
    except ValueError as exc:  # tdpa: two-joint JointStates (the device's and its energies)
        if "joints" not in str(exc):
            raise BagError(f"{path}: {exc}") from None
        arrays = {**read_arrays(path, [T.SLAVE_CONTACT]), **{t: energy_arrays(path, t).device for t in joints}}

    extra_topics = [t for t in (*SIDE_EXTRA["master"], *SIDE_EXTRA["slave"]) if t in info and info[t].count > 0]
    try:
        extras = read_arrays(path, extra_topics)
    except ValueError:  # another type under a contract name: judged without it
        extras = {}

    def at_stamps(topic: str, state: str, stamps: np.ndarray) -> np.ndarray | None:
        """A pressure or valve topic at the side's state stamps (by its stamp, or by log time for a
        headerless Float64), None when the bag lacks it."""
        a = extras.get(topic)
        if a is None or a.value.size < 2:
            return None
        st = a.stamp_ns if a.stamp_ns is not None else _contact_stamps(
            arrays[state].log_time_ns, arrays[state].stamp_ns, a.log_time_ns)
        order = np.argsort(st, kind="stable")
        return np.interp(stamps, st[order], np.asarray(a.value, dtype=float)[order])

    def side(topic: str) -> SideSeries:
        a = arrays[topic]
        order = np.argsort(a.stamp_ns, kind="stable")
        stamps = a.stamp_ns[order]
        role = "master" if topic == T.MASTER_STATE else "slave"
        p_p, p_n, valve = (at_stamps(x, topic, stamps) for x in SIDE_EXTRA[role])
        return SideSeries(stamps, a.position[order], a.velocity[order], a.effort[order], p_p, p_n, valve)

    contact = arrays[T.SLAVE_CONTACT]
    contact_ns = _contact_stamps(arrays[T.SLAVE_STATE].log_time_ns, arrays[T.SLAVE_STATE].stamp_ns,
                                 contact.log_time_ns)

    def delays(topic: str) -> np.ndarray:
        if topic not in arrays:
            return np.zeros(0, dtype=np.int64)
        a = arrays[topic]
        return a.log_time_ns - a.stamp_ns

    recorded = {topic: ti.count for topic, ti in info.items()}
    last, origin = final_reports(path, recorded)
    published = published_counts(path, recorded, last)
    counts = {topic: {"published": published.get(topic, n), "recorded": n} for topic, n in recorded.items()}
    reported = reported_delays(last) if origin == "graph" else None
    source = {"graph": "recorder", "in-process": "delay line"}.get(origin or "", "log times")
    return RunData(
        master=side(T.MASTER_STATE), slave=side(T.SLAVE_STATE),
        contact_ns=contact_ns, contact=np.asarray(contact.value, dtype=bool),
        delay_to_slave_ns=delays(T.SLAVE_MASTER_STATE),
        delay_to_master_ns=delays(T.MASTER_SLAVE_STATE),
        counts=counts,
        reported_delay_ms=reported,
        delay_source="nodes" if reported is not None else source,
    )


def mode_timeline(path: str | Path, role: str) -> list[tuple[int, str, dict[str, str]]]:
    """``(stamp_ns, mode, values)`` of every ``/{role}/status`` in a bag (stamp: the node's clock)."""
    from pneu_msgs_py.bag import BagReader

    topic = T.MASTER_STATUS if role == "master" else T.SLAVE_STATUS
    out = []
    for _topic, _log, msg in BagReader(path).messages([topic]):
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            out.append((msg.header.stamp.to_ns(), values.get("mode", ""), values))
    return out


def safe_hold_summary(path: str | Path, settle_s: float = 0.2) -> dict:
    """What a bag shows of the slave's first safe hold.

    Returns ``hold_ns`` (stamp of the first ``/slave/status`` in ``safe_hold``;
    the nodes publish one at the tick of the change), ``last_received_ns``
    (log time of the last ``/slave/master_state`` before it: when the slave's
    input went silent), ``latency_ms`` (the difference), ``drift_mm`` (range
    of ``y_s`` from ``settle_s`` into the hold to its end: a resume, or the
    end of the bag), ``resumed_ns`` and ``running_ns`` (first ``resuming`` and
    ``running`` after the hold, or None) and ``max_step_V`` (largest change of
    the slave's valve input from one sample to the next over the second
    after the resume, or None).  Raises :class:`BagError` if the slave never
    held.
    """
    from pneu_msgs_py.bag import BagReader

    modes = mode_timeline(path, "slave")
    holds = [t for t, m, _v in modes if m == "safe_hold"]
    if not holds:
        raise BagError(f"{path}: the slave never entered safe hold")
    hold = holds[0]
    after = [(t, m) for t, m, _v in modes if t > hold]
    resumed = next((t for t, m in after if m == "resuming"), None)
    running = next((t for t, m in after if m == "running" and resumed is not None and t >= resumed), None)
    reader = BagReader(path)
    received = [log for _t, log, _m in reader.messages([T.SLAVE_MASTER_STATE])]
    before = [t for t in received if t <= hold]
    end = resumed if resumed is not None else None
    y = np.array([m.position[0] for _t, _log, m in reader.messages([T.SLAVE_STATE])
                  if m.header.stamp.to_ns() >= hold + int(settle_s * 1e9)
                  and (end is None or m.header.stamp.to_ns() < end)])
    step = None
    if resumed is not None:
        u = np.array([m.data for _t, log, m in reader.messages([T.SLAVE_VALVE_CMD])
                      if resumed - 10_000_000 <= log <= resumed + 1_000_000_000])
        step = float(np.max(np.abs(np.diff(u)))) if u.size > 1 else None
    last = max(before) if before else None
    return {"hold_ns": hold, "last_received_ns": last,
            "latency_ms": None if last is None else (hold - last) / 1e6,
            "drift_mm": float(np.ptp(y)) * 1e3 if y.size else None,
            "resumed_ns": resumed, "running_ns": running, "max_step_V": step,
            "reason": next(v.get("mode_reason", "") for t, m, v in modes if t == hold)}


class EnergyArrays(NamedTuple):
    """A JointState topic of the ``tdpa`` architecture, one row per message.

    Attributes
    ----------
    device : pneu_msgs_py.bag.JointStateArrays
        The first joint (the device: m, m/s, N).
    energy_in_J, energy_out_J : numpy.ndarray
        The second joint's position and effort: the energy the sender released
        to the other side from what entered the channel at its port, and the
        energy that left the channel there (:mod:`pneu_sim.control.tdpa`), J; NaN in a
        one-joint message.
    """

    device: JointStateArrays
    energy_in_J: np.ndarray
    energy_out_J: np.ndarray


def energy_arrays(path: str | Path, topic: str) -> EnergyArrays:
    """Read a state topic with one or two joints (``tdpa``) as arrays, in log-time order."""
    from pneu_msgs_py.bag import BagReader, JointStateArrays

    rows = []
    nan = float("nan")
    for _topic, log, msg in BagReader(path).messages([topic]):
        two = len(msg.position) > 1 and len(msg.effort) > 1
        rows.append((log, msg.header.stamp.to_ns(), msg.position[0] if msg.position else nan,
                     msg.velocity[0] if msg.velocity else nan, msg.effort[0] if msg.effort else nan,
                     msg.position[1] if two else nan, msg.effort[1] if two else nan))
    rows.sort(key=lambda r: r[0])
    a = np.array(rows, dtype=np.float64).reshape(-1, 7)
    ints = np.array([(r[0], r[1]) for r in rows], dtype=np.int64).reshape(-1, 2)
    return EnergyArrays(JointStateArrays(ints[:, 0], ints[:, 1], a[:, 2], a[:, 3], a[:, 4]), a[:, 5], a[:, 6])


def passivity_observer(path: str | Path, role: str) -> tuple[np.ndarray, np.ndarray]:
    """``(stamp_ns, W_J)``: the passivity observer of ``role`` after each of its periods, from a tdpa bag.

    ``W(k) = E_sent,other - E_debit,own`` (:mod:`pneu_sim.control.tdpa`): the other
    side's released energy in the latest sample received by period ``k``
    (log time ``<= t_k``; in a graph bag the recorder's receive time stands
    for the side's) and the side's own debit after that period's command,
    which its next state sample carries (a sample is taken before the
    period's command).  The last period has no next sample and is left out.
    """
    own = T.MASTER_STATE if role == "master" else T.SLAVE_STATE
    recv = T.MASTER_SLAVE_STATE if role == "master" else T.SLAVE_MASTER_STATE
    mine = energy_arrays(path, own)
    theirs = energy_arrays(path, recv)
    order = np.argsort(mine.device.stamp_ns, kind="stable")
    stamps = mine.device.stamp_ns[order]
    debit = mine.energy_out_J[order]
    idx = np.searchsorted(theirs.device.log_time_ns, stamps[:-1], side="right") - 1
    e_other = np.where(idx >= 0, theirs.energy_in_J[np.clip(idx, 0, None)], 0.0)
    return stamps[:-1], e_other - debit[1:]
