"""Servovalve dynamics: the spool's lag between the command and the opening, and the board's I/O delay.

The paper takes its jet-pipe servovalves as static (their bandwidth "supposed to be greater than that
of cylinders"): the opening follows the voltage at once, Eq. (4) maps it to the flows.  A real valve's
spool (a jet-pipe's deflected nozzle) takes time to move, and it does not take the same time both ways:
the paper's group report valves that open in about 1.3 ms and close in about 0.2 ms (Le, Pham,
Tavakoli, Moreau, IROS 2010, as cited for this rig).

Model (``model: first-order``): the opening is an equivalent voltage ``s`` (V; Eq. (4) is evaluated at
``s`` instead of the command ``c``), a first-order lag whose time constant is the opening one while the
spool moves away from null and the closing one while it moves towards null::

    ds/dt = (c - s) / tau(s, c),   tau = tau_open  if (c - s) s > 0 or s = 0   (|s| growing)
                                         tau_close otherwise                   (|s| falling)

The valves of chambers P and N take ``u`` and ``-u``: their openings mirror each other, one state
holds both.  With the command held over a period (the DAC's zero-order hold) the lag has a closed
form, also when the spool crosses null (closing to 0, then opening on the other side):
:func:`spool_position`.  The kernel evaluates it at each RK4 stage's time from the period's start,
so the spool costs no integration step and needs no substep (a 0.2 ms lag is beyond the explicit
integrator's limit at its 0.5 ms substep).

``io_delay_periods: 1``: the board's input/output delay of one sample; the voltage computed from
the sensors read at ``t_k`` reaches the valve at ``t_{k+1}`` (a loop that writes its output at the
start of the next period).  Off (0) by default: the DS1104's loop writes within the period.

Linear models (:func:`pneu_sim.analysis.linearize.linearize_kernel`) take the lag as linear with the opening
time constant: the slower of the two, so their spool lag is an upper bound on the real one's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneu_sim.base.jit import _jit
from pneu_sim.model.params import InvalidField, non_negative

MODELS = ("static", "first-order")
"""Spool models of ``valve_dynamics.model``."""
SPOOL_PACK_SIZE = 3
"""Length of :meth:`ValveDynamics.packed`: ``[on, tau_open_s, tau_close_s]``."""
SPOOL_STATES = 1
"""States a first-order spool adds to the kernel: its equivalent opening ``s``, V."""
IO_DELAYS = (0, 1)
"""Board I/O delays ``io_delay_periods`` accepts, control periods."""


@dataclass(frozen=True)
class ValveDynamics:
    """The servovalve's spool lag and the board's I/O delay (``rig.yaml``'s ``valve_dynamics``).

    Attributes
    ----------
    model : str
        ``static`` (the paper's: the opening is the command) or ``first-order`` (:data:`MODELS`).
    opening_time_s : float
        tau_open, the lag's time constant while the opening grows, s (> 0 with ``first-order``).
    closing_time_s : float
        tau_close, its time constant while the opening falls towards null, s (> 0 with ``first-order``).
    io_delay_periods : int
        The board's input/output delay, control periods (0 or 1, :data:`IO_DELAYS`).
    """

    model: str
    opening_time_s: float
    closing_time_s: float
    io_delay_periods: int

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise InvalidField("model", f"must be one of {', '.join(MODELS)}, got {self.model!r}")
        non_negative(self, "opening_time_s", "closing_time_s")
        if self.model == "first-order":
            for name in ("opening_time_s", "closing_time_s"):
                if not getattr(self, name) > 0.0:
                    raise InvalidField(name, f"must be > 0 with model first-order, got {getattr(self, name)!r}")
        if isinstance(self.io_delay_periods, bool) or self.io_delay_periods not in IO_DELAYS:
            raise InvalidField("io_delay_periods", f"must be 0 or 1, got {self.io_delay_periods!r}")

    @classmethod
    def static(cls) -> ValveDynamics:
        """The paper's valve: no lag, no I/O delay."""
        return cls("static", 0.0, 0.0, 0)

    @property
    def has_spool(self) -> bool:
        """Whether the opening lags the command (``first-order``)."""
        return self.model == "first-order"

    def packed(self) -> np.ndarray:
        """``[on, tau_open_s, tau_close_s]`` for the kernel (zeros when static)."""
        if not self.has_spool:
            return np.zeros(SPOOL_PACK_SIZE)
        return np.array([1.0, self.opening_time_s, self.closing_time_s], dtype=np.float64)


@_jit
def spool_position(s0: float, c: float, t: float, tau_open: float, tau_close: float) -> float:
    """The opening (equivalent V) ``t`` s after it was ``s0`` V, the command ``c`` V held (module docstring).

    Exact: while ``|s|`` grows ``s = c + (s0 - c) exp(-t / tau_open)``; while it falls towards a command
    on the same side of null (or null itself) the same with ``tau_close``; towards a command on the
    other side it closes with ``tau_close`` until null, at ``t0 = tau_close ln((s0 - c) / -c)``, and
    opens from there with ``tau_open``.
    """
    d = c - s0
    if t <= 0.0 or d == 0.0:
        return s0
    if s0 == 0.0 or (d > 0.0) == (s0 > 0.0):  # away from null: opening
        return c - d * math.exp(-t / tau_open)
    if c == 0.0 or (c > 0.0) == (s0 > 0.0):  # towards null, stopping short of it (or at it)
        return c - d * math.exp(-t / tau_close)
    t0 = tau_close * math.log((s0 - c) / -c)
    if t <= t0:
        return c - d * math.exp(-t / tau_close)
    return c * -math.expm1(-(t - t0) / tau_open)


def spool_rate(s: float, c: float, tau_open: float, tau_close: float) -> float:
    """``ds/dt`` of the lag at opening ``s`` and command ``c``, V/s (the ODE :func:`spool_position` solves)."""
    growing = s == 0.0 or (c - s) * s > 0.0
    return (c - s) / (tau_open if growing else tau_close)
