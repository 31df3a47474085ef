"""The paper plant's reference run: what "unchanged by the rig model" compares.

Two records of the same runs (:data:`CASES`), made by the code before the rig
model was wired in:

* ``data/paper_fingerprint.json`` (generated once, commit 91abec4, on an Intel
  Xeon): per topic the message count and the SHA-256 of every message's log
  time and CDR bytes in order, and the metrics as JSON.  It must not be
  regenerated to make a test pass.
* ``data/paper_reference.npz``: the same messages decoded, every field of
  every message, so that another machine can compare them with tolerances
  (:mod:`test_sim_rig`).  ``python tests/pneu_sim/paper_fingerprint.py``
  writes it, and only if this machine's run reproduces every SHA-256 of the
  JSON record: the arrays are then, bit for bit, what the old code wrote.

Bit for bit is a property of one machine (one CPU, one numba target, one BLAS
kernel); across machines the floats may differ in their last bits, so
:func:`record` gives both the digests (to compare two runs on this machine)
and the decoded fields (to compare with the reference within tolerances).

The ``/scenario`` message and the metrics' ``scenario`` and ``bag`` entries are
left out: they list the run's choices, and the rig model added two (``plant``,
``hose_m``); so are metrics added since (:data:`ADDED_SINCE`), once checked, and the redefined parts of
the stability verdict (:data:`REDEFINED`).  :func:`comparable_metrics` also drops, from the metrics'
per-topic ``counts``, topics the reference does not know and that carried
nothing (a topic added to the contract later, such as ``/recorder/status``,
which an in-process run leaves empty): a new empty topic is not a change of
any message or figure.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import struct
import sys
import tempfile
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

CASES = {
    "stiff_0.1": {"environment": "stiff", "delay_s": 0.1},
    "soft_0.01_exp_jitter_loss": {"environment": "soft", "delay_s": 0.01, "gains": "exp", "jitter_s": 0.002,
                                  "loss": 0.05, "duration_s": 4.0, "seed": 3},
}
DATA = Path(__file__).resolve().parent / "data"
FIXTURE = DATA / "paper_fingerprint.json"
REFERENCE = DATA / "paper_reference.npz"


class Record(NamedTuple):
    """One run: ``digests`` (topic -> count and SHA-256), ``fields`` (decoded messages), ``metrics`` (dict)."""

    digests: dict[str, dict[str, Any]]
    fields: dict[str, dict[str, np.ndarray]]
    metrics: dict[str, Any]


def _leaves(obj: Any, path: str, out: list[tuple[str, Any]]) -> None:
    """Every scalar of a message dataclass, with its path (``effort.0``, ``status.0.values.3.value``)."""
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            _leaves(getattr(obj, f.name), f"{path}.{f.name}" if path else f.name, out)
    elif isinstance(obj, (list, tuple)):
        out.append((f"{path}.len", len(obj)))
        for i, v in enumerate(obj):
            _leaves(v, f"{path}.{i}", out)
    else:
        out.append((path, obj))


def decode_topic(messages: list[tuple[int, Any]]) -> dict[str, np.ndarray]:
    """Columns of one topic's messages: ``log_time_ns`` and one column per field path.

    When every message has the same field paths (every topic here but the
    statuses, whose values may come and go), each path gives one column:
    ``f:PATH`` float64, ``i:PATH`` int64 (stamps, lengths), ``b:PATH`` bool,
    ``s:PATH`` the strings as JSON.  Otherwise ``json`` holds, per message,
    its ``[path, value]`` pairs.
    """
    rows = []
    for _log_ns, msg in messages:
        leaves: list[tuple[str, Any]] = []
        _leaves(msg, "", leaves)
        rows.append(leaves)
    cols: dict[str, np.ndarray] = {"log_time_ns": np.array([t for t, _ in messages], dtype=np.int64)}
    shapes = {tuple((p, type(v)) for p, v in leaves) for leaves in rows}
    if len(shapes) != 1:
        cols["json"] = np.frombuffer(json.dumps(rows).encode(), dtype=np.uint8)
        return cols
    for j, (path, kind) in enumerate(next(iter(shapes))):
        values = [leaves[j][1] for leaves in rows]
        if kind is float:
            cols[f"f:{path}"] = np.array(values, dtype=np.float64)
        elif kind is bool:
            cols[f"b:{path}"] = np.array(values, dtype=np.bool_)
        elif kind is int:
            cols[f"i:{path}"] = np.array(values, dtype=np.int64)
        else:
            cols[f"s:{path}"] = np.frombuffer(json.dumps(values).encode(), dtype=np.uint8)
    return cols


def record(kwargs: dict, model: Any = None) -> Record:
    """Run :func:`pneu_sim.studies.simulate.simulate` into a temporary bag and return its :class:`Record`.

    ``model``: the parameters (default: the project's, :func:`pneu_sim.config.loader.load_model`).
    """
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.bag import BagReader
    from pneu_msgs_py.cdr import deserialize
    from pneu_sim.config.loader import load_model
    from pneu_sim.config.scenario import Scenario
    from pneu_sim.studies.simulate import simulate

    tmp = Path(tempfile.mkdtemp(prefix="fingerprint_"))
    try:
        metrics = simulate(Scenario(**kwargs), load_model() if model is None else model, tmp / "run")
        digests: dict[str, hashlib._Hash] = {}
        messages: dict[str, list[tuple[int, Any]]] = {}
        reader = BagReader(tmp / "run")
        types = {t: ti.ros_type for t, ti in reader.topics().items()}
        for topic, t_ns, data in reader.raw_messages():
            if topic == T.SCENARIO:
                continue
            h = digests.setdefault(topic, hashlib.sha256())
            h.update(struct.pack("<q", t_ns))
            h.update(bytes(data))
            messages.setdefault(topic, []).append((t_ns, deserialize(data, types[topic])))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    metrics.pop("scenario")
    metrics.pop("bag")
    return Record({t: {"count": len(messages[t]), "sha256": digests[t].hexdigest()} for t in sorted(digests)},
                  {t: decode_topic(messages[t]) for t in sorted(messages)}, metrics)


ADDED_SINCE = {"recorded_delay_ms": None, "delay_source": "delay line"}
"""Metrics added after the reference, with the value they have in process (checked, then left out)."""


REDEFINED = {"stability": ("hf_position_rms_mm", "hf_peak_Hz")}
"""Metrics whose definition changed since the reference, with the keys whose definition did not: the
stability verdict is now the phase-by-phase classifier's (a function of the messages, which are compared
field by field), so only the high-frequency description is compared as a figure."""


def comparable_metrics(fresh: dict, reference: dict) -> dict:
    """``fresh`` without the ``counts`` entries of topics ``reference`` lacks and that carried nothing,
    without the metrics of :data:`ADDED_SINCE` (which must hold their in-process value), and with only the
    unchanged keys of :data:`REDEFINED` (``reference`` is cut down to them too)."""
    metrics = json.loads(json.dumps(fresh))
    for key, value in ADDED_SINCE.items():
        if key not in reference:
            assert metrics.pop(key) == value, f"{key}: {fresh[key]!r}, in process {value!r}"
    for key, kept in REDEFINED.items():
        metrics[key] = {k: metrics[key][k] for k in kept}
        reference[key] = {k: reference[key][k] for k in kept}
    known = reference.get("counts", {})
    counts = metrics.get("counts", {})
    for topic in [t for t, c in counts.items() if t not in known and not any(c.values())]:
        del counts[topic]
    return metrics


def reference_metrics(name: str) -> dict:
    """The old code's metrics of case ``name`` (from the JSON record)."""
    return json.loads(json.loads(FIXTURE.read_text())[name]["metrics"])


def reference_digests(name: str) -> dict:
    return json.loads(FIXTURE.read_text())[name]["topics"]


def reference_fields(name: str) -> dict[str, dict[str, np.ndarray]]:
    """The old code's messages of case ``name``, decoded (from the arrays record)."""
    out: dict[str, dict[str, np.ndarray]] = {}
    with np.load(REFERENCE) as z:
        for key in z.files:
            case, topic, col = key.split("|", 2)
            if case == name:
                out.setdefault(topic, {})[col] = z[key]
    return out


def main() -> int:
    arrays: dict[str, np.ndarray] = {}
    for name, kw in CASES.items():
        rec = record(kw)
        if rec.digests != reference_digests(name):
            print(f"refused: case {name} does not reproduce the SHA-256 of {FIXTURE.name} on this machine; "
                  "the arrays would not be the old code's output", file=sys.stderr)
            return 1
        for topic, cols in rec.fields.items():
            for col, values in cols.items():
                arrays[f"{name}|{topic}|{col}"] = values
    np.savez_compressed(REFERENCE, **arrays)
    print(f"wrote {REFERENCE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
