"""Tight reference solution of the bare cylinder for the integrator-accuracy check.

Used by ``test_sim_kernel.py`` and ``bench/bench_simulate.py``: the Section
I-D validation input ``u = U cos(t)`` (1 rad/s), held over each 2 ms control
period as the controller's DAC does, integrated period by period with
ODEPACK's LSODA (``scipy.integrate.ode``, rtol 1e-10, analytic Jacobian), and
compared with :func:`pneu_sim.analysis.linearize.simulate_nonlinear` (the RK4 kernel
the simulator uses, 4 substeps per period).

LSODA replaced ``solve_ivp``'s Radau (same tolerances) as the reference
because ``solve_ivp`` costs its set-up in each of the 5000 periods: 47 s
against 17 s here.  The two references agree to 1e-12 m over the 10 s, and
the kernel is 1.1e-11 m from either.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import ode

from pneu_sim.analysis.linearize import amplitude_for, linearize, simulate_nonlinear
from pneu_sim.config.loader import load_model


def reference_positions(duration_s: float = 10.0, omega: float = 1.0) -> tuple[np.ndarray, np.ndarray, float]:
    """Positions at the period ends from the LSODA reference and from the kernel, and the period."""
    model = load_model()
    cyl, valve = model.cylinder, model.valve
    y0 = 0.5 * cyl.stroke_m
    lin = linearize(cyl, valve, y0, 0.0)
    amp = amplitude_for(lin, omega, 0.4 * cyl.stroke_m)
    period = model.period_ns / 1e9
    n = int(round(duration_s / period))
    u = amp * np.cos(omega * np.arange(n) * period)
    s, k, krt, m, b = cyl.piston_area_m2, cyl.polytropic_index, cyl.krT, cyl.mass_kg, cyl.viscous_friction_Ns_per_m

    def rhs(_t, x, ui):
        p_p, p_n, v, y = x
        v_p, v_n = cyl.volumes(y)
        return [(krt * valve(ui, p_p) - k * s * p_p * v) / v_p,
                (krt * valve(-ui, p_n) + k * s * p_n * v) / v_n,
                (s * (p_p - p_n) - b * v) / m, v]

    def jac(_t, x, ui):
        p_p, p_n, v, y = x
        v_p, v_n = cyl.volumes(y)
        _, dqp = valve.derivatives(ui, p_p)
        _, dqn = valve.derivatives(-ui, p_n)
        fp = krt * valve(ui, p_p) - k * s * p_p * v
        fn = krt * valve(-ui, p_n) + k * s * p_n * v
        return [[(krt * dqp - k * s * v) / v_p, 0.0, -k * s * p_p / v_p, -fp * s / v_p ** 2],
                [0.0, (krt * dqn + k * s * v) / v_n, k * s * p_n / v_n, fn * s / v_n ** 2],
                [s / m, -s / m, -b / m, 0.0],
                [0.0, 0.0, 1.0, 0.0]]

    x = lin.point.state.astype(float)
    ref = np.empty(n + 1)
    ref[0] = x[3]
    solver = ode(rhs, jac).set_integrator("lsoda", rtol=1e-10, atol=[1e-5, 1e-5, 1e-12, 1e-13], nsteps=100_000)
    for i in range(n):
        solver.set_initial_value(x, 0.0).set_f_params(float(u[i])).set_jac_params(float(u[i]))
        x = solver.integrate(period)
        if not solver.successful():
            raise RuntimeError(f"LSODA failed in period {i} (status {solver.get_return_code()})")
        ref[i + 1] = x[3]
    ours = simulate_nonlinear(cyl, valve, lin.point.state, u, period, model.substeps)
    return ref, ours, period


def integrator_error_m(duration_s: float = 10.0) -> float:
    """Maximum |y_kernel - y_reference| over the run, m."""
    ref, ours, _ = reference_positions(duration_s)
    return float(np.max(np.abs(ref - ours)))
