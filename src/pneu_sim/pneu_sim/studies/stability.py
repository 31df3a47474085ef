"""Stability of the delayed loop in contact: the sampled-data linear model, and Eq. (14)/(16).

Sampled-data model (the prediction to compare with the simulator): master
(with the hand's mass, spring and damper) and slave (merged with the
environment's body, i.e. in permanent contact), each linearized at the contact
position (Eq. 5) and discretized exactly with the zero-order hold of the
500 Hz controller; force sensors as the same linear functions of the state
as in :mod:`pneu_sim.model.kernel`; the 4-channel law with its remote terms taken
``d = round(T_d / period)`` samples late (``z^-d``, exact for delays that are
multiples of the period).  The loop is stable iff the spectral radius of its
closed-loop matrix is below 1; the dominant eigenvalue's angle gives the
frequency of the mode that grows.  Valve saturation is not in the linear model:
a growing mode in it shows in the simulator as a bounded limit cycle.

Continuous model (the paper's Eq. 14 and 16): the quasi-polynomial
``χ(s) = Z_h + Z_e e^{-2 s T_d} + Z_m / C_f`` with ``Z_m = s (s² + 2ξω₀ s + ω₀²)/Λ``
(Eq. 8) and the exact delay, right-half-plane roots counted by the argument
principle (and found by Newton in the loop's band, :func:`rhp_roots_in_band`).
It is stable without delay and unstable beyond microseconds of delay: the
delayed inertia ``M_e s²`` outweighs the undelayed ``s³ / (Λ C_f)`` up to about
``M_e Λ C_f`` rad/s (1e6 rad/s stiff), which gives thousands of roots up there,
and at 0.1 s it also has growing roots of a few hertz.  Eq. (16) is the loop of
the *ideal* hybrid matrix (Eq. 13 with the delays of Eq. 15); the implemented
law has position channels (C_y) and the K_F-corrected force channels that it
leaves out, and the sampled-data model of that law is stable at every delay
with the exp gains.  So the two models disagree, and the simulator sides with
the sampled-data one.

The rig model: with ``plant="rig"`` or a hose, each side is instead
the simulator's own kernel linearized numerically at the contact position
(:func:`pneu_sim.analysis.linearize.linearize_kernel`): hoses (their line states) and
leakage are in the model, friction is left out (Coulomb friction and stiction
are not differentiable at rest), the sensors' noise is not a dynamic.  ``tdpa``
switches its damping on the energy it observes and has no linear model; a
sweep of it predicts the ``4ch`` law it adds to and observes ``tdpa``.

Check against the simulator (:func:`delay_sweep`, :func:`force_gain_sweep`):
runs with the slave pressed on the obstacle (:func:`contact_run`); a
``sustained`` oscillation in :mod:`pneu_sim.analysis.metrics` is "observed unstable".
Each run takes about 0.1 s, so the sweeps run one after the other (batching
runs in one vectorized kernel would not pay).

``python -m pneu_sim.stability [--env stiff] [--gains sim] [--arch 4ch] [--plant paper|rig] [--hose L_M]
[--delays 0,0.01,0.1] [--sweep] [--nyquist FILE.png] [--plot FILE.png] [--json]``
"""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from pneu_sim.base.cli import parse_delays, run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.loader import Model
from pneu_sim.config.scenario import (  # noqa: F401  (the press-hold motion's points, named here too)
    APPROACH_M,
    PRESS_FORCE_N,
    RISE_S,
    Scenario,
    press_points,
)
from pneu_sim.control.law import law_class, linear_gains, linear_name
from pneu_sim.drivers.plants import Plant, plant_for


def _side(model: Model, y_m: float, load: tuple[float, float, float], sensor: str):
    """Continuous (A, B) of one side with its load, and the rows giving its position and force sensor."""
    from pneu_sim.analysis.linearize import linearize

    lin = linearize(model.cylinder, model.valve, y_m, 0.0)
    a, b = lin.A.copy(), lin.B.copy()
    c = model.cylinder
    mass, damping, stiffness = load
    a[2, :] = np.array([c.piston_area_m2, -c.piston_area_m2, -(c.viscous_friction_Ns_per_m + damping),
                        -stiffness]) / (c.mass_kg + mass)
    acc = a[2, :].copy()
    v, y = np.array([0.0, 0.0, 1.0, 0.0]), np.array([0.0, 0.0, 0.0, 1.0])
    if sensor == "hand":  # f_h = K_h (r - y) + B_h (dr - v) - M_h a, deviations with r fixed
        force = -stiffness * y - damping * v - mass * acc
    else:  # f_e = M_e a + B_e v + K_e (y - y_c)
        force = mass * acc + damping * v + stiffness * y
    return a, b, y, force


def _rig_sides(model: Model, environment: str, plant: str, hose_m: float | None):
    """(A, B, position row, force row) of master and slave from the kernel's own equations.

    :func:`pneu_sim.analysis.linearize.linearize_kernel` of the simulated cylinders of
    ``plant`` with ``hose_m`` (hoses and leakage in the linear model; friction
    left out, see there), at the contact position: the master with the hand,
    the slave merged with the environment's body.
    """
    from pneu_sim.analysis.linearize import linearize_kernel
    from pneu_sim.drivers.sim_plant import simulated_cylinder

    e = model.environments[environment]
    y = e.contact_position_m
    start = model.hand.start_m
    scenario = Scenario(environment, 0.0, plant=plant, hose_m=hose_m)
    master = simulated_cylinder(model, "master", start, scenario, hand=model.hand,
                                reference=lambda t: (y, 0.0))
    slave = simulated_cylinder(model, "slave", start, scenario, environment=e)
    lm = linearize_kernel(master, y, sensor="load")
    ls = linearize_kernel(slave, y, contact=True, sensor="env")
    return (lm.A, lm.B, lm.position_row, lm.force_row), (ls.A, ls.B, ls.position_row, ls.force_row)


def _plant(model: Model, plant: str) -> Plant:
    """The plant named ``plant`` (what its linear model is made of does not depend on the rest of a scenario)."""
    return plant_for(model, Scenario("stiff", 0.0, plant=plant))


def _hosed(model: Model, hose_m) -> bool:
    from pneu_sim.model.rig import hosed

    return hosed(model.lines, hose_m)


def closed_loop(model: Model, environment: str, gains: str, architecture: str, delay_samples: int, *,
                plant: str = "paper", hose_m: float | None = None) -> np.ndarray:
    """Closed-loop matrix of the sampled-data teleoperator in contact with ``delay_samples`` of delay.

    With the paper's plant and no hose, each side is Eq. (5) with its load
    (4 states); otherwise the kernel's own equations linearized with the
    hoses, the leakage and the spool lag of ``plant`` (:func:`_rig_sides`).
    With the rig's one-period I/O delay (``valve_dynamics.io_delay_periods``)
    each valve receives the previous period's command (two more states).
    """
    from pneu_sim.analysis.linearize import discretize

    if delay_samples < 0:
        raise ValueError("delay_samples must be >= 0")
    if not law_class(architecture).exact:
        raise ScenarioError("--arch", f"{architecture} switches its damping by the energy it observes: no linear model "
                            "(the simulator sweep covers it)")
    Scenario(environment, 0.0, gains=gains, architecture=architecture)  # the scenario's checks, naming the flags
    g = linear_gains(model, architecture, gains)
    h, e = model.hand, model.environments[environment]
    if e.is_free:
        raise ScenarioError("--env", "the contact analysis needs soft or stiff")
    if _plant(model, plant).analytic and not _hosed(model, hose_m):
        side_m = _side(model, e.contact_position_m, (h.mass_kg, h.damping_Ns_per_m, h.stiffness_N_per_m), "hand")
        side_s = _side(model, e.contact_position_m, (e.mass_kg, e.damping_Ns_per_m, e.stiffness_N_per_m), "env")
    else:
        side_m, side_s = _rig_sides(model, environment, plant, hose_m)
    am, bm, ym_row, fh_row = side_m
    as_, bs, ys_row, fe_row = side_s
    period = model.period_ns / 1e9
    pm, gm = discretize(am, bm, period)
    ps, gs = discretize(as_, bs, period)
    nm, ns = am.shape[0], as_.shape[0]
    d = delay_samples
    io = 1 if _plant(model, plant).io_delay_periods == 1 else 0
    n0 = nm + ns
    n = n0 + 4 * d + 2 * io

    def on_master(row):
        r = np.zeros(n)
        r[0:nm] = row
        return r

    def on_slave(row):
        r = np.zeros(n)
        r[nm:n0] = row
        return r

    ym, fh, ys, fe = on_master(ym_row), on_master(fh_row), on_slave(ys_row), on_slave(fe_row)
    if d == 0:
        ym_d, fh_d, ys_d, fe_d = ym, fh, ys, fe
    else:  # the oldest of d buffered samples [y_m, f_h, y_s, f_e]
        base = n0 + 4 * (d - 1)
        ym_d, fh_d, ys_d, fe_d = (np.eye(n)[base + i] for i in range(4))
    u_m = -g.cm * ym - g.c4 * ys_d - g.c2 * fe_d + g.c6 * fh
    u_s = -g.cs * ys + g.c1 * ym_d + g.c3 * fh_d - g.c5 * fe
    m = np.zeros((n, n))
    m[0:nm, 0:nm] = pm
    m[nm:n0, nm:n0] = ps
    if io:  # the board's I/O delay: each valve gets the voltage computed a period before (the last two states)
        um_i, us_i = n - 2, n - 1
        m[0:nm, um_i] += gm
        m[nm:n0, us_i] += gs
        m[um_i, :] = u_m
        m[us_i, :] = u_s
    else:
        m[0:nm, :] += np.outer(gm, u_m)
        m[nm:n0, :] += np.outer(gs, u_s)
    if d > 0:
        m[n0:n0 + 4, :] = np.vstack([ym, fh, ys, fe])
        for k in range(1, d):
            m[n0 + 4 * k:n0 + 4 + 4 * k, n0 + 4 * (k - 1):n0 + 4 * k] = np.eye(4)
    return m


def dominant_mode(model: Model, environment: str, gains: str, architecture: str, delay_s: float, *,
                  plant: str = "paper", hose_m: float | None = None) -> dict:
    """Spectral radius, the dominant eigenvalue's frequency (Hz) and the predicted verdict."""
    d = int(round(delay_s * 1e9 / model.period_ns))
    m = closed_loop(model, environment, gains, architecture, d, plant=plant, hose_m=hose_m)
    ev = np.linalg.eigvals(m)
    lam = ev[np.argmax(np.abs(ev))]
    period = model.period_ns / 1e9
    return {"delay_s": delay_s, "delay_samples": d, "spectral_radius": float(abs(lam)),
            "mode_Hz": float(abs(np.angle(lam)) / (2 * math.pi * period)),
            "predicted": "stable" if abs(lam) < 1.0 else "unstable"}


def _impedances(model: Model, environment: str, gains: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polynomials (highest power first) of Z_h, Z_e (N/m) and Z_m / C_f (Eq. 8 inverted, N/m)."""
    from pneu_sim.analysis.linearize import linearize

    lin = linearize(model.cylinder, model.valve, 0.5 * model.cylinder.stroke_m, 0.0)
    cf = model.gain_sets[gains].force_gain_V_per_N
    z_m = np.array([1.0, 2.0 * lin.xi * lin.omega0_rad_s, lin.omega0_rad_s ** 2, 0.0]) / (lin.lam * cf)
    h, e = model.hand, model.environments[environment]
    z_h = np.array([h.mass_kg, h.damping_Ns_per_m, h.stiffness_N_per_m])
    z_e = np.array([e.mass_kg, e.damping_Ns_per_m, e.stiffness_N_per_m])
    return z_h, z_e, z_m


def loop_gain(model: Model, environment: str, gains: str, delay_s: float, w_rad_s: np.ndarray) -> np.ndarray:
    """``L_d(jw) = (Z_e e^{-2jwT_d} + Z_m/C_f) / Z_h`` (Eq. 16; Eq. 14 at ``delay_s = 0``), exact delay."""
    z_h, z_e, z_m = _impedances(model, environment, gains)
    s = 1j * np.asarray(w_rad_s, dtype=float)
    return (np.polyval(z_e, s) * np.exp(-2.0 * s * delay_s) + np.polyval(z_m, s)) / np.polyval(z_h, s)


def _crossover_rad_s(z_h: np.ndarray, z_e: np.ndarray, z_m: np.ndarray) -> float:
    """Highest frequency at which the delayed |Z_e| reaches the undelayed |Z_h + Z_m/C_f|, rad/s (0: never)."""
    w = np.logspace(-3, 9, 24_001)
    s = 1j * w
    above = np.abs(np.polyval(z_e, s)) >= np.abs(np.polyval(np.polyadd(z_h, z_m), s))
    return float(w[np.nonzero(above)[0][-1]]) if above.any() else 0.0


def continuous_rhp_roots(model: Model, environment: str, gains: str, delay_s: float, w_max: float = 1e9) -> int:
    """Right-half-plane roots of the paper's χ(s) = Z_h + Z_m/C_f + Z_e e^{-2sT_d} (Eq. 16), exact delay.

    Argument principle along the imaginary axis.  Below 4x the crossover
    frequency (where the delayed term can still turn χ round the origin) the
    grid is linear with a step of π/(16 T_d): the delay factor turns by at
    most 1/8 of a half turn per step; above it, logarithmic (the delayed term
    is below a quarter of the rest, so χ's phase stays within ±15° of the
    undelayed one's).  The phase is summed increment by increment, in chunks.
    """
    z_h, z_e, z_m = _impedances(model, environment, gains)
    undelayed = np.polyadd(z_h, z_m)
    w_lin = min(w_max, 4.0 * _crossover_rad_s(z_h, z_e, z_m)) if delay_s > 0 else 0.0
    step = math.pi / (16.0 * delay_s) if delay_s > 0 else math.inf

    def chi(w: np.ndarray) -> np.ndarray:
        s = 1j * w
        return np.polyval(undelayed, s) + np.polyval(z_e, s) * np.exp(-2.0 * s * delay_s)

    total = 0.0
    prev = chi(np.array([0.0]))
    log_grid = np.logspace(-4, math.log10(w_max), 400_000)  # resolves the polynomials' own phase
    edges: list[np.ndarray] = []
    if w_lin > 0:
        n = int(math.ceil(w_lin / step))
        for i0 in range(0, n, 1_000_000):
            lin = np.arange(max(1, i0), min(n, i0 + 1_000_000) + 1) * (w_lin / n)
            edges.append(np.union1d(lin, log_grid[(log_grid > (edges[-1][-1] if edges else 0.0))
                                                  & (log_grid < lin[-1])]))
    edges.append(log_grid[log_grid > (edges[-1][-1] if edges else 0.0)])
    for w in edges:
        c = chi(w)
        seq = np.concatenate([prev, c])
        total += float(np.sum(np.angle(seq[1:] / seq[:-1])))
        prev = c[-1:]
    total *= 2.0  # the negative half of the axis, by symmetry
    return int(round((3 * math.pi - total) / (2 * math.pi)))


def rhp_roots_in_band(model: Model, environment: str, gains: str, delay_s: float, f_max_Hz: float = 250.0,
                      sigma_max: float = 200.0) -> list[complex]:
    """Right-half-plane roots of χ(s) (Eq. 16) with ``0 <= Im s <= 2π f_max``, by Newton from a grid.

    An independent check of the counting: each returned ``s`` has
    ``|χ(s)| < 1e-9 |χ|`` scale.  Roots with Re s in (0, sigma_max] 1/s.
    """
    z_h, z_e, z_m = _impedances(model, environment, gains)
    a = np.polyadd(z_h, z_m)
    da, dz = np.polyder(a), np.polyder(z_e)
    w_top = 2 * math.pi * f_max_Hz
    spacing = math.pi / (2.0 * delay_s) / 4.0 if delay_s > 0 else w_top / 50
    im = np.arange(0.0, w_top + spacing, spacing)
    re = np.array([0.5, 5.0, 30.0, 100.0])
    s = (re[:, None] + 1j * im[None, :]).ravel()
    with np.errstate(all="ignore"):  # starts that run away overflow; they are dropped below
        for _ in range(60):
            e = np.exp(-2.0 * s * delay_s)
            f = np.polyval(a, s) + np.polyval(z_e, s) * e
            df = np.polyval(da, s) + (np.polyval(dz, s) - 2.0 * delay_s * np.polyval(z_e, s)) * e
            s = s - f / df
        e = np.exp(-2.0 * s * delay_s)
        res = np.abs(np.polyval(a, s) + np.polyval(z_e, s) * e)
        scale = np.abs(np.polyval(a, s)) + np.abs(np.polyval(z_e, s) * e)
    ok = np.isfinite(s) & (res < 1e-9 * scale) & (s.real > 1e-9) & (s.real <= sigma_max) \
        & (s.imag >= -1e-9) & (s.imag <= w_top)
    roots: list[complex] = []
    for r in sorted(s[ok], key=lambda z: z.imag):
        if all(abs(r - q) > 1e-6 * max(1.0, abs(r)) for q in roots):
            roots.append(complex(r))
    return roots


def _pade(order: int, tau_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of the [order/order] Padé approximant of ``e^{-s tau}``, highest power first."""
    c = [math.factorial(2 * order - k) * math.factorial(order)
         / (math.factorial(2 * order) * math.factorial(k) * math.factorial(order - k)) for k in range(order + 1)]
    num = np.array([c[k] * (-tau_s) ** k for k in range(order + 1)])[::-1]
    den = np.array([c[k] * tau_s ** k for k in range(order + 1)])[::-1]
    return num, den


def pade_rhp_roots(model: Model, environment: str, gains: str, delay_s: float, order: int = 6) -> int:
    """Cross-check of :func:`continuous_rhp_roots`: the same χ(s) with a Padé round-trip delay."""
    z_h, z_e, z_m = _impedances(model, environment, gains)
    if delay_s == 0.0:
        chi = np.polyadd(np.polyadd(z_h, z_m), z_e)
    else:
        num, den = _pade(order, 2.0 * delay_s)
        chi = np.polyadd(np.polymul(np.polyadd(z_h, z_m), den), np.polymul(z_e, num))
    return int(np.sum(np.roots(chi).real > 0.0))


def margins(model: Model, environment: str, gains: str, delay_s: float,
            w_rad_s: np.ndarray | None = None) -> dict:
    """Gain and phase margins of ``L_d`` (Eq. 16) about the critical point -1.

    ``gain_margin`` is ``1/|L|`` at the crossing of the negative real axis
    nearest to -1 (below 1: the curve passes outside -1 there); the phase
    margin is ``180 + arg L`` at the smallest phase distance over the
    frequencies where ``|L| = 1``.  None when the curve has no such crossing
    (``|L| > 1`` at every frequency for both of the paper's environments).
    """
    w = np.logspace(-2, 5, 200_000) if w_rad_s is None else np.asarray(w_rad_s)
    loop = loop_gain(model, environment, gains, delay_s, w)
    mag, ph = np.abs(loop), np.angle(loop)
    out: dict = {"delay_s": delay_s, "min_abs_L": float(mag.min()),
                 "gain_margin": None, "gain_margin_at_Hz": None,
                 "phase_margin_deg": None, "phase_margin_at_Hz": None}
    neg = np.nonzero((np.sign(loop.imag[1:]) != np.sign(loop.imag[:-1])) & (loop.real[1:] < 0))[0]
    if neg.size:
        i = neg[np.argmin(np.abs(np.log(mag[neg])))]
        out["gain_margin"] = float(1.0 / mag[i])
        out["gain_margin_at_Hz"] = float(w[i] / (2 * math.pi))
    cross = np.nonzero(np.sign(mag[1:] - 1.0) != np.sign(mag[:-1] - 1.0))[0]
    if cross.size:
        pm = 180.0 - np.degrees(np.abs(ph[cross]))
        i = int(np.argmin(pm))
        out["phase_margin_deg"] = float(pm[i])
        out["phase_margin_at_Hz"] = float(w[cross[i]] / (2 * math.pi))
    return out


def largest_stable_delay_continuous(model: Model, environment: str, gains: str, hi_s: float = 0.01,
                                    tol_s: float = 1e-8, pade_order: int | None = None) -> float | None:
    """Largest one-way delay with χ(s) (Eq. 16) stable, by bisection; None if unstable at 0.

    Exact delay (argument principle), or with ``pade_order`` the Padé
    cross-check.  Returns ``math.inf`` if χ is still stable at ``hi_s``.  The
    bisection finds the first boundary (it assumes no stability switch below it).
    """
    def count(delay: float) -> int:
        if pade_order is None:
            return continuous_rhp_roots(model, environment, gains, delay)
        return pade_rhp_roots(model, environment, gains, delay, pade_order)

    if count(0.0) > 0:
        return None
    if count(hi_s) == 0:
        return math.inf
    lo, hi = 0.0, hi_s
    while hi - lo > tol_s:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if count(mid) == 0 else (lo, mid)
    return lo


# --- the prediction checked on the simulator ----------------------------------------------------

# Persistent-contact runs (the press-hold motion of pneu_sim.config.scenario): start APPROACH_M before the
# obstacle, then press on it with PRESS_FORCE_N.
LAST_S = 1.0  # s: the end of a held-contact run over which the contact fraction is given


def contact_run(model: Model, environment: str, gains: str, delay_s: float, *, architecture: str = "4ch",
                duration_s: float | None = None, plant: str = "paper", hose_m: float | None = None,
                seed: int = 0, jitter_s: float = 0.0, loss: float = 0.0, reference=None):
    """Simulate the slave pressed on the obstacle: ``(RunData, Simulation)``.

    Master and slave start at rest ``APPROACH_M`` before ``y_c``; the operator's
    hand (Eq. 17) moves in ``RISE_S`` to where its spring in series with the
    environment's holds ``PRESS_FORCE_N``, and stays there, so the slave stays
    in contact while the loop settles or does not (:func:`press_points`).  Default length
    ``8 s + 12 T_d`` (six round trips after the impact).  ``plant``,
    ``hose_m`` (:mod:`pneu_sim.model.rig`), ``seed``, ``jitter_s`` and ``loss`` as in
    :class:`pneu_sim.config.scenario.Scenario`.  ``reference``: another intended motion of the hand
    (``t -> (m, m/s)``) instead of that press and hold.
    """
    from pneu_sim.drivers.sim_plant import simulated_cylinder
    from pneu_sim.studies.simulate import Simulation

    y0, _target, _compliance = press_points(model, environment)
    duration = 8.0 + 12.0 * delay_s if duration_s is None else duration_s
    scenario = Scenario(environment, delay_s, gains=gains, architecture=architecture, duration_s=duration,
                        plant=plant, hose_m=hose_m, seed=seed, jitter_s=jitter_s, loss=loss, motion="press-hold")
    if reference is None:  # the scenario's own press and hold, as a node graph runs it
        sim = Simulation(scenario, model)
    else:
        drivers = (simulated_cylinder(model, "master", y0, scenario, hand=model.hand, reference=reference),
                   simulated_cylinder(model, "slave", y0, scenario, environment=model.environments[environment]))
        sim = Simulation(scenario, model, drivers=drivers, rest_position_m=y0)
    return sim.run(), sim


def observe(model: Model, environment: str, gains: str, delay_s: float, *, architecture: str = "4ch",
            plant: str = "paper", hose_m: float | None = None) -> dict:
    """What the simulator does in persistent contact, by the one stability classifier.

    :func:`pneu_sim.analysis.metrics.observation` of the run's ``stability``:
    ``observed`` is ``unstable`` when the oscillation is sustained (present at
    the end of a phase and not decaying, of any size above its signal's floor:
    a growing linear mode ends in a limit cycle bounded by the valve's
    saturation) or the run diverged, else ``stable``; with the worst phase's
    dominant oscillation (``frequency_Hz``, ``amplitude``, ``unit``,
    ``signal``, ``growth_per_s``) to compare with the predicted mode, and the
    fraction of the last second in contact.
    """
    from pneu_sim.analysis import metrics as M

    run, _sim = contact_run(model, environment, gains, delay_s, architecture=architecture, plant=plant,
                            hose_m=hose_m)
    obs = M.observation(M.compute(run)["stability"])
    t = run.slave.stamp_ns / 1e9
    last = t >= t[-1] - LAST_S
    contact = float(np.mean(run.contact[last])) if run.contact.size else 0.0
    return {"delay_s": delay_s, **obs, "contact_fraction_last_s": contact}


def _first_unstable(verdicts: list[str]) -> int | None:
    return next((i for i, v in enumerate(verdicts) if v == "unstable"), None)


def predicted_and_observed(model: Model, environment: str, gains: str, architecture: str, delay_s: float,
                            plant: str = "paper", hose_m: float | None = None) -> dict:
    """One sweep point: :func:`dominant_mode` (the prediction) and :func:`observe` (the simulator).

    ``tdpa`` has no linear model (its damping switches with the energy it
    observes): its prediction is that of the ``4ch`` law it adds to, marked
    ``predicted_for: 4ch``.
    """
    law = linear_name(architecture)
    row = dominant_mode(model, environment, gains, law, delay_s, plant=plant, hose_m=hose_m)
    row["predicted_for"] = law
    row.update({k: v for k, v in observe(model, environment, gains, delay_s, architecture=architecture,
                                         plant=plant, hose_m=hose_m).items() if k != "delay_s"})
    return row


def _boundaries(rows: list[dict], grid: list[float]) -> dict:
    """First grid value predicted and observed unstable (None: none), their agreement within one step
    (both None included), and the grid values whose two verdicts differ."""
    ip = _first_unstable([r["predicted"] for r in rows])
    io = _first_unstable([r["observed"] for r in rows])
    agree = (ip is None and io is None) or (ip is not None and io is not None and abs(ip - io) <= 1)
    return {"predicted_index": ip, "predicted": None if ip is None else grid[ip],
            "observed": None if io is None else grid[io], "agree_within_one_step": bool(agree),
            "mismatches": [x for x, r in zip(grid, rows) if r["predicted"] != r["observed"]]}


def delay_sweep(model: Model, environment: str, gains: str, delays: list[float], *, architecture: str = "4ch",
                plant: str = "paper", hose_m: float | None = None, progress=None) -> dict:
    """Predicted (sampled-data model) and observed (simulator) verdict at each delay, and the boundaries.

    The boundary is the first delay of the sweep found unstable (None: stable
    over the whole sweep).  They agree when their indices differ by at most
    one sweep step (both None, or both at the first step, included);
    ``mismatches`` lists, besides, every delay whose two verdicts differ.
    The points one after another here; :func:`delay_sweep_result` assembles points computed elsewhere
    (the report's, as cells of :mod:`pneu_sim.studies.sweep` on Dask).
    """
    rows = []
    for i, d in enumerate(delays):
        rows.append(predicted_and_observed(model, environment, gains, architecture, d, plant, hose_m))
        if progress is not None:
            progress((i + 1) / len(delays))
    return delay_sweep_result(environment, gains, delays, rows, architecture=architecture, plant=plant, hose_m=hose_m)


def delay_sweep_result(environment: str, gains: str, delays: list[float], rows: list[dict], *,
                       architecture: str = "4ch", plant: str = "paper", hose_m: float | None = None) -> dict:
    """:func:`delay_sweep`'s result from its points (:func:`predicted_and_observed` at each of ``delays``)."""
    b = _boundaries(rows, list(delays))
    return {"environment": environment, "gains": gains, "architecture": architecture, "plant": plant,
            "hose_m": hose_m, "delays_s": list(delays), "rows": rows,
            "predicted_boundary_s": b["predicted"], "observed_boundary_s": b["observed"],
            "agree_within_one_step": b["agree_within_one_step"], "mismatches": b["mismatches"]}


def with_force_gain(model: Model, position_gain_V_per_m: float, force_gain_V_per_N: float) -> tuple[Model, str]:
    """``model`` with a gain set ``C_f=<value>`` of these two gains, and its name."""
    import dataclasses

    from pneu_sim.config.loader import GainSet

    name = f"C_f={force_gain_V_per_N:g}"
    gs = dict(model.gain_sets)
    gs[name] = GainSet(position_gain_V_per_m, force_gain_V_per_N)
    return dataclasses.replace(model, gain_sets=gs), name


def force_gain_sweep(model: Model, environment: str, delay_s: float, position_gain_V_per_m: float,
                     force_gains: list[float], *, architecture: str = "4ch") -> dict:
    """The critical C_f at a fixed delay: predicted by bisection of the spectral radius, observed on a grid.

    Returns the grid's verdicts, the predicted critical C_f (radius = 1,
    located to 1e-3 V/N between the grid points that bracket it), the first
    grid values predicted and observed unstable, and whether those two are at
    most one grid step apart.  :func:`force_gain_sweep_result` assembles points computed elsewhere.
    """
    rows = []
    for cf in force_gains:
        m, name = with_force_gain(model, position_gain_V_per_m, cf)
        rows.append(predicted_and_observed(m, environment, name, architecture, delay_s))
    return force_gain_sweep_result(model, environment, delay_s, position_gain_V_per_m, force_gains, rows,
                                   architecture=architecture)


def force_gain_sweep_result(model: Model, environment: str, delay_s: float, position_gain_V_per_m: float,
                            force_gains: list[float], rows: list[dict], *, architecture: str = "4ch") -> dict:
    """:func:`force_gain_sweep`'s result from its points (:func:`predicted_and_observed` at each C_f of
    ``force_gains``), the critical C_f bisected on the linear model here."""
    def radius(cf: float) -> float:
        m, name = with_force_gain(model, position_gain_V_per_m, cf)
        return dominant_mode(m, environment, name, linear_name(architecture), delay_s)["spectral_radius"]

    rows = [{"force_gain_V_per_N": cf, **r} for cf, r in zip(force_gains, rows)]
    b = _boundaries(rows, list(force_gains))
    ip = b["predicted_index"]
    critical = None
    if ip is not None and ip > 0:
        lo, hi = force_gains[ip - 1], force_gains[ip]
        while hi - lo > 1e-3:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if radius(mid) < 1.0 else (lo, mid)
        critical = 0.5 * (lo + hi)
    return {"environment": environment, "delay_s": delay_s, "position_gain_V_per_m": position_gain_V_per_m,
            "rows": rows, "predicted_critical_V_per_N": critical,
            "predicted_first_unstable_V_per_N": b["predicted"], "observed_first_unstable_V_per_N": b["observed"],
            "agree_within_one_step": b["agree_within_one_step"], "mismatches": b["mismatches"]}


def nyquist_curves(model: Model, environment: str, gains: str, delays: list[float],
                   w_rad_s: np.ndarray | None = None) -> list[tuple[str, np.ndarray]]:
    """(label, L_d(jw)) for each delay over the operator's band 0.1-20 Hz, for :func:`pneu_sim.analysis.plots.plot_nyquist`.

    Beyond it, with delay, the curve turns ``2 T_d f`` times per hertz round
    the origin at ``|L| > 1``; the right-half-plane root count sums that up.
    """
    w = 2 * math.pi * np.geomspace(0.1, 20.0, 20_000) if w_rad_s is None else w_rad_s
    return [(f"{environment}, {gains} gains, $T_d$ = {d:g} s" + (" (Eq. 14)" if d == 0 else " (Eq. 16)")
             + ", 0.1-20 Hz", loop_gain(model, environment, gains, d, w)) for d in delays]


def contact_stability(model: Model, environment: str, gains: str, delays: list[float], *,
                      architecture: str = "4ch", plant: str = "paper", hose_m: float | None = None,
                      sweep: bool = False, progress=None) -> dict:
    """Stability in contact at each of ``delays`` (s, increasing): what ``python -m pneu_sim.stability`` prints.

    ``progress(fraction)``, with ``sweep``: called after each simulated delay.

    Each row: the sampled-data model's spectral radius and dominant mode (:func:`dominant_mode`; with
    ``sweep`` also the simulator's verdict, :func:`delay_sweep`), the continuous Eq. (14)/(16)'s right-half-plane
    roots and margins at the row's delay.  Also the largest stable delay of the continuous model (exact delay
    and Padé order 6) and of the sweep (the last delay before the first predicted unstable one; None when the
    first is unstable).
    """
    if sweep:
        result = delay_sweep(model, environment, gains, delays, architecture=architecture, plant=plant,
                             hose_m=hose_m, progress=progress)
    else:
        law = linear_name(architecture)
        result = {"environment": environment, "gains": gains, "architecture": architecture, "plant": plant,
                  "hose_m": hose_m, "delays_s": delays,
                  "rows": [dominant_mode(model, environment, gains, law, d, plant=plant, hose_m=hose_m)
                           for d in delays]}
    for r in result["rows"]:
        r["continuous_rhp_roots"] = continuous_rhp_roots(model, environment, gains, r["delay_s"])
        r["margins"] = margins(model, environment, gains, r["delay_s"])
    result["largest_stable_delay_continuous_s"] = largest_stable_delay_continuous(model, environment, gains)
    result["largest_stable_delay_continuous_pade6_s"] = largest_stable_delay_continuous(
        model, environment, gains, pade_order=6)
    rows = result["rows"]
    first = _first_unstable([r["predicted"] for r in rows])
    first = len(rows) if first is None else first
    result["largest_stable_delay_sampled_s"] = rows[first - 1]["delay_s"] if first > 0 else None
    return result


def command(argv: list[str] | None) -> int:
    from pneu_sim.analysis.metrics import oscillation_text
    from pneu_sim.base.cli import check_writable, json_safe
    from pneu_sim.config.loader import load_model

    parser = argparse.ArgumentParser(prog="python -m pneu_sim.stability", description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="stiff", help="soft or stiff")
    parser.add_argument("--gains", default="sim")
    parser.add_argument("--arch", default="4ch")
    parser.add_argument("--delays", default="0,0.01,0.1", help="one-way delays, s, comma separated, increasing")
    parser.add_argument("--sweep", action="store_true",
                        help="also run each delay in the simulator (persistent contact) and compare")
    parser.add_argument("--nyquist", default=None, metavar="FILE.png", help="Nyquist plot of Eq. (14)/(16)")
    parser.add_argument("--plot", default=None, metavar="FILE.png", help="predicted vs observed (needs --sweep)")
    parser.add_argument("--plant", default="paper", help="paper or rig (friction, leakage, sensors of params/rig.yaml)")
    parser.add_argument("--hose", default=None, metavar="L_M", help="both hoses' length, m (default: lines.yaml's)")
    parser.add_argument("--params-dir", default=None)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.env not in ("soft", "stiff"):
        raise ScenarioError("--env", "choose soft or stiff (the analysis is of the contact)")
    delays = parse_delays(args.delays)
    if args.plot is not None and not args.sweep:
        raise ScenarioError("--plot", "needs --sweep (it draws what the simulator did)")
    for opt in ("nyquist", "plot"):
        if getattr(args, opt) is not None:
            check_writable(f"--{opt}", getattr(args, opt), ".png")
    hose = None
    if args.hose is not None:
        try:
            hose = float(args.hose)
        except ValueError:
            raise ScenarioError("--hose", f"not a number: {args.hose!r}") from None
    model = load_model(args.params_dir)
    scenario = Scenario(args.env, 0.0, gains=args.gains, architecture=args.arch, plant=args.plant, hose_m=hose)
    linear_gains(model, scenario.architecture, scenario.gains)

    def progress(fraction: float) -> None:  # on stderr, with --json too
        print(f"simulated {100 * fraction:5.1f} % of the sweep", file=sys.stderr, flush=True)

    result = contact_stability(model, args.env, args.gains, delays, architecture=args.arch, plant=args.plant,
                               hose_m=hose, sweep=args.sweep, progress=progress)
    unstable = result["largest_stable_delay_sampled_s"] != result["rows"][-1]["delay_s"]
    if args.nyquist is not None:
        from pneu_sim.analysis.plots import plot_nyquist

        plot_nyquist(nyquist_curves(model, args.env, args.gains, delays), args.nyquist)
    if args.plot is not None:
        from pneu_sim.analysis.plots import plot_stability

        plot_stability([result], [], args.plot)
    if args.json:
        print(json.dumps(json_safe(result), allow_nan=False))
        return 0
    print(f"contact with the {args.env} environment, gains {args.gains}, {args.arch}, plant {args.plant}"
          + ("" if hose is None else f", hoses {hose:g} m"))
    print(f"  sampled-data model ({1e9 / model.period_ns:g} Hz, linearized at contact"
          + (", the 4ch law without the passivity controller" if not law_class(args.arch).exact else "")
          + ("" if _plant(model, args.plant).analytic and not _hosed(model, hose) else
             "; the kernel's equations with hoses and leakage, friction left out") + "):")
    for r in result["rows"]:
        line = (f"    delay {r['delay_s']:g} s ({r['delay_samples']} periods): spectral radius "
                f"{r['spectral_radius']:.4f}, dominant mode {r['mode_Hz']:.1f} Hz -> {r['predicted']}")
        if args.sweep:
            line += (f"; simulator: {r['observed']} ({r['verdict']}: {oscillation_text(r)}, "
                     f"in contact {100 * r['contact_fraction_last_s']:.0f} % of the last second)")
        print(line)
    stable = result["largest_stable_delay_sampled_s"]
    print(f"    largest stable delay of the sweep: {'none (unstable at the first)' if stable is None else f'{stable:g} s'}"
          + ("" if unstable else " (stable at every delay given)"))
    if args.sweep:
        mism = ", ".join(f"{d:g} s" for d in result["mismatches"]) or "none"
        print(f"    boundary: predicted {result['predicted_boundary_s']}, observed {result['observed_boundary_s']}"
              f" -> {'agree' if result['agree_within_one_step'] else 'DISAGREE'} within one sweep step; "
              f"delays where the verdicts differ: {mism}")
    print("  continuous Eq. (14)/(16), Eq. (8) master, exact delay:")
    for r in result["rows"]:
        mg = r["margins"]
        gm = "none" if mg["gain_margin"] is None else f"{mg['gain_margin']:.3g} at {mg['gain_margin_at_Hz']:.3g} Hz"
        pm = ("none" if mg["phase_margin_deg"] is None
              else f"{mg['phase_margin_deg']:.1f} deg at {mg['phase_margin_at_Hz']:.3g} Hz")
        print(f"    delay {r['delay_s']:g} s: {r['continuous_rhp_roots']} right-half-plane roots; gain margin {gm}; "
              f"phase margin {pm}; min |L| {mg['min_abs_L']:.3g}")
    lc, lp = result["largest_stable_delay_continuous_s"], result["largest_stable_delay_continuous_pade6_s"]
    fmt = lambda x: "none" if x is None else (">= 10 ms" if math.isinf(x) else f"{x * 1e6:.3g} us")  # noqa: E731
    print(f"    largest stable delay: {fmt(lc)} (Padé order 6 cross-check: {fmt(lp)})")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
