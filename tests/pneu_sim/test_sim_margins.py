"""Margins of the held-contact loop (pneu_sim.studies.margins): bisection against a scan of the same linear model
period by period, the series of a sweep's cells against known answers."""
from __future__ import annotations

import pytest

from pneu_sim.model.rig import HoseLengths
from pneu_sim.studies import margins as G
from pneu_sim.studies.rig_study import FINGERTIP, with_grip

HOSES = HoseLengths(master_m=5.0, slave_m=5.0)
"""The fingertip grip's failure: soft obstacle, 5 m hoses on both sides (linear radius 0.9964 at 0 s, 1.0004 at
0.1 s)."""


def _radius(model, delay_s: float, firmness: float | None = None) -> float:
    from pneu_sim.studies.stability import dominant_mode

    m = with_grip(model, FINGERTIP) if firmness is None else G._with_firmness(model, firmness)
    return dominant_mode(m, "soft", "exp", "4ch", delay_s, plant="rig", hose_m=HOSES)["spectral_radius"]


def test_the_delay_margin_is_the_first_unstable_period(model) -> None:
    """Bisected between 0 and 0.1 s: unstable at the margin, stable one period before it, and stable at every
    period before that (the scan, 2 ms by 2 ms, of the same model: the first crossing, not just one)."""
    grip = with_grip(model, FINGERTIP)
    margin = G.bisect_delay(grip, "soft", "exp", 0.0, 0.1, plant="rig", hose_m=HOSES)
    period = model.period_ns / 1e9
    assert 0.0 < margin <= 0.1
    assert _radius(model, margin) >= 1.0 > _radius(model, margin - period)
    k = round(margin / period)
    scan = [_radius(model, i * period) for i in range(0, k, max(1, k // 12))]
    assert max(scan) < 1.0, scan
    with pytest.raises(ValueError):
        G.bisect_delay(grip, "soft", "exp", 0.1, 0.1, plant="rig", hose_m=HOSES)


def test_the_critical_grip_separates_stable_from_unstable_firmness(model) -> None:
    """At 0.1 s Eq. 17's hand holds the soft obstacle and the fingertip grip does not; between them the
    bisected firmness has an unstable grip just below and a stable one just above."""
    res = G.critical_grip(model, "soft", "exp", 0.1, plant="rig", hose_m=HOSES, scan=5, tol=0.01)
    s = res["critical_firmness"]
    assert s is not None and 0.0 < s < 1.0, res
    assert _radius(model, 0.1, max(0.0, s - 0.01)) >= 1.0 > _radius(model, 0.1, min(1.0, s + 0.01))
    assert _radius(model, 0.1, 1.0) < 1.0 <= _radius(model, 0.1, 0.0)


def _row(delay: float, grip: str, predicted: str, observed: str) -> dict:
    return {"environment": "soft", "delay_s": delay, "architecture": "4ch", "gains": "exp", "grip": grip,
            "hose_slave_m": 5.0, "plant": "rig", "force_gain_V_per_N": -1.0, "hose_master_m": 5.0,
            "predicted": predicted, "observed": observed}


AXES = ("environment", "delay_s", "architecture", "gains", "grip", "hose_slave_m", "plant", "force_gain_V_per_N",
        "hose_master_m")


def test_series_along_delay_and_grip_with_known_answers() -> None:
    rows = [_row(0.1, "fingertip", "unstable", "unstable"), _row(0.0, "fingertip", "stable", "stable"),
            _row(0.05, "fingertip", "stable", "unstable"),
            _row(0.0, "eq17", "stable", "stable"), _row(0.05, "eq17", "stable", "stable"),
            _row(0.1, "eq17", "stable", "stable")]
    got = {(e["along"], e["series"].get("grip", e["series"].get("delay_s"))): e for e in G.margin_series(rows, AXES)}
    tip = got[("delay_s", "fingertip")]
    assert tip["grid"] == [0.0, 0.05, 0.1] and tip["linear_first_unstable"] == 0.1 and tip["simulator"] == 0.05
    assert tip["agree"] and tip["bracket"] == [0.05, 0.1]
    hand = got[("delay_s", "eq17")]
    assert hand["linear"] is None and hand["simulator"] is None and hand["agree"] and hand["bracket"] is None
    at = got[("grip", 0.1)]  # from the firm end: Eq. 17's hand (1) stable, the fingertip (0) not
    assert at["grid"] == [1.0, 0.0] and at["linear_first_unstable"] == 0.0 and at["bracket"] == [1.0, 0.0]
    assert got[("grip", 0.05)]["linear"] is None and got[("grip", 0.05)]["simulator"] == 0.0
    assert got[("grip", 0.05)]["agree"] is False  # the model finds none; the simulator does
    assert G.firmness("eq17") == 1.0 and G.firmness("fingertip") == 0.0 and G.firmness("0.25") == 0.25
