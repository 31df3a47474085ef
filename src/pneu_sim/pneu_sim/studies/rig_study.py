"""Beyond the paper: the rig model against the paper's rig failure, the stability boundary, and TDPA beside 4ch.

``python -m pneu_sim.rig_study [--json] [--out DIR]`` runs, in process, what
the report's section "Beyond the paper" shows.  ``python -m pneu_sim.rig_study
--diagnose BAG [--hose-slave L_M] [--hose-master L_M] [--delay S]`` reads a bag
(the real rig's, or a simulated one) and names the mechanism of its worst
oscillation (:mod:`pneu_sim.analysis.diagnose`: its frequency, which side carries it,
which signals).  The study:

1. **The failure** (:func:`failure_check`): the command of the paper's rig failure,
   ``simulate stiff 0.1 --gains exp --plant rig --hose 5`` and the same at
   0 s, with its verdict (which judges the last second, after the release),
   and the same settings in persistent contact (:func:`pneu_sim.studies.stability.contact_run`,
   the slave held on the obstacle), where an instability of the contact
   would show.
2. **Which effects** (:func:`effects`): each addition of the rig alone
   (friction, leakage, sensors, a 5 m hose) and together, persistent contact
   at 0 and 0.1 s, beside the linearized prediction where it applies
   (hoses and leakage; friction and the sensors are not in the linear model).
3. **The boundary** (:func:`boundary`): the largest stable delay of the
   persistent-contact loop against hose length and friction level (multiples
   of ``rig.yaml``'s), on the simulator and, for the hoses, from the
   linearized model; and (:func:`force_gain_boundary`) the largest stable
   C_f against hose length, where the hoses do move the boundary; and
   (:func:`valve_effect`) how the servovalve's spool lag and a one-period
   I/O delay move that C_f boundary.
4. **What it would take** (:func:`operator_scan`, :func:`grip_check`): the
   same linear model over the operator's grip (B_h, K_h of Eq. 17), the one
   parameter found that moves the delayed loop over the edge while 0 s stays
   stable; and on the simulator a light fingertip grip (:data:`FINGERTIP`)
   with the rig model, 4ch beside tdpa.
5. **The robust controller** (:func:`controllers`, :func:`robustness`,
   :func:`hybrid`): ``tdpa`` beside ``4ch`` over delay x hose x environment
   with the rig model and the experimental gains (the task's metrics, the
   position drift after the release, the energy the passivity controllers
   dissipated, and the persistent-contact verdict), with jitter and loss,
   and the hybrid matrix identified on the simulator for both.

A run counts as *unstable* in persistent contact when
:mod:`pneu_sim.analysis.metrics` finds a sustained oscillation (above 0.05 mm or
0.05 N and not decaying), as in :mod:`pneu_sim.studies.stability`.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model

import argparse
import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from pneu_sim.analysis import metrics as M
from pneu_sim.base.cli import run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.model.rig import HoseLengths

FAILURE_HOSE_M = 5.0
"""The hoses of the paper's rig failure as this study runs it (`simulate stiff 0.1 --gains exp --plant rig --hose 5`), m."""
HOSES_M = (0.0, 5.0, 10.0)
DELAYS_S = (0.0, 0.1, 0.5)
TABLE_DELAYS_S = (0.0, 0.1, 0.5)
FRICTION_LEVELS = (0.0, 1.0, 10.0)
"""Multiples of ``rig.yaml``'s Coulomb and breakaway friction."""
FORCE_GAINS_V_PER_N = (0.5, 0.75, 1.0)
FORCE_GAIN_HOSES_M = (0.0, 5.0, 10.0)
VALVE_FORCE_GAINS_V_PER_N = (0.4, 0.5, 0.6, 0.7, 0.8, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 3.5)
"""C_f grid of :func:`valve_effect`: fine around the hoses' 0.6-0.7 V/N and up to the 3.3 V/N without hose."""
VALVE_HOSES_M = (0.0, 5.0)
HAND_DAMPING_NS_PER_M = (50.0, 20.0, 5.0, 0.0)
HAND_STIFFNESS_N_PER_M = (2000.0, 1000.0, 500.0)
ROBUST_JITTER_S = 0.01
DRIFT_WINDOW_S = 1.0  # s: the end of a scenario over which the master-slave drift is taken
ROBUST_LOSS = 0.1
HYBRID_DELAYS_S = (0.0, 0.1)
FINGERTIP = {"stiffness_N_per_m": 200.0, "damping_Ns_per_m": 2.0, "mass_kg": 0.01}
"""A light fingertip grip instead of Eq. (17)'s hand (2000 N/m, 50 N s/m, 0.7 kg): grams of mass, a few
N s/m and a few hundred N/m, the order of the fingertip impedance measured by Hajian and Howe
("Identification of the mechanical impedance at the human finger tip", J. Biomech. Eng. 119(1),
109-114, 1997); at the soft end of it, as a light touch on the master."""
FINGERTIP_FAILURE_DELAY_S = 0.13
"""A one-way delay past the fingertip grip's margin on the soft obstacle with 5 m hoses on both sides (4ch, exp
gains, held in contact), s: the linear model's margin is 0.096 s, the simulator's first unstable delay 0.12 s on
a 0.01 s grid, tdpa's 0.15 s and tdpa-er's 0.16 s.  There 4ch oscillates and tdpa and tdpa-er hold."""
GRIP_DELAYS_S = (0.0, 0.1, FINGERTIP_FAILURE_DELAY_S, 0.5)
GRIP_HOSES_M = (0.0, 5.0)

Progress = Callable[[str], None]


def _quiet(_msg: str) -> None:
    pass


# --- model variants ------------------------------------------------------------------------------

def rig_variant(model: Model, *, friction: float = 1.0, leakage: bool = True, sensors: bool = True,
                friction_model: str | None = None):
    """``model`` with its rig's friction scaled by ``friction`` (and its model ``friction_model``, ``lugre`` or
    ``karnopp``, if given), leakage and sensor errors on or off.

    Scaling (:meth:`pneu_sim.model.friction.FrictionParams.scaled`) keeps LuGre's
    pre-sliding displacement and Karnopp's band wide enough for the larger
    friction (the rule of ``rig.yaml``).  Leakage off: zero
    clearances.  Sensors off: no noise, no quantization, no offset (the
    velocity is still the filtered difference).
    """
    rig = model.rig
    f = rig.friction.scaled(friction)
    if friction_model is not None:
        f = dataclasses.replace(f, model=friction_model)
    lk = rig.leakage if leakage else dataclasses.replace(
        rig.leakage, piston_radial_clearance_m=0.0, rod_radial_clearance_p_m=0.0, rod_radial_clearance_n_m=0.0)
    sn = rig.sensors if sensors else dataclasses.replace(
        rig.sensors, position_adc_bits=0, position_noise_m=0.0, force_adc_bits=0, force_noise_N=0.0,
        force_offset_N=0.0)
    return dataclasses.replace(model, rig=dataclasses.replace(rig, friction=f, leakage=lk, sensors=sn))


def with_gains(model: Model, position_gain_V_per_m: float, force_gain_V_per_N: float) -> tuple[Model, str]:
    """``(model, name)`` with an extra gain set ``name`` holding these gains."""
    from pneu_sim.config.loader import GainSet

    name = f"C_y={position_gain_V_per_m:g},C_f={force_gain_V_per_N:g}"
    sets = dict(model.gain_sets)
    sets[name] = GainSet(position_gain_V_per_m, force_gain_V_per_N)
    return dataclasses.replace(model, gain_sets=sets), name


# --- single measurements -------------------------------------------------------------------------

def contact(model: Model, environment: str, gains: str, delay_s: float, *, architecture: str = "4ch",
            plant: str = "rig", hose_m: float | None = None, jitter_s: float = 0.0, loss: float = 0.0) -> dict:
    """Persistent contact on the simulator: :func:`pneu_sim.analysis.metrics.observation` of its stability
    (``observed`` stable/unstable, the verdict and the dominant oscillation)."""
    from pneu_sim.studies.stability import contact_run

    run, _sim = contact_run(model, environment, gains, delay_s, architecture=architecture, plant=plant,
                            hose_m=hose_m, jitter_s=jitter_s, loss=loss)
    return M.observation(M.compute(run)["stability"])


def predicted(model: Model, environment: str, gains: str, delay_s: float, *, plant: str = "rig",
              hose_m: float | None = None) -> dict:
    """The sampled-data linear model (:func:`pneu_sim.studies.stability.dominant_mode`): hoses and leakage, no friction."""
    from pneu_sim.studies.stability import dominant_mode

    return dominant_mode(model, environment, gains, "4ch", delay_s, plant=plant, hose_m=hose_m)


def scenario_run(model: Model, environment: str, delay_s: float, *, architecture: str = "4ch", gains: str = "exp",
                 plant: str = "rig", hose_m: float | None = None, jitter_s: float = 0.0, loss: float = 0.0,
                 seed: int = 0) -> dict:
    """The whole scenario (approach, press, release): metrics, drift and the dissipated energies."""
    from pneu_sim.config.scenario import Scenario
    from pneu_sim.studies.simulate import Simulation

    sc = Scenario(environment, delay_s, gains=gains, architecture=architecture, plant=plant, hose_m=hose_m,
                  jitter_s=jitter_s, loss=loss, seed=seed)
    sim = Simulation(sc, model)
    run = sim.run()
    m = M.compute(run)
    t = run.slave.stamp_ns / 1e9
    last = t >= t[-1] - DRIFT_WINDOW_S
    drift = float(np.mean(run.master.position_m[last] - run.slave.position_m[last])) * 1e3
    dissipated = {}
    for role, side in (("master", sim.master_side), ("slave", sim.slave_side)):
        dissipated[role] = side.supervisor.law.dissipated_J
    return {"verdict": m["stability"]["verdict"], "sustained": m["stability"]["sustained"],
            "phase": m["stability"]["phase"], "oscillation": M.oscillation_text(M.observation(m["stability"])),
            "phases": {k: {"verdict": p["verdict"], "reason": p["reason"], "growth_per_s": p["growth_per_s"],
                           "kind": p["kind"], "signal": p["signal"], "amplitude": p["amplitude"],
                           "frequency_Hz": p.get("frequency_Hz")}
                       for k, p in m["stability"]["phases"].items()},
            "first_contact_s": m["first_contact_s"],
            "free_tracking_rms_mm": m["free_tracking_rms_mm"], "free_force_peak_N": m["free_force_peak_N"],
            "contact_force_mean_N": m["contact_force_mean_N"], "contact_force_rms_N": m["contact_force_rms_N"],
            "contact_tracking_rms_mm": m["contact_tracking_rms_mm"], "contact_fraction": m["contact_fraction"],
            "released": bool(not run.contact[-1]) if run.contact.size else True,
            "drift_mm": drift, "dissipated_J": dissipated}


# --- 1. the failure ------------------------------------------------------------------------------

def failure_check(model: Model, progress: Progress = _quiet) -> dict:
    """The rig-failure command at 0.1 s and 0 s (4ch, exp gains, rig, 5 m hoses), and in persistent contact."""
    rows = []
    for env in ("stiff", "soft"):
        for d in (0.1, 0.0):
            r: dict[str, Any] = {"environment": env, "delay_s": d,
                                 "scenario": scenario_run(model, env, d, hose_m=FAILURE_HOSE_M),
                                 "contact": contact(model, env, "exp", d, hose_m=FAILURE_HOSE_M)}
            rows.append(r)
            progress(f"failure check {env} {d:g} s: {r['scenario']['verdict']}, contact {r['contact']['observed']}")
    reproduced = any(r["contact"]["observed"] == "unstable" or r["scenario"]["sustained"]
                     for r in rows if r["delay_s"] == 0.1) and all(
        r["contact"]["observed"] == "stable" and not r["scenario"]["sustained"] for r in rows if r["delay_s"] == 0.0)
    return {"rows": rows, "reproduced": bool(reproduced)}


# --- 2. which effects ----------------------------------------------------------------------------

EFFECTS: tuple[tuple[str, str, Any, dict[str, Any]], ...] = (  # hoses: a length, per side, or None
    ("paper model", "paper", None, {}),
    ("+ friction", "rig", None, {"leakage": False, "sensors": False}),
    ("+ leakage", "rig", None, {"friction": 0.0, "sensors": False}),
    ("+ sensors", "rig", None, {"friction": 0.0, "leakage": False}),
    ("+ 5 m hoses", "paper", FAILURE_HOSE_M, {}),
    ("rig (all three)", "rig", None, {}),
    ("rig + 5 m hoses", "rig", FAILURE_HOSE_M, {}),
    ("rig + 5 m hoses, slave only (MRI)", "rig", HoseLengths(master_m=0.0, slave_m=FAILURE_HOSE_M), {}),
    ("rig, Karnopp friction, + 5 m hoses", "rig", FAILURE_HOSE_M, {"friction_model": "karnopp"}),
)
"""The effects table's rows: label, plant, hoses (both sides' length or per side), :func:`rig_variant` options.
Beside an MRI room only the slave has hoses; Karnopp's rigid stick beside the rig's LuGre pre-sliding."""


def effects(model: Model, environments=("stiff", "soft"), delays=(0.0, 0.1), progress: Progress = _quiet) -> list[dict]:
    """Each effect of the rig alone and together: persistent contact, and the linear model where it applies."""
    rows = []
    for env in environments:
        for label, plant, hose, opts in EFFECTS:
            m = rig_variant(model, **opts) if plant == "rig" else model
            cells = []
            for d in delays:
                obs = contact(m, env, "exp", d, plant=plant, hose_m=hose)
                pred = predicted(m, env, "exp", d, plant=plant, hose_m=hose)
                cells.append({"delay_s": d, **obs, "spectral_radius": pred["spectral_radius"],
                              "mode_Hz": pred["mode_Hz"], "predicted": pred["predicted"]})
            rows.append({"environment": env, "effect": label, "cells": cells,
                         "linear_model_covers": label not in ("+ friction", "+ sensors")})
            progress(f"effect {label}, {env}: " + ", ".join(f"{c['delay_s']:g} s {c['observed']}" for c in cells))
    return rows


# --- 3. the boundary -----------------------------------------------------------------------------

def _largest_stable(delays, verdicts) -> float | None:
    """Largest delay of the grid up to which every verdict is stable (None: unstable at the first)."""
    best = None
    for d, v in zip(delays, verdicts):
        if v != "stable":
            break
        best = d
    return best


def boundary(model: Model, environments=("stiff", "soft"), hoses=HOSES_M, frictions=FRICTION_LEVELS, delays=DELAYS_S,
             progress: Progress = _quiet) -> list[dict]:
    """Largest stable delay (grid) against hose length and friction level: simulator, and the linear model.

    The linear model has no friction: its row is the same for every
    friction level.  ``None``: unstable already at 0 s.
    """
    rows = []
    for env in environments:
        for hose in hoses:
            pred = [predicted(model, env, "exp", d, hose_m=hose) for d in delays]
            lin = _largest_stable(delays, [p["predicted"] for p in pred])
            for fr in frictions:
                m = rig_variant(model, friction=fr)
                obs = [contact(m, env, "exp", d, hose_m=hose) for d in delays]
                rows.append({"environment": env, "hose_m": hose, "friction": fr, "delays_s": list(delays),
                             "observed": [o["observed"] for o in obs],
                             "oscillation": [M.oscillation_text(o) for o in obs],
                             "largest_stable_s": _largest_stable(delays, [o["observed"] for o in obs]),
                             "spectral_radius": [p["spectral_radius"] for p in pred],
                             "largest_stable_linear_s": lin})
                progress(f"boundary {env}, hose {hose:g} m, friction x{fr:g}: simulator "
                         f"{rows[-1]['largest_stable_s']}, linear {lin}")
    return rows


def _critical_force_gain(model: Model, environment: str, delay_s: float, hose_m: float, lo: float = 0.05,
                         hi: float = 4.0, tol: float = 0.01) -> float | None:
    """Largest C_f (V/N, C_y of the exp gains) with the linear model stable, by bisection (None: none in [lo, hi])."""
    cy = model.gain_sets["exp"].position_gain_V_per_m

    def stable(cf: float) -> bool:
        m, name = with_gains(model, cy, cf)
        return predicted(m, environment, name, delay_s, hose_m=hose_m)["predicted"] == "stable"

    if not stable(lo):
        return None
    if stable(hi):
        return math.inf
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def force_gain_boundary(model: Model, environment: str = "stiff", hoses=FORCE_GAIN_HOSES_M, gains=FORCE_GAINS_V_PER_N,
                        delays=(0.0, 0.1), observed_delays=(0.1,), progress: Progress = _quiet) -> list[dict]:
    """The largest stable C_f against hose length: linear model (bisection) at each of ``delays``,
    simulator on a grid at each of ``observed_delays``."""
    cy = model.gain_sets["exp"].position_gain_V_per_m
    rows = []
    for hose in hoses:
        crit = {f"{d:g}": _critical_force_gain(model, environment, d, hose) for d in delays}
        obs = {}
        for d in observed_delays:
            verdicts = []
            for cf in gains:
                m, name = with_gains(model, cy, cf)
                verdicts.append(contact(m, environment, name, d, hose_m=hose)["observed"])
            obs[f"{d:g}"] = verdicts
        largest = {k: _largest_stable(list(gains), v) for k, v in obs.items()}
        rows.append({"environment": environment, "hose_m": hose, "force_gains_V_per_N": list(gains),
                     "observed": obs, "largest_stable_observed_V_per_N": largest,
                     "critical_linear_V_per_N": crit})
        progress(f"C_f boundary, hose {hose:g} m: linear {crit}, simulator {largest}")
    return rows


def valve_variants(model: Model) -> tuple[tuple[str, Model], ...]:
    """``(label, model)`` of :func:`valve_effect`: the static valve (the paper's); with ``rig.yaml``'s spool
    lag, the lag itself, the same valve as fast both ways as it closes (the linear model takes the lag as
    linear with the opening time constant, the slower: these two bracket it); and ``rig.yaml``'s valve
    with the board's one-period I/O delay."""
    from pneu_sim.model.spool import ValveDynamics

    v = dataclasses.replace(model.rig.valve, io_delay_periods=0)
    rows = [("static valve", ValveDynamics.static())]
    if v.has_spool:
        rows += [(f"spool lag ({1e3 * v.opening_time_s:g} / {1e3 * v.closing_time_s:g} ms)", v),
                 (f"lag {1e3 * v.closing_time_s:g} ms both ways",
                  dataclasses.replace(v, opening_time_s=v.closing_time_s))]
    rows.append(("spool lag + 1-period I/O delay" if v.has_spool else "static valve + 1-period I/O delay",
                 dataclasses.replace(v, io_delay_periods=1)))
    return tuple((label, dataclasses.replace(model, rig=dataclasses.replace(model.rig, valve=dyn)))
                 for label, dyn in rows)


def valve_effect(model: Model, environment: str = "stiff", hoses=VALVE_HOSES_M, gains=VALVE_FORCE_GAINS_V_PER_N,
                 delays=(0.0, 0.1), observed_delays=(0.1,), progress: Progress = _quiet) -> list[dict]:
    """How the valve's dynamics move the C_f boundary: :func:`force_gain_boundary` for each of
    :func:`valve_variants` (rig model, 4ch, C_y of the exp gains, held in contact)."""
    rows = []
    for label, m in valve_variants(model):
        for r in force_gain_boundary(m, environment, hoses=hoses, gains=gains, delays=delays,
                                     observed_delays=observed_delays):
            rows.append({"valve": label, **r})
            progress(f"valve {label}, hose {r['hose_m']:g} m: linear {r['critical_linear_V_per_N']}, simulator "
                     f"{r['largest_stable_observed_V_per_N']}")
    return rows


# --- 4. what it would take -----------------------------------------------------------------------

def operator_scan(model: Model, environments=("stiff", "soft"), damping=HAND_DAMPING_NS_PER_M,
                  stiffness=HAND_STIFFNESS_N_PER_M, delays=(0.0, 0.1), progress: Progress = _quiet) -> dict:
    """Spectral radius of the linear model over the operator's grip (Eq. 17's B_h, K_h), rig leakage, no hose.

    Also runs, on the simulator, each grip the model puts unstable at 0.1 s
    and stable at 0 s, to check it.
    """
    rows = []
    for env in environments:
        for bh in damping:
            for kh in stiffness:
                m = dataclasses.replace(model, hand=dataclasses.replace(model.hand, damping_Ns_per_m=bh,
                                                                        stiffness_N_per_m=kh))
                radii = [predicted(m, env, "exp", d)["spectral_radius"] for d in delays]
                row = {"environment": env, "damping_Ns_per_m": bh, "stiffness_N_per_m": kh,
                       "spectral_radius": radii}
                if radii[0] < 1.0 and radii[-1] >= 1.0:
                    row["simulator"] = [contact(m, env, "exp", d)["observed"] for d in delays]
                rows.append(row)
        progress(f"operator scan {env}")
    return {"delays_s": list(delays), "rows": rows}


def with_grip(model: Model, grip: dict = FINGERTIP):
    """``model`` with the operator's hand (Eq. 17) replaced by ``grip`` (its intended motion unchanged)."""
    return dataclasses.replace(model, hand=dataclasses.replace(model.hand, **grip))


GRIP_KEYS = ("mass_kg", "damping_Ns_per_m", "stiffness_N_per_m")


def grip_between(hand, firmness: float) -> dict:
    """A grip between :data:`FINGERTIP` (``firmness`` 0) and ``hand`` (1: Eq. 17's), each of mass, damping
    and stiffness interpolated geometrically (``fingertip^(1-s) hand^s``: the three span one to two decades).

    Raises
    ------
    ValueError
        ``firmness`` outside [0, 1].
    """
    if not 0.0 <= firmness <= 1.0:
        raise ValueError(f"firmness must be in [0, 1], got {firmness!r}")
    return {k: float(FINGERTIP[k] ** (1.0 - firmness) * getattr(hand, k) ** firmness) for k in GRIP_KEYS}


def grip_check(model: Model, environments=("soft", "stiff"), hoses=GRIP_HOSES_M, delays=GRIP_DELAYS_S,
               progress: Progress = _quiet) -> list[dict]:
    """The rig model touched with a fingertip grip: persistent contact, 4ch and tdpa, and the linear model."""
    m = with_grip(model)
    rows = []
    for env in environments:
        for hose in hoses:
            for d in delays:
                row = {"environment": env, "hose_m": hose, "delay_s": d,
                       "spectral_radius": predicted(m, env, "exp", d, hose_m=hose)["spectral_radius"],
                       "4ch": contact(m, env, "exp", d, hose_m=hose),
                       "tdpa": contact(m, env, "exp", d, architecture="tdpa", hose_m=hose)}
                rows.append(row)
                progress(f"fingertip grip {env} hose {hose:g} m {d:g} s: 4ch {row['4ch']['observed']}, "
                         f"tdpa {row['tdpa']['observed']}")
    return rows


# --- 5. the robust controller --------------------------------------------------------------------

def controllers(model: Model, architectures=("4ch", "tdpa"), delays=TABLE_DELAYS_S, hoses=HOSES_M,
                environments=("stiff", "soft"), progress: Progress = _quiet) -> list[dict]:
    """Delay x hose x environment for each architecture: the scenario's metrics and persistent contact."""
    rows = []
    for env in environments:
        for hose in hoses:
            for d in delays:
                for arch in architectures:
                    row = {"environment": env, "hose_m": hose, "delay_s": d, "architecture": arch,
                           "scenario": scenario_run(model, env, d, architecture=arch, hose_m=hose),
                           "contact": contact(model, env, "exp", d, architecture=arch, hose_m=hose)}
                    rows.append(row)
                    progress(f"{arch} {env} hose {hose:g} m {d:g} s: {row['scenario']['verdict']}, "
                             f"contact {row['contact']['observed']}, mean f_e {row['scenario']['contact_force_mean_N']}")
    return rows


def robustness(model: Model, architectures=("4ch", "tdpa"), delay_s: float = 0.5, hose_m: float = 10.0,
               environments=("stiff", "soft"), progress: Progress = _quiet) -> list[dict]:
    """The longest delay and hose with jitter and loss on the channel."""
    rows = []
    for env in environments:
        for arch in architectures:
            row = {"environment": env, "architecture": arch, "delay_s": delay_s, "hose_m": hose_m,
                   "jitter_s": ROBUST_JITTER_S, "loss": ROBUST_LOSS,
                   "scenario": scenario_run(model, env, delay_s, architecture=arch, hose_m=hose_m,
                                            jitter_s=ROBUST_JITTER_S, loss=ROBUST_LOSS),
                   "contact": contact(model, env, "exp", delay_s, architecture=arch, hose_m=hose_m,
                                      jitter_s=ROBUST_JITTER_S, loss=ROBUST_LOSS)}
            rows.append(row)
            progress(f"robustness {arch} {env}: {row['scenario']['verdict']}, contact {row['contact']['observed']}")
    return rows


def hybrid(model: Model, delays=HYBRID_DELAYS_S, progress: Progress = _quiet) -> list:
    """The hybrid matrix identified on the simulator (paper plant, exp gains) for 4ch and tdpa.

    Returns ``(architecture, Comparison)`` pairs (:func:`pneu_sim.studies.transparency.compare`);
    :func:`hybrid_summary` gives their figures.
    """
    from pneu_sim.studies.transparency import compare

    out = []
    for d in delays:
        for arch in ("4ch", "tdpa"):
            out.append((arch, compare(model, "exp", d, architecture=arch)))
            progress(f"hybrid matrix {arch} {d:g} s")
    return out


def hybrid_summary(pairs: list, band_Hz: float = 2.0) -> list[dict]:
    """Median |h_ij| over the operator's band (lines up to ``band_Hz``) of each identified matrix."""
    from pneu_sim.studies.transparency import ELEMENTS

    rows = []
    for arch, c in pairs:
        f = c.identified.frequencies_Hz
        sel = f <= band_Hz
        rows.append({"architecture": arch, "delay_s": c.delay_s, "band_Hz": band_Hz,
                     **{f"{name}_abs": float(np.median(np.abs(c.identified.element(name))[sel]))
                        for name, _unit in ELEMENTS}})
    return rows


def summary_cells(rows: list[dict], architecture: str) -> dict:
    """Stability and task checks of one architecture over :func:`controllers`' rows."""
    mine = [r for r in rows if r["architecture"] == architecture]
    ref = {r["environment"]: r["scenario"]["contact_force_mean_N"] for r in rows
           if r["architecture"] == "4ch" and r["delay_s"] == 0.0 and r["hose_m"] == 0.0}
    ok = [r for r in mine if r["contact"]["observed"] == "stable" and not r["scenario"]["sustained"]]
    task = [r for r in mine if r["scenario"]["first_contact_s"] is not None and r["scenario"]["released"]
            and ref.get(r["environment"]) and abs(r["scenario"]["contact_force_mean_N"] - ref[r["environment"]])
            <= 0.5 * ref[r["environment"]]]
    return {"cells": len(mine), "stable": len(ok), "task_done": len(task)}


STUDY_PARTS: tuple[tuple[str, str, dict[str, Any]], ...] = (  # (key, function, keyword arguments of one piece),
    # longest first; a key's pieces concatenate
    ("boundary", "boundary", {"environments": ("stiff",)}),
    ("boundary", "boundary", {"environments": ("soft",)}),
    ("controllers", "controllers", {"environments": ("stiff",)}),
    ("controllers", "controllers", {"environments": ("soft",)}),
    ("force_gain_boundary", "force_gain_boundary", {"hoses": (10.0,)}),
    ("valve", "valve_effect", {"hoses": (5.0,)}),
    ("valve", "valve_effect", {"hoses": (0.0,)}),
    ("grip", "grip_check", {"environments": ("soft",)}),
    ("grip", "grip_check", {"environments": ("stiff",)}),
    ("effects", "effects", {}),
    ("force_gain_boundary", "force_gain_boundary", {"hoses": (5.0,)}),
    ("force_gain_boundary", "force_gain_boundary", {"hoses": (0.0,)}),
    ("robustness", "robustness", {}),
    ("failure", "failure_check", {}),
    ("operator", "operator_scan", {}),
)
"""The study in independent pieces (:func:`submit_study`); concatenated in the order of their functions'
default arguments, they are exactly what one call of each function gives."""
QUICK: dict[str, dict[str, Any]] = {"boundary": {"frictions": (0.0, 1.0)}, "controllers": {"hoses": (0.0, 5.0)},
         "grip": {"delays": (0.0, 0.1, FINGERTIP_FAILURE_DELAY_S)}, "valve": {"gains": (0.5, 0.6, 0.7, 1.0, 1.5, 2.0, 3.0, 3.5)}}
"""``quick``: fewer grid points in the longest pieces (the report's ``--quick``; the same functions and rows,
fewer of them: friction x10, the 10 m hoses of the controllers table and the fingertip grip at 0.5 s left
out, a coarser C_f grid for the valve)."""
_ORDER = {"boundary": ("stiff", "soft"), "controllers": ("stiff", "soft"), "grip": ("soft", "stiff"),
          "force_gain_boundary": (0.0, 5.0, 10.0), "valve": (0.0, 5.0)}


def submit_study(model: Model, progress: Progress = _quiet, pool=None, quick: bool = False) -> dict:
    """Submit the pieces of :func:`study` to ``pool`` (:func:`pneu_sim.base.parallel.executor`; default: run
    them now, one after another); returns what :func:`gather_study` takes.  ``quick``: :data:`QUICK`'s
    coarser grids."""
    from pneu_sim.base.parallel import Serial

    pool = pool if pool is not None else Serial()
    parts = [(key, fn, {**kw, **(QUICK.get(key, {}) if quick else {})}) for key, fn, kw in STUDY_PARTS]
    return {"t0": time.perf_counter(),
            "pieces": [(key, kw, pool.submit(globals()[fn], model, progress=progress, **kw))
                       for key, fn, kw in parts]}


def gather_study(submitted: dict) -> dict:
    """The results of :func:`submit_study`'s pieces, as :func:`study` returns them."""
    out: dict = {}
    pieces: dict[str, list] = {}
    for key, kw, fut in submitted["pieces"]:
        pieces.setdefault(key, []).append((kw, fut.result()))
    for key, got in pieces.items():
        if key in _ORDER:
            arg = "hoses" if key in ("force_gain_boundary", "valve") else "environments"
            rank = {v: i for i, v in enumerate(_ORDER[key])}
            out[key] = [row for kw, rows in sorted(got, key=lambda g: rank[g[0][arg][0]]) for row in rows]
        else:
            (_, out[key]), = got
    out = {k: out[k] for k in ("failure", "effects", "boundary", "force_gain_boundary", "valve", "operator", "grip",
                               "controllers", "robustness")}
    out["summary"] = {arch: summary_cells(out["controllers"], arch) for arch in ("4ch", "tdpa")}
    out["elapsed_s"] = time.perf_counter() - submitted["t0"]
    return out


def study(model: Model, progress: Progress = _quiet, pool=None) -> dict:
    """Everything above (the report's section), as one JSON-serializable dict (hybrid matrices excluded);
    its pieces on ``pool`` (:func:`pneu_sim.base.parallel.executor`), or one after another."""
    return gather_study(submit_study(model, progress, pool))


def _show(msg: str) -> None:
    print(f"[rig_study] {msg}", file=sys.stderr, flush=True)


def _diagnose_command(args, json_safe) -> int:
    from pneu_sim.analysis.diagnose import diagnose_bag
    from pneu_sim.model.rig import check_hose

    for name in ("hose", "hose_master", "hose_slave"):
        problem = check_hose(getattr(args, name))
        if problem:
            raise ScenarioError("--" + name.replace("_", "-"), problem)
    hm = args.hose if args.hose_master is None else args.hose_master
    hs = args.hose if args.hose_slave is None else args.hose_slave
    if args.delay is not None and not (math.isfinite(args.delay) and 0.0 <= args.delay <= 10.0):
        raise ScenarioError("--delay", f"must be in [0, 10] s, got {args.delay!r}")
    res = diagnose_bag(args.diagnose, hose_master_m=hm, hose_slave_m=hs, delay_s=args.delay)
    if args.json:
        print(json.dumps(json_safe(res), allow_nan=False))
        return 0
    if res["mechanism"] is None:
        print(f"{res['bag']}: {res['why']} (verdict {res['stability_verdict']})")
        return 0
    f = "n/a" if res["frequency_Hz"] is None else f"{res['frequency_Hz']:.2f} Hz"
    ph = "" if res["slave_phase_deg"] is None else f", slave position {res['slave_phase_deg']:+.0f} deg on the master's"
    print(f"{res['bag']}: {res['mechanism']} ({res['verdict']} in {res['phase']}, {f}, on the {res['side']}{ph})")
    print(f"  why: {res['why']}")
    print(f"  carried by: {', '.join(res['carriers']) or 'n/a'}")
    print(f"  (delay {res['delay_s']:g} s from {'--delay' if args.delay is not None else 'the bag'}, "
          f"rate {res['rate_Hz']:.0f} Hz, hoses master {hm:g} m / slave {hs:g} m)")
    return 0


def command(argv: list[str] | None) -> int:
    from pneu_sim.base.cli import json_safe
    from pneu_sim.config.loader import load_model

    parser = argparse.ArgumentParser(prog="python -m pneu_sim.rig_study", description=__doc__.split("\n\n")[0])
    parser.add_argument("--params-dir", default=None)
    parser.add_argument("--json", action="store_true", help="print the results as one JSON object")
    parser.add_argument("--out", type=Path, default=None, metavar="FILE.json", help="also write the results here")
    parser.add_argument("--plot", type=Path, default=None, metavar="DIR",
                        help="draw the stability boundary and the controllers' table into DIR (two PNG files)")
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help="worker processes (default: one per CPU; 1: one after another, the same results)")
    parser.add_argument("--diagnose", type=Path, default=None, metavar="BAG",
                        help="name the mechanism of the worst oscillation in a bag (no study)")
    parser.add_argument("--hose", type=float, default=0.0, metavar="L_M",
                        help="with --diagnose: both sides' hose length, m (a bag does not hold it; default 0)")
    parser.add_argument("--hose-master", type=float, default=None, metavar="L_M",
                        help="with --diagnose: the master's hose length, m (default: --hose)")
    parser.add_argument("--hose-slave", type=float, default=None, metavar="L_M",
                        help="with --diagnose: the slave's hose length, m (default: --hose; beside an MRI room: 5)")
    parser.add_argument("--delay", type=float, default=None, metavar="S",
                        help="with --diagnose: the one-way delay, s (default: the bag's)")
    args = parser.parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        raise ScenarioError("--jobs", f"must be >= 1, got {args.jobs}")
    if args.diagnose is not None:
        return _diagnose_command(args, json_safe)
    from pneu_sim.base.cli import check_writable

    if args.out is not None:
        check_writable("--out", args.out, ".json")
    if args.plot is not None:
        import os

        if args.plot.exists() and not (args.plot.is_dir() and os.access(args.plot, os.W_OK)):
            raise ScenarioError("--plot", f"{args.plot} is not a writable directory")
        if not args.plot.exists():
            check_writable("--plot", args.plot)  # its parent: it is made
    model = load_model(args.params_dir)
    from pneu_sim.base.parallel import executor

    with executor(args.jobs) as pool:
        res = study(model, _show, pool)  # progress on stderr, with --json too
    text = json.dumps(json_safe(res), allow_nan=False)
    if args.out is not None:
        args.out.write_text(text + "\n")
    if args.plot is not None:
        from pneu_sim.analysis.plots import plot_boundary, plot_controllers

        args.plot.mkdir(parents=True, exist_ok=True)
        plot_boundary(res["boundary"], res["force_gain_boundary"], args.plot / "rig_boundary.png",
                      title="Stability boundary of the rig model in persistent contact (4ch, experimental gains)")
        plot_controllers(res["controllers"], args.plot / "rig_controllers.png",
                         title="4ch (solid) and tdpa (dashed), rig model, experimental gains: the task's metrics")
    print(text if args.json else tables(res))
    return 0


def tables(res: dict) -> str:
    """The study's main results as text: the stability boundary, the controllers' table and its summary."""
    lines = ["stability boundary in persistent contact (4ch, exp gains): largest stable delay, s "
             "(simulator / linear model; - : unstable at 0 s)",
             f"{'env':6} {'hose m':>6} {'friction':>8} {'simulator':>9} {'linear':>7}"]

    def d(x) -> str:
        return "-" if x is None else f"{x:g}"

    for r in res["boundary"]:
        lines.append(f"{r['environment']:6} {r['hose_m']:6g} {'x' + format(r['friction'], 'g'):>8} "
                     f"{d(r['largest_stable_s']):>9} {d(r['largest_stable_linear_s']):>7}")
    lines += ["", "controllers (rig model, exp gains): the whole scenario and the persistent contact",
              f"{'env':6} {'hose m':>6} {'delay s':>7} {'arch':5} {'scenario':12} {'held in contact':16} "
              f"{'mean f_e N':>10} {'f_h-f_e RMS N':>13}"]
    for r in res["controllers"]:
        sc = r["scenario"]

        def num(x, f: str) -> str:
            return "-" if x is None else format(x, f)

        lines.append(f"{r['environment']:6} {r['hose_m']:6g} {r['delay_s']:7g} {r['architecture']:5} "
                     f"{sc['verdict']:12} {r['contact']['observed']:16} {num(sc['contact_force_mean_N'], '.1f'):>10} "
                     f"{num(sc['contact_force_rms_N'], '.2f'):>13}")
    sm = res["summary"]
    lines += ["", "stable (scenario and held in contact): " + ", ".join(
        f"{arch} {sm[arch]['stable']} of {sm[arch]['cells']} cells (task done in {sm[arch]['task_done']})"
        for arch in sm), f"elapsed {res['elapsed_s']:.0f} s"]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
