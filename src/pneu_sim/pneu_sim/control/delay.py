"""Delay line of the communication channel: constant delay, seeded jitter, loss.

Time is integer nanoseconds throughout.  Each sample pushed at ``send_ns``
is, independently,

* lost with probability ``loss`` (Bernoulli), else
* due at ``send_ns + max(0, delay_ns + round(jitter_ns * N(0, 1)))``: Gaussian
  jitter around the nominal one-way delay, truncated at zero (so ``delay``
  stays the typical delay and ``jitter`` its standard deviation).

An *outage* window ``[outage_start_ns, outage_start_ns + outage_length_ns)``
(send times) drops every sample sent inside it: the link is cut.

Order policy (``order``):

* ``"fifo"`` (default): the channel never reorders, as an in-order transport
  (DDS reliable, TCP) does: a sample is released at ``max(due, release of the
  previous sample)``.  Jitter then only ever adds delay.
* ``"latest"``: each sample is released at its own due time; a sample
  overtaken by a newer one (released earlier) is discarded on arrival and
  counted as ``stale``, the latest-value semantics a controller wants.

Random draws come from a ``numpy.random.Generator`` the caller seeds, drawn
in blocks; the same seed gives the same losses and delays.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import numpy as np

from pneu_sim.config.scenario import NS_PER_S, ORDER_POLICIES, Scenario
from pneu_sim.model.params import InvalidField

T = TypeVar("T")


@dataclass(frozen=True)
class ChannelParams:
    """One direction of the channel.

    Attributes
    ----------
    delay_ns : int
        Nominal one-way delay, ns (>= 0).
    jitter_ns : int
        Standard deviation of the Gaussian jitter, ns (>= 0).
    loss : float
        Probability that a sample is lost, in [0, 1).
    order : str
        ``"fifo"`` or ``"latest"`` (module docstring).
    outage_start_ns, outage_length_ns : int
        Link cut: samples sent in ``[start, start + length)`` are dropped
        (length 0: no outage).
    """

    delay_ns: int
    jitter_ns: int = 0
    loss: float = 0.0
    order: str = "fifo"
    outage_start_ns: int = 0
    outage_length_ns: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.delay_ns, int) or self.delay_ns < 0:
            raise InvalidField("delay_ns", f"must be an integer >= 0, got {self.delay_ns!r}")
        if not isinstance(self.jitter_ns, int) or self.jitter_ns < 0:
            raise InvalidField("jitter_ns", f"must be an integer >= 0, got {self.jitter_ns!r}")
        if not (0.0 <= self.loss < 1.0):
            raise InvalidField("loss", f"must be in [0, 1), got {self.loss!r}")
        if self.order not in ORDER_POLICIES:
            raise InvalidField("order", f"must be one of {ORDER_POLICIES}, got {self.order!r}")
        for name in ("outage_start_ns", "outage_length_ns"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 0:
                raise InvalidField(name, f"must be an integer >= 0, got {v!r}")

    @classmethod
    def of(cls, scenario: Scenario) -> ChannelParams:
        """Each direction's parameters of ``scenario`` (its delay, jitter, loss, order and outage)."""
        start, length = scenario.outage if scenario.outage is not None else (0.0, 0.0)
        return cls(scenario.delay_ns, scenario.jitter_ns, float(scenario.loss), scenario.order,
                   int(round(start * NS_PER_S)), int(round(length * NS_PER_S)))

    def in_outage(self, send_ns: int) -> bool:
        """True if a sample sent at ``send_ns`` falls in the outage window."""
        return 0 <= send_ns - self.outage_start_ns < self.outage_length_ns


@dataclass
class ChannelStats:
    """Counters of one direction."""

    pushed: int = 0
    lost: int = 0
    released: int = 0
    stale: int = 0
    cut: int = 0


@dataclass(order=True)
class _Entry:
    release_ns: int
    seq: int
    send_ns: int = field(compare=False)
    item: Any = field(compare=False)


class DelayLine(Generic[T]):
    """A one-way channel that delays, jitters and drops samples.

    Parameters
    ----------
    params : ChannelParams
    rng : numpy.random.Generator
        Source of the loss and jitter draws (seed it for reproducibility).
    block : int
        Number of random draws fetched at once.
    """

    def __init__(self, params: ChannelParams, rng: np.random.Generator, block: int = 4096) -> None:
        self._params = params
        self._rng = rng
        self._block = block
        self._uniform = np.empty(0)
        self._normal = np.empty(0)
        self._i = 0
        self._heap: list[_Entry] = []
        self._seq = 0
        self._last_release_ns = -1
        self._newest_released_send_ns = -1
        self.stats = ChannelStats()

    @property
    def params(self) -> ChannelParams:
        """Current parameters."""
        return self._params

    def set_params(self, params: ChannelParams) -> None:
        """Change delay, jitter, loss or order while running (applies to new samples)."""
        self._params = params

    def __len__(self) -> int:
        return len(self._heap)

    def _draw(self) -> tuple[float, float]:
        if self._i >= self._uniform.size:
            self._uniform = self._rng.random(self._block)
            self._normal = self._rng.standard_normal(self._block)
            self._i = 0
        i = self._i
        self._i += 1
        return float(self._uniform[i]), float(self._normal[i])

    def _schedule(self, send_ns: int) -> int | None:
        """The release time of a sample sent at ``send_ns`` (draws, counters, fifo), or None if lost."""
        p = self._params
        self.stats.pushed += 1
        uniform, normal = self._draw()
        if p.in_outage(send_ns):
            self.stats.cut += 1
            return None
        if uniform < p.loss:
            self.stats.lost += 1
            return None
        delay = p.delay_ns
        if p.jitter_ns:
            delay = max(0, delay + int(round(p.jitter_ns * normal)))
        release = send_ns + delay
        if p.order == "fifo":
            release = max(release, self._last_release_ns)
            self._last_release_ns = release
        return release

    def push(self, send_ns: int, item: T) -> int | None:
        """Offer a sample sent at ``send_ns``; return its release time (ns) or None if lost."""
        release = self._schedule(send_ns)
        if release is not None:
            heapq.heappush(self._heap, _Entry(release, self._seq, send_ns, item))
            self._seq += 1
        return release

    def offer(self, send_ns: int, item: T, now_ns: int) -> list[tuple[int, T]]:
        """:meth:`push`, then, if the sample is already due at ``now_ns``, :meth:`pop_due` ``(now_ns)``.

        The same draws, counters and results as those two calls; a sample due
        on arrival with nothing pending (every sample at zero delay) skips the
        heap, which is what a relay does at once.
        """
        if self._heap:
            release = self.push(send_ns, item)
            return self.pop_due(now_ns) if release is not None and release <= now_ns else []
        release = self._schedule(send_ns)
        if release is None:
            return []
        self._seq += 1
        if release > now_ns:
            heapq.heappush(self._heap, _Entry(release, self._seq - 1, send_ns, item))
            return []
        if send_ns < self._newest_released_send_ns:
            self.stats.stale += 1
            return []
        self._newest_released_send_ns = send_ns
        self.stats.released += 1
        return [(release, item)]

    def next_release_ns(self) -> int | None:
        """Release time of the next pending sample, ns, or None when empty."""
        return self._heap[0].release_ns if self._heap else None

    def pop_due(self, now_ns: int) -> list[tuple[int, T]]:
        """Remove and return ``(release_ns, item)`` of every sample due by ``now_ns``."""
        out: list[tuple[int, T]] = []
        heap = self._heap
        while heap and heap[0].release_ns <= now_ns:
            entry = heapq.heappop(heap)
            if entry.send_ns < self._newest_released_send_ns:
                self.stats.stale += 1
                continue
            self._newest_released_send_ns = entry.send_ns
            self.stats.released += 1
            out.append((entry.release_ns, entry.item))
        return out
