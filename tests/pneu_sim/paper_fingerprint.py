"""Fingerprint of an in-process run: what "bit for bit" compares (issue 11).

``fingerprint(scenario_kwargs)`` runs :func:`pneu_sim.simulate.simulate` into a
temporary bag and returns, per topic, the message count and the SHA-256 of
every message's log time and CDR bytes in order, plus the metrics as JSON
(``repr`` of every float, so equal means equal to the last bit).  The
``/scenario`` message and the metrics' ``scenario`` entry are left out: they
list the run's choices, and issue 11 adds two (``plant``, ``hose_m``).
:func:`comparable` also drops, from the metrics' per-topic ``counts``, topics
the reference does not know and that carried nothing (a topic added to the
contract later, such as ``/recorder/status``, which an in-process run leaves
empty): a new empty topic is not a change of any message or figure.

``python tests/pneu_sim/paper_fingerprint.py`` regenerates
``data/paper_fingerprint.json``; it was generated once from the code before the
rig model was wired in (commit 91abec4) and must not be regenerated to make a
test pass.
"""
from __future__ import annotations

import hashlib
import json
import shutil
import struct
import sys
import tempfile
from pathlib import Path

CASES = {
    "stiff_0.1": {"environment": "stiff", "delay_s": 0.1},
    "soft_0.01_exp_jitter_loss": {"environment": "soft", "delay_s": 0.01, "gains": "exp", "jitter_s": 0.002,
                                  "loss": 0.05, "duration_s": 4.0, "seed": 3},
}
FIXTURE = Path(__file__).resolve().parent / "data" / "paper_fingerprint.json"


def fingerprint(kwargs: dict) -> dict:
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.bag import BagReader
    from pneu_sim.scenario import Scenario, load_model
    from pneu_sim.simulate import simulate

    tmp = Path(tempfile.mkdtemp(prefix="fingerprint_"))
    try:
        metrics = simulate(Scenario(**kwargs), load_model(), tmp / "run")
        digests: dict[str, hashlib._Hash] = {}
        counts: dict[str, int] = {}
        for topic, t_ns, data in BagReader(tmp / "run").raw_messages():
            if topic == T.SCENARIO:
                continue
            h = digests.setdefault(topic, hashlib.sha256())
            h.update(struct.pack("<q", t_ns))
            h.update(bytes(data))
            counts[topic] = counts.get(topic, 0) + 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    metrics.pop("scenario")
    metrics.pop("bag")
    return {"topics": {t: {"count": counts[t], "sha256": digests[t].hexdigest()} for t in sorted(digests)},
            "metrics": json.dumps(metrics, sort_keys=True)}


def comparable(fresh: dict, reference: dict) -> dict:
    """``fresh`` without the metrics' count entries of topics ``reference`` lacks and that carried nothing."""
    metrics = json.loads(fresh["metrics"])
    known = json.loads(reference["metrics"]).get("counts", {})
    counts = metrics.get("counts", {})
    for topic in [t for t, c in counts.items() if t not in known and not any(c.values())]:
        del counts[topic]
    return {**fresh, "metrics": json.dumps(metrics, sort_keys=True)}


def main() -> int:
    out = {name: fingerprint(kw) for name, kw in CASES.items()}
    FIXTURE.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    print(f"wrote {FIXTURE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
