"""Margins of the held-contact loop from the sampled-data linear model, and their check by a sweep.

The sampled-data model of the teleoperator held on the obstacle (:func:`pneu_sim.studies.stability.dominant_mode`)
is stable or not at each point; along one parameter its boundary is a margin:

* :func:`delay_margin`: the shortest one-way delay (a whole number of control periods) at which the loop is
  unstable, the other parameters fixed;
* :func:`critical_grip`: the grip firmness below which the loop is unstable
  (:func:`pneu_sim.studies.rig_study.grip_between`: 0 the fingertip grip, 1 Eq. 17's hand), the delay fixed; over
  delay x hose it is the critical-grip surface.

Each bisects between two points of a grid, one predicted stable and one unstable, down to one period (the delay)
or ``tol`` (the firmness).  Stability need not be monotone in either (a delayed loop can regain stability at a
longer delay), so a margin is the first crossing of the grid, from the short-delay or firm-grip end.
:func:`check_margins` compares them with the simulator's verdicts on the same grid, cell by cell of a sweep
(:mod:`pneu_sim.studies.sweep`): they agree when the simulator's first unstable grid value is the first grid value
past the margin, or one step from it (both stable over the grid included).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from pneu_sim.config.loader import Model


def _radius(model: Model, environment: str, gains: str, architecture: str, delay_s: float, plant: str,
            hose_m: Any) -> float:
    from pneu_sim.control.law import linear_name
    from pneu_sim.studies.stability import dominant_mode

    return dominant_mode(model, environment, gains, linear_name(architecture), delay_s, plant=plant,
                         hose_m=hose_m)["spectral_radius"]


def bisect_delay(model: Model, environment: str, gains: str, stable_s: float, unstable_s: float, *,
                 architecture: str = "4ch", plant: str = "rig", hose_m: Any = None) -> float:
    """The shortest delay in ``(stable_s, unstable_s]`` (whole periods) found unstable by bisection, s.

    ``stable_s`` must be predicted stable and ``unstable_s`` unstable (and ``stable_s < unstable_s``).
    """
    period_s = model.period_ns / 1e9
    lo, hi = round(stable_s / period_s), round(unstable_s / period_s)
    if not lo < hi:
        raise ValueError(f"need stable_s < unstable_s, got {stable_s!r}, {unstable_s!r}")
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _radius(model, environment, gains, architecture, mid * period_s, plant, hose_m) < 1.0:
            lo = mid
        else:
            hi = mid
    return hi * period_s


def delay_margin(model: Model, environment: str, gains: str, *, architecture: str = "4ch", plant: str = "rig",
                 hose_m: Any = None, max_delay_s: float = 0.5, step_s: float = 0.01) -> dict:
    """The loop's delay margin: the shortest whole-period delay at which it is predicted unstable.

    Scans ``0, step_s, ..., max_delay_s`` and bisects (:func:`bisect_delay`) after the last stable scan point.
    ``{"delay_margin_s": s or None (stable over the scan; 0.0: unstable without delay), "max_delay_s"}``.
    """
    n = int(math.floor(max_delay_s / step_s + 1e-9))
    grid = [round(i * step_s, 12) for i in range(n + 1)]
    last = None
    for d in grid:
        if _radius(model, environment, gains, architecture, d, plant, hose_m) >= 1.0:
            margin = 0.0 if last is None else bisect_delay(model, environment, gains, last, d,
                                                            architecture=architecture, plant=plant, hose_m=hose_m)
            return {"delay_margin_s": margin, "max_delay_s": max_delay_s}
        last = d
    return {"delay_margin_s": None, "max_delay_s": max_delay_s}


def _with_firmness(model: Model, firmness: float) -> Model:
    from pneu_sim.studies.rig_study import grip_between, with_grip

    return with_grip(model, grip_between(model.hand, firmness))


def bisect_grip(model: Model, environment: str, gains: str, delay_s: float, unstable: float, stable: float, *,
                architecture: str = "4ch", plant: str = "rig", hose_m: Any = None, tol: float = 0.005) -> float:
    """The firmness between ``unstable`` and ``stable`` (``unstable < stable``) where the predicted verdict
    changes, to ``tol``: the midpoint of the last bracket."""
    if not unstable < stable:
        raise ValueError(f"need unstable < stable, got {unstable!r}, {stable!r}")
    lo, hi = unstable, stable
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if _radius(_with_firmness(model, mid), environment, gains, architecture, delay_s, plant, hose_m) < 1.0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def critical_grip(model: Model, environment: str, gains: str, delay_s: float, *, architecture: str = "4ch",
                  plant: str = "rig", hose_m: Any = None, scan: int = 11, tol: float = 0.005) -> dict:
    """The firmest grip at which the loop is predicted unstable, from the firm end.

    Scans ``scan`` firmness values from 1 (Eq. 17's hand) down to 0 (the fingertip grip); at the first one found
    unstable, bisects (:func:`bisect_grip`) to the stable value above it.  ``{"critical_firmness": s}``: below
    ``s`` the loop is unstable; None: stable at every firmness scanned; 1.0: unstable already with Eq. 17's hand.
    """
    grid = [1.0 - i / (scan - 1) for i in range(scan)]
    above = None
    for s in grid:
        if _radius(_with_firmness(model, s), environment, gains, architecture, delay_s, plant, hose_m) >= 1.0:
            crit = 1.0 if above is None else bisect_grip(model, environment, gains, delay_s, s, above,
                                                         architecture=architecture, plant=plant, hose_m=hose_m,
                                                         tol=tol)
            return {"delay_s": delay_s, "critical_firmness": crit}
        above = s
    return {"delay_s": delay_s, "critical_firmness": None}


GRIP_FIRMNESS = {"eq17": 1.0, "fingertip": 0.0}
"""The named grips' firmness (:func:`pneu_sim.studies.rig_study.grip_between` gives exactly these two)."""


def firmness(grip: str) -> float:
    """A sweep's ``grip`` value as a firmness in [0, 1]."""
    return GRIP_FIRMNESS[grip] if grip in GRIP_FIRMNESS else float(grip)


def series(rows: list[dict], along: str, axes: Sequence[str]) -> dict[tuple, list[dict]]:
    """``rows`` (a sweep's) grouped by every axis but ``along``, in the order of their first row."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r[a] for a in axes if a != along), []).append(r)
    return groups


def margin_series(rows: list[dict], axes: Sequence[str]) -> list[dict]:
    """The margins along a sweep's delay axis and along its grip axis, series by series, from its cells.

    ``rows``: the sweep's cells (each with its axes, ``predicted`` and ``observed``).  A series is every cell that
    differs only along ``delay_s`` (sorted by delay) or only along ``grip`` (sorted from the firmest, as
    :func:`firmness`); one of a single cell is left out.  Each entry: ``series`` (the other axes), ``along``,
    ``grid``, ``linear_first_unstable`` and ``simulator`` (the first grid value predicted, and observed,
    unstable from the short-delay or firm end; None: none), ``agree`` (their grid indices at most one step apart,
    both None included), and ``bracket``: the two grid values, stable then unstable, between which
    :func:`locate` finds the linear margin (None: it is the first grid value, or there is none), ``linear``: that
    margin (until located, ``linear_first_unstable``).
    """
    out: list[dict] = []
    for along in ("delay_s", "grip"):
        for key, rs in series(rows, along, axes).items():
            if len(rs) < 2:
                continue
            value = firmness if along == "grip" else float
            rs = sorted(rs, key=lambda r: -value(r[along]) if along == "grip" else value(r[along]))
            grid = [value(r[along]) for r in rs]
            ip = next((i for i, r in enumerate(rs) if r["predicted"] == "unstable"), None)
            io = next((i for i, r in enumerate(rs) if r["observed"] == "unstable"), None)
            agree = (ip is None and io is None) or (ip is not None and io is not None and abs(ip - io) <= 1)
            first = None if ip is None else grid[ip]
            out.append({"series": dict(zip([a for a in axes if a != along], key)), "along": along, "grid": grid,
                        "linear_first_unstable": first, "linear": first,
                        "simulator": None if io is None else grid[io], "agree": bool(agree),
                        "bracket": [grid[ip - 1], grid[ip]] if ip is not None and ip > 0 else None})
    return out


def locate(model: Model, gains: str, entry: dict) -> float:
    """The linear margin inside ``entry``'s bracket (:func:`margin_series`): the shortest unstable delay
    (:func:`bisect_delay`) or the critical firmness (:func:`bisect_grip`) of its series.

    ``model`` and ``gains`` (a gain-set name in it) are the series' own: along the delay, with the series' grip;
    along the grip, with Eq. (17)'s hand (the firm end).  The architecture, plant, hoses (``hose_slave_m``,
    ``hose_master_m``) and, along the delay, the grip's delay come from ``entry["series"]``.
    """
    from pneu_sim.model.rig import HoseLengths

    s = entry["series"]
    hose = HoseLengths(master_m=float(s.get("hose_master_m", 0.0)), slave_m=float(s.get("hose_slave_m", 0.0)))
    common = {"architecture": s["architecture"], "plant": s["plant"], "hose_m": hose}
    lo, hi = entry["bracket"]
    if entry["along"] == "delay_s":
        return bisect_delay(model, s["environment"], gains, lo, hi, **common)
    return bisect_grip(model, s["environment"], gains, float(s["delay_s"]), hi, lo, **common)
