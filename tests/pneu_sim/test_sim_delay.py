"""Delay line: timing in integer nanoseconds, jitter and loss statistics, order policies."""
from __future__ import annotations

import numpy as np
import pytest

from pneu_sim.control.delay import ChannelParams, DelayLine
from pneu_sim.model.params import InvalidField

P = 2_000_000


def _line(**kw) -> DelayLine:
    return DelayLine(ChannelParams(**kw), np.random.default_rng(7))


@pytest.mark.parametrize("delay_ns", [0, 1, 10_000_000, 100_000_000, 123_456_789])
def test_constant_delay_is_exact(delay_ns: int) -> None:
    line = _line(delay_ns=delay_ns)
    released = []
    for k in range(200):
        t = k * P
        assert line.push(t, k) == t + delay_ns
        released += [(rel, item) for rel, item in line.pop_due(t)]
    for rel, item in released:
        assert rel == item * P + delay_ns
    assert len(released) == sum(1 for k in range(200) if k * P + delay_ns <= 199 * P)


def test_jitter_statistics_and_fifo_never_reorders() -> None:
    line = _line(delay_ns=10_000_000, jitter_ns=1_000_000, order="fifo")
    rel = [line.push(k * P, k) for k in range(5000)]
    assert all(b >= a for a, b in zip(rel, rel[1:]))
    out = line.pop_due(10**12)
    assert [i for _, i in out] == list(range(5000))
    d = np.array(rel) - np.arange(5000) * P
    assert 10.0e6 <= d.mean() < 10.6e6  # fifo adds a little to the Gaussian mean


def test_latest_policy_drops_overtaken_samples() -> None:
    line = _line(delay_ns=10_000_000, jitter_ns=3_000_000, order="latest")
    for k in range(5000):
        line.push(k * P, k)
    out = [i for _, i in line.pop_due(10**12)]
    assert out == sorted(out)
    assert line.stats.stale > 0 and line.stats.stale + len(out) == 5000


def test_gaussian_jitter_without_fifo_has_nominal_mean() -> None:
    line = _line(delay_ns=20_000_000, jitter_ns=2_000_000, order="latest")
    d = np.array([line.push(k * P, k) - k * P for k in range(20000)])
    assert abs(d.mean() - 20e6) < 0.05e6
    assert abs(d.std() - 2e6) < 0.1e6


def test_loss_rate() -> None:
    line = _line(delay_ns=0, loss=0.2)
    lost = sum(line.push(k, k) is None for k in range(20000))
    assert abs(lost / 20000 - 0.2) < 0.01 and line.stats.lost == lost


def test_same_seed_same_draws() -> None:
    a = DelayLine(ChannelParams(5, 1000, 0.1), np.random.default_rng(1))
    b = DelayLine(ChannelParams(5, 1000, 0.1), np.random.default_rng(1))
    assert [a.push(k, k) for k in range(3000)] == [b.push(k, k) for k in range(3000)]


def test_delay_change_while_running() -> None:
    line = _line(delay_ns=1000)
    assert line.push(0, 0) == 1000
    line.set_params(ChannelParams(5000))
    assert line.push(10, 1) == 5010


@pytest.mark.parametrize("kw, field", [
    (dict(delay_ns=-1), "delay_ns"), (dict(delay_ns=1.5), "delay_ns"),
    (dict(delay_ns=0, jitter_ns=-2), "jitter_ns"), (dict(delay_ns=0, loss=1.0), "loss"),
    (dict(delay_ns=0, order="lifo"), "order"),
])
def test_bad_params(kw: dict, field: str) -> None:
    with pytest.raises(InvalidField) as info:
        ChannelParams(**kw)
    assert info.value.field == field


@pytest.mark.parametrize("kw", [dict(delay_ns=0), dict(delay_ns=3_000_000),
                                dict(delay_ns=0, jitter_ns=2_000_000, order="latest"),
                                dict(delay_ns=1_000_000, jitter_ns=3_000_000, loss=0.2),
                                dict(delay_ns=0, jitter_ns=1_500_000, order="fifo", outage_start_ns=50 * P,
                                     outage_length_ns=20 * P)])
def test_offer_is_push_then_pop_due(kw: dict) -> None:
    """The relay's one call gives what push + pop_due give (items, release times, counters), arrivals out of
    order and late included."""
    rng = np.random.default_rng(11)
    a, b = _line(**kw), _line(**kw)
    for k in range(3000):
        send = k * P + int(rng.integers(-3, 4)) * P // 2   # some arrive out of order
        now = k * P + int(rng.integers(0, 3)) * P           # and some late
        release = a.push(send, k)
        want = a.pop_due(now) if release is not None and release <= now else []
        assert b.offer(send, k, now) == want, k
        if k % 7 == 0:  # the node's timer releases what fell due meanwhile
            assert b.pop_due(now + P) == a.pop_due(now + P)
    assert b.stats == a.stats and len(b) == len(a)
    assert b.pop_due(10**15) == a.pop_due(10**15)
