"""Stability of the delayed loop in contact: the sampled-data linear model, and Eq. (14)/(16).

Sampled-data model (the prediction to compare with the simulator): master
(with the hand's mass, spring and damper) and slave (merged with the
environment's body, i.e. in permanent contact), each linearized at the contact
position (Eq. 5) and discretized exactly with the zero-order hold of the
500 Hz controller; force sensors as the same linear functions of the state
as in :mod:`pneu_sim.kernel`; the 4-channel law with its remote terms taken
``d = round(T_d / period)`` samples late (``z^-d``, exact for delays that are
multiples of the period).  The loop is stable iff the spectral radius of its
closed-loop matrix is below 1; the dominant eigenvalue's angle gives the
frequency of the mode that grows.  Valve saturation is not in the linear model:
a growing mode in it shows in the simulator as a bounded limit cycle.

Continuous model (the paper's Eq. 14 and 16, for reference): the quasi-polynomial
``χ(s) = Z_h + Z_e e^{-2 s T_d} + Z_m / C_f`` with ``Z_m = s (s² + 2ξω₀ s + ω₀²)/Λ``
(Eq. 8) and the exact delay, right-half-plane roots counted by the argument
principle.  It is stable without delay, and has right-half-plane roots for any
delay: the delayed inertia term ``M_e s²`` outweighs the undelayed
``s³ / (Λ C_f)`` up to about ``M_e Λ C_f`` rad/s (1e6 rad/s stiff), frequencies
a 500 Hz loop does not have, so it is no prediction for the sampled system.

``python -m pneu_sim.stability [--env stiff] [--gains sim] [--delays 0,0.01,0.1] [--json]``
"""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from .cli import run_command
from .errors import ScenarioError


def _side(model, y_m: float, load: tuple[float, float, float], sensor: str):
    """Continuous (A, B) of one side with its load, and the rows giving its position and force sensor."""
    from .linearize import linearize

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


def closed_loop(model, environment: str, gains: str, architecture: str, delay_samples: int) -> np.ndarray:
    """Closed-loop matrix of the sampled-data teleoperator in contact with ``delay_samples`` of delay."""
    from .linearize import discretize
    from .scenario import Scenario

    if delay_samples < 0:
        raise ValueError("delay_samples must be >= 0")
    g = model.controller(Scenario(environment, 0.0, gains=gains, architecture=architecture))
    h, e = model.hand, model.environments[environment]
    if e.is_free:
        raise ScenarioError("--env", "the contact analysis needs soft or stiff")
    am, bm, ym_row, fh_row = _side(model, e.contact_position_m, (h.mass_kg, h.damping_Ns_per_m, h.stiffness_N_per_m), "hand")
    as_, bs, ys_row, fe_row = _side(model, e.contact_position_m, (e.mass_kg, e.damping_Ns_per_m, e.stiffness_N_per_m), "env")
    period = model.period_ns / 1e9
    pm, gm = discretize(am, bm, period)
    ps, gs = discretize(as_, bs, period)
    d = delay_samples
    n = 8 + 4 * d

    def on_master(row):
        r = np.zeros(n)
        r[0:4] = row
        return r

    def on_slave(row):
        r = np.zeros(n)
        r[4:8] = row
        return r

    ym, fh, ys, fe = on_master(ym_row), on_master(fh_row), on_slave(ys_row), on_slave(fe_row)
    if d == 0:
        ym_d, fh_d, ys_d, fe_d = ym, fh, ys, fe
    else:  # the oldest of d buffered samples [y_m, f_h, y_s, f_e]
        base = 8 + 4 * (d - 1)
        ym_d, fh_d, ys_d, fe_d = (np.eye(n)[base + i] for i in range(4))
    u_m = -g.cm * ym - g.c4 * ys_d - g.c2 * fe_d + g.c6 * fh
    u_s = -g.cs * ys + g.c1 * ym_d + g.c3 * fh_d - g.c5 * fe
    m = np.zeros((n, n))
    m[0:4, 0:4] = pm
    m[0:4, :] += np.outer(gm, u_m)
    m[4:8, 4:8] = ps
    m[4:8, :] += np.outer(gs, u_s)
    if d > 0:
        m[8:12, :] = np.vstack([ym, fh, ys, fe])
        for k in range(1, d):
            m[8 + 4 * k:12 + 4 * k, 8 + 4 * (k - 1):12 + 4 * (k - 1)] = np.eye(4)
    return m


def dominant_mode(model, environment: str, gains: str, architecture: str, delay_s: float) -> dict:
    """Spectral radius, the dominant eigenvalue's frequency (Hz) and the predicted verdict."""
    d = int(round(delay_s * 1e9 / model.period_ns))
    ev = np.linalg.eigvals(closed_loop(model, environment, gains, architecture, d))
    lam = ev[np.argmax(np.abs(ev))]
    period = model.period_ns / 1e9
    return {"delay_s": delay_s, "delay_samples": d, "spectral_radius": float(abs(lam)),
            "mode_Hz": float(abs(np.angle(lam)) / (2 * math.pi * period)),
            "predicted": "stable" if abs(lam) < 1.0 else "unstable"}


def continuous_rhp_roots(model, environment: str, gains: str, delay_s: float,
                         w_max: float = 1e7, n: int = 400_000) -> int:
    """Right-half-plane roots of the paper's χ(s) (Eq. 16 with the exact delay)."""
    from .linearize import linearize

    lin = linearize(model.cylinder, model.valve, 0.5 * model.cylinder.stroke_m, 0.0)
    cf = model.gain_sets[gains].force_gain_V_per_N
    z_m = np.array([1.0, 2.0 * lin.xi * lin.omega0_rad_s, lin.omega0_rad_s ** 2, 0.0]) / (lin.lam * cf)
    h, e = model.hand, model.environments[environment]
    z_h = np.array([h.mass_kg, h.damping_Ns_per_m, h.stiffness_N_per_m])
    z_e = np.array([e.mass_kg, e.damping_Ns_per_m, e.stiffness_N_per_m])
    w = np.concatenate([[0.0], np.logspace(-4, math.log10(w_max), n)])
    s = 1j * w
    chi = np.polyval(np.polyadd(z_h, z_m), s) + np.polyval(z_e, s) * np.exp(-2.0 * s * delay_s)
    phase = np.unwrap(np.angle(chi))
    total = 2.0 * (phase[-1] - phase[0])
    return int(round((3 * math.pi - total) / (2 * math.pi)))


def command(argv: list[str] | None) -> int:
    from .scenario import Scenario, load_model

    parser = argparse.ArgumentParser(prog="python -m pneu_sim.stability", description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="stiff", help="soft or stiff")
    parser.add_argument("--gains", default="sim")
    parser.add_argument("--arch", default="4ch")
    parser.add_argument("--delays", default="0,0.01,0.1", help="one-way delays, s, comma separated")
    parser.add_argument("--params-dir", default=None)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.env not in ("soft", "stiff"):
        raise ScenarioError("--env", "choose soft or stiff (the analysis is of the contact)")
    try:
        delays = [float(x) for x in args.delays.split(",")]
    except ValueError:
        raise ScenarioError("--delays", f"not a list of numbers: {args.delays!r}") from None
    if not all(0.0 <= d <= 2.0 for d in delays):
        raise ScenarioError("--delays", "each delay must be in [0, 2] s")
    model = load_model(args.params_dir)
    model.controller(Scenario(args.env, 0.0, gains=args.gains, architecture=args.arch))
    rows = [dominant_mode(model, args.env, args.gains, args.arch, d) for d in delays]
    for r in rows:
        r["continuous_rhp_roots"] = continuous_rhp_roots(model, args.env, args.gains, r["delay_s"])
    if args.json:
        print(json.dumps({"environment": args.env, "gains": args.gains, "architecture": args.arch, "rows": rows}))
        return 0
    print(f"contact with the {args.env} environment, gains {args.gains}, {args.arch}, "
          f"{1e9 / model.period_ns:g} Hz sampled-data model:")
    for r in rows:
        print(f"  delay {r['delay_s']:g} s ({r['delay_samples']} periods): spectral radius "
              f"{r['spectral_radius']:.4f}, dominant mode {r['mode_Hz']:.1f} Hz -> {r['predicted']}; "
              f"continuous Eq. (16): {r['continuous_rhp_roots']} right-half-plane roots")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))


if __name__ == "__main__":
    main()
