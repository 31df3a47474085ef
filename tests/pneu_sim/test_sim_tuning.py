"""The passivity controllers' tuning (pneu_sim.studies.tuning): the cost, the choice, the two sets kept apart."""
from __future__ import annotations

import pytest

from pneu_sim.studies import tuning as U


def _row(force: float, free: float, held: str = "stable") -> dict:
    return {"contact_force_rms_N": force, "free_tracking_rms_mm": free, "held": held}


def test_cost_is_two_where_the_controller_costs_nothing_and_penalizes_instability() -> None:
    ref = [_row(0.1, 0.01), _row(1.0, 0.3)]
    assert U.cost(ref, ref) == pytest.approx(2.0)
    assert U.cost([_row(0.2, 0.01), _row(1.0, 0.6)], ref) == pytest.approx((3.0 + 3.0) / 2)
    assert U.cost([_row(0.1, 0.01, "unstable"), _row(1.0, 0.3)], ref) == pytest.approx(2.0 + U.UNSTABLE_PENALTY / 2)
    with pytest.raises(ValueError):
        U.cost([_row(0.1, 0.01)], ref)  # one row per case
    assert U.cost([_row(None, 0.01)], [_row(None, 0.01)]) == pytest.approx(2.0)  # no contact reached by either
    assert U.cost([_row(None, 0.01)], [_row(0.1, 0.01)]) == pytest.approx(1.0 + U.UNSTABLE_PENALTY)


def test_a_tie_goes_to_the_parameter_files_value() -> None:
    scored = [({"a": 1.0}, 2.000), ({"a": 2.0}, 2.005), ({"a": 3.0}, 2.5)]
    assert U._choose(scored, {"a": 2.0}) == {"a": 2.0}  # within TIE of the least
    assert U._choose(scored, {"a": 3.0}) == {"a": 1.0}  # not a tie: the least wins
    assert U._choose([({"a": 1.0}, 2.004), ({"a": 2.0}, 2.0)], {"a": 3.0}) == {"a": 2.0}  # the least, not the first
    assert len(U._candidates(U.GRID_TDPA)) == 15


def test_the_held_out_set_is_apart_from_the_tuning_set() -> None:
    assert not set(U.TUNING_SET) & set(U.HELD_OUT_SET)
    assert {c.delay_s for c in U.TUNING_SET if c.grip == "fingertip"} == {0.13}  # the grip is tuned at 0.13 s only
    assert U.Case("soft", "fingertip", 0.2, 5.0) in U.HELD_OUT_SET  # the grip past its margin, untuned
    assert all(c.jitter_s == c.loss == 0.0 for c in U.TUNING_SET) and any(c.loss for c in U.HELD_OUT_SET)


def test_a_slow_periodic_mode_is_penalized_only_where_4ch_has_none() -> None:
    ring = {"contact": {"verdict": "oscillating", "kind": "periodic", "frequency_Hz": 2.8}}
    hose = {"contact": {"verdict": "oscillating", "kind": "periodic", "frequency_Hz": 30.0}}
    assert U.delayed_mode(ring) == "contact" and U.delayed_mode(hose) is None
    ref = [{**_row(0.1, 0.01), "delayed_mode": None}]
    assert U.cost([{**_row(0.1, 0.01), "delayed_mode": "contact"}], ref) == pytest.approx(2.0 + U.UNSTABLE_PENALTY)
    assert U.cost([{**_row(0.1, 0.01), "delayed_mode": "contact"}],
                  [{**_row(0.1, 0.01), "delayed_mode": "end"}]) == pytest.approx(2.0)


def test_evaluate_gives_the_cost_inputs(model) -> None:
    r = U.evaluate(model, U.TUNING_SET[0], "tdpa")
    assert r["held"] == "stable" and r["contact_force_rms_N"] > 0 and r["free_tracking_rms_mm"] > 0
