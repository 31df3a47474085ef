"""Build :class:`~pneu_sim.metrics.RunData` from a rosbag2 bag of the topic contract.

Works on bags written by ``simulate``, by the graph's recorder, or by
``ros2 bag record -s mcap``: it only reads the contract's topics.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pneu_msgs_py import topics as T

from .errors import PneuError
from .metrics import RunData, SideSeries

REQUIRED = (T.MASTER_STATE, T.SLAVE_STATE, T.SLAVE_CONTACT, T.SLAVE_MASTER_STATE, T.MASTER_SLAVE_STATE)


class BagError(PneuError):
    """A bag cannot be read or lacks topics the analysis needs."""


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
    arrays = read_arrays(path, [t for t in REQUIRED])

    def side(topic: str) -> SideSeries:
        a = arrays[topic]
        order = np.argsort(a.stamp_ns, kind="stable")
        return SideSeries(a.stamp_ns[order], a.position[order], a.velocity[order], a.effort[order])

    contact = arrays[T.SLAVE_CONTACT]
    ms, sm = arrays[T.SLAVE_MASTER_STATE], arrays[T.MASTER_SLAVE_STATE]
    counts = {topic: {"published": ti.count, "recorded": ti.count} for topic, ti in info.items()}
    return RunData(
        master=side(T.MASTER_STATE), slave=side(T.SLAVE_STATE),
        contact_ns=contact.log_time_ns, contact=np.asarray(contact.value, dtype=bool),
        delay_to_slave_ns=ms.log_time_ns - ms.stamp_ns,
        delay_to_master_ns=sm.log_time_ns - sm.stamp_ns,
        counts=counts,
    )
