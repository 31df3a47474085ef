"""Tangent linearized model, Eq. (5)-(8), and its validation (paper Section I-D).

Around a set point ``(y^e, u^e)`` the chambers rest at the valve's balance
pressures ``P_p^e = P_bal(u^e)``, ``P_n^e = P_bal(-u^e)`` (zero flow), the
piston at rest, held by the external force ``S (P_p^e - P_n^e)``
(:func:`pneu_sim.model.equilibrium.set_point`, with the blocked-actuator force gain
``K_F`` that the parameter loader needs too).  With
``x = [dP_p, dP_n, dv, dy]`` (Pa, Pa, m/s, m)::

    A = [[-1/tau_P, 0,        -k P_p S / V_p, 0],
         [0,        -1/tau_N,  k P_n S / V_n, 0],
         [S/M,      -S/M,     -b/M,           0],
         [0,         0,        1,             0]]
    B = [krT G_p / V_p, -krT G_n / V_n, 0, 0]^T

with ``C_P = -dq/dP`` (> 0) and ``G = dq/du`` (> 0) of each stage at its
own input (``u_p = u``, ``u_n = -u``: the minus sign of the second row of B
is the chain rule), ``tau = V / (k r T C_P)``.  The paper's printed Eq. (5)
has typos (the velocity row must read ``-b/M``, the position row
``[0 0 1 0]``, the state is y); the signs of its Eq. (6)-(7) are made
consistent here by taking every ``C_P`` and ``G`` positive.  A test checks
A and B against a numerical Jacobian of :func:`pneu_sim.model.plant.cylinder_rhs`.

Eq. (8): the pressure-sum mode of this 4-state model is (nearly, exactly at
a symmetric set point) cancelled by a zero of Y/U; dropping that pole-zero
pair with its DC gain gives the third-order ``Λ / (s (s² + 2ξω₀ s + ω₀²))``.

``python -m pneu_sim.linearize [--y M] [--u V]`` prints A, B, Λ, ξ, ω₀ and
the Section I-D validation: a sine voltage at 1 rad/s and 10 rad/s through
the nonlinear model and through the linear one, relative error printed.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass

import numpy as np

from pneu_sim.base.cli import run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.loader import load_model
from pneu_sim.drivers.sim_plant import SimulatedCylinder, pack_cylinder
from pneu_sim.model import kernel
from pneu_sim.model.equilibrium import SetPoint, set_point, static_force_gain
from pneu_sim.model.lines import LINE_PACK_SIZE, flow_states
from pneu_sim.model.plant import CylinderParams, cylinder_rhs
from pneu_sim.model.valve import ValvePolynomial


@dataclass(frozen=True)
class LinearModel:
    """Eq. (5)-(8) at one set point.

    Attributes
    ----------
    point : SetPoint
    A : ndarray (4, 4)
    B : ndarray (4,)
    tau_p_s, tau_n_s : float
        Eq. (6) time constants, s.
    lam : float
        Λ of Eq. (8), m/(V s³).
    xi : float
        ξ of Eq. (8).
    omega0_rad_s : float
        ω₀ of Eq. (8), rad/s.
    static_force_gain_N_per_V : float
        Force per volt of the blocked actuator, ``S (G_p/C_p + G_n/C_n)``, N/V.
    """

    point: SetPoint
    A: np.ndarray
    B: np.ndarray
    tau_p_s: float
    tau_n_s: float
    lam: float
    xi: float
    omega0_rad_s: float
    static_force_gain_N_per_V: float

    def transfer(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact Y/U of the 4-state model as (num, den) polynomial coefficients."""
        from scipy import signal

        num, den = signal.ss2tf(self.A, self.B.reshape(4, 1), np.array([[0.0, 0.0, 0.0, 1.0]]),
                                np.zeros((1, 1)))
        return np.trim_zeros(num[0], "f"), den

    def third_order(self) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (8) as (num, den)."""
        w = self.omega0_rad_s
        return np.array([self.lam]), np.array([1.0, 2.0 * self.xi * w, w * w, 0.0])


def jacobian(cyl: CylinderParams, valve: ValvePolynomial, point: SetPoint) -> tuple[np.ndarray, np.ndarray]:
    """Analytic A and B of Eq. (5) at ``point``."""
    s, k, krt, m = cyl.piston_area_m2, cyl.polytropic_index, cyl.krT, cyl.mass_kg
    v_p, v_n = cyl.volumes(point.position_m)
    g_p, dq_p = valve.derivatives(point.input_V, point.pressure_p_Pa)
    g_n, dq_n = valve.derivatives(-point.input_V, point.pressure_n_Pa)
    a = np.array([
        [krt * dq_p / v_p, 0.0, -k * point.pressure_p_Pa * s / v_p, 0.0],
        [0.0, krt * dq_n / v_n, k * point.pressure_n_Pa * s / v_n, 0.0],
        [s / m, -s / m, -cyl.viscous_friction_Ns_per_m / m, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ])
    b = np.array([krt * g_p / v_p, -krt * g_n / v_n, 0.0, 0.0])
    return a, b


def numerical_jacobian(cyl: CylinderParams, valve: ValvePolynomial, point: SetPoint,
                       rel_step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference Jacobian of :func:`cylinder_rhs` at ``point``."""
    x0 = point.state
    f_ext = point.external_force_N
    flow = lambda u, p: float(valve(u, p))  # noqa: E731
    f = lambda x, u: cylinder_rhs(0.0, x, u, f_ext, cyl, flow)  # noqa: E731
    scales = np.array([cyl.supply_pressure_Pa, cyl.supply_pressure_Pa, 1.0, cyl.stroke_m])
    a = np.zeros((4, 4))
    for j in range(4):
        h = rel_step * scales[j]
        dx = np.zeros(4)
        dx[j] = h
        a[:, j] = (f(x0 + dx, point.input_V) - f(x0 - dx, point.input_V)) / (2 * h)
    h = rel_step * valve.rated_input_V
    b = (f(x0, point.input_V + h) - f(x0, point.input_V - h)) / (2 * h)
    return a, b


def linearize(cyl: CylinderParams, valve: ValvePolynomial, y_m: float, u_V: float = 0.0) -> LinearModel:
    """Eq. (5)-(8) at ``(y_m, u_V)``."""
    point = set_point(cyl, valve, y_m, u_V)
    a, b = jacobian(cyl, valve, point)
    v_p, v_n = cyl.volumes(y_m)
    g_p, dq_p = valve.derivatives(u_V, point.pressure_p_Pa)
    g_n, dq_n = valve.derivatives(-u_V, point.pressure_n_Pa)
    c_p, c_n = -dq_p, -dq_n
    tau_p = v_p / (cyl.krT * c_p)
    tau_n = v_n / (cyl.krT * c_n)
    lam, xi, w0 = _reduce(a, b)
    kf = static_force_gain(cyl, valve, y_m, u_V)
    return LinearModel(point, a, b, tau_p, tau_n, lam, xi, w0, kf)


def _reduce(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    """Λ, ξ, ω₀ of Eq. (8): drop the real pole of A nearest to a zero of Y/U.

    The dropped factor ``(s - z)/(s - p)`` is replaced by its DC gain ``z/p``;
    when the zero has cancelled exactly (numerator of degree 0) the dropped
    pole's factor ``-p/(s - p)`` is replaced by 1.
    """
    from scipy import signal

    num, den = signal.ss2tf(a, b.reshape(4, 1), np.array([[0.0, 0.0, 0.0, 1.0]]), np.zeros((1, 1)))
    num = num[0]
    tol = 1e-10 * np.max(np.abs(num))
    num = num[np.argmax(np.abs(num) > tol):]
    poles = np.roots(den)
    order = np.argsort(np.abs(poles))
    poles = poles[order[1:]]  # drop the integrator (pole at 0)
    gain = num[0] / den[0]
    real_idx = [i for i, p in enumerate(poles) if abs(p.imag) <= 1e-9 * max(1.0, abs(p))]
    zeros = np.roots(num)
    if zeros.size == 0:
        drop = min(real_idx, key=lambda i: abs(poles[i].real))
        gain = gain / (-poles[drop].real)
    else:
        z = zeros[0].real
        drop = min(real_idx, key=lambda i: abs(poles[i].real - z))
        gain = gain * (-z) / (-poles[drop].real)
    p1, p2 = (poles[i] for i in range(3) if i != drop)
    w0 = math.sqrt(abs((p1 * p2).real))
    xi = float(-(p1 + p2).real / (2 * w0))
    return float(gain), xi, w0


@dataclass(frozen=True)
class KernelLinearization:
    """The simulator's own equations (:func:`pneu_sim.model.kernel.rhs`) linearized at rest, hoses and leakage included.

    State ``x = [P_p, P_n, v, y, hose P..., hose N...]`` (deviations; Pa, Pa,
    m/s, m, then each hose's node pressures (Pa) and link flows (kg/s)).

    Attributes
    ----------
    A : ndarray (n, n)
    B : ndarray (n,)
        Per volt of valve input.
    position_row, force_row : ndarray (n,)
        Position (m) and force-sensor reading (N) as linear functions of the state.
    equilibrium : ndarray (n,)
        The state linearized about (leakage shifts the pressures off the valve's balance).
    """

    A: np.ndarray
    B: np.ndarray
    position_row: np.ndarray
    force_row: np.ndarray
    equilibrium: np.ndarray


def linearize_kernel(cyl: SimulatedCylinder, y_m: float, *, contact: bool = False,
                     sensor: str = "env") -> KernelLinearization:
    """Numerical Jacobian of the kernel of ``cyl`` at rest at ``y_m``, valve at null.

    ``cyl`` is a :class:`pneu_sim.drivers.sim_plant.SimulatedCylinder` with whatever
    hoses, leakage and spool lag it has (the lag linear, with its opening time constant: the slower
    of the two, :mod:`pneu_sim.model.spool`; the opening ``s`` is the last state); its friction is left out (Coulomb friction and
    stiction are not differentiable at rest: a linearization about rest
    cannot say whether the rod holds or slides; a viscous part would stay in,
    ``sigma_2`` is 0 in ``rig.yaml``).  ``contact``: the environment body
    merged with the piston (permanent contact at ``y_m``, its spring at
    rest there).  The equilibrium (pressures and hose states with ``v = 0``)
    is found by Newton's method on the kernel's own derivatives, starting from
    the valve's balance pressure.  ``sensor``: ``env`` reads the force on the
    environment (``f_e``), ``load`` the load's force on the rod (``f_h``).
    Central differences with steps of 1e-3 Pa, 1e-9 m/s, 1e-9 m and 1e-12 kg/s.
    """
    rig = cyl._rig.copy()
    rig[kernel.R_FRICTION] = 0.0
    env = cyl._env.copy()
    if contact:
        env[4] = y_m  # the environment's spring at rest at the contact position
    x0 = cyl.state
    x0[kernel.V] = 0.0
    x0[kernel.Y] = y_m
    x0[kernel.YE] = y_m
    x0[kernel.VE] = 0.0
    x0[kernel.CONTACT] = 1.0 if contact else 0.0
    n_full = x0.size
    n_lines = kernel.friction_offset(cyl._rig)  # LuGre's bristle states (after the hoses') are left out with it
    keep = [kernel.PP, kernel.PN, kernel.V, kernel.Y] + list(range(kernel.STATE_SIZE, n_lines))
    pressures = [kernel.PP, kernel.PN] + list(range(kernel.STATE_SIZE, n_lines))
    out = np.zeros(n_full)

    def deriv(x: np.ndarray, u: float) -> np.ndarray:
        kernel.rhs(x, u, y_m, 0.0, cyl._cyl, cyl._poly, cyl._load, env, rig, out)
        return out.copy()

    steps = np.full(n_full, 1e-3)
    steps[kernel.V] = 1e-9
    steps[kernel.Y] = 1e-9
    base = kernel.STATE_SIZE
    flows = np.concatenate([flow_states(cyl._rig[kernel.R_LINE_P:kernel.R_LINE_P + LINE_PACK_SIZE]),
                            flow_states(cyl._rig[kernel.R_LINE_N:kernel.R_LINE_N + LINE_PACK_SIZE])])
    steps[base:n_lines][flows] = 1e-12
    for _ in range(20):  # Newton on the pressures and hose states, v = 0, y fixed
        f = deriv(x0, 0.0)[pressures]
        jac = np.empty((len(pressures), len(pressures)))
        for j, idx in enumerate(pressures):
            e = np.zeros(n_full)
            e[idx] = steps[idx]
            jac[:, j] = (deriv(x0 + e, 0.0)[pressures] - deriv(x0 - e, 0.0)[pressures]) / (2 * steps[idx])
        dx = np.linalg.solve(jac, -f)
        x0[pressures] += dx
        if np.max(np.abs(dx[:2])) < 1e-6:
            break
    a = np.empty((len(keep), len(keep)))
    pos = np.zeros(len(keep))
    force = np.zeros(len(keep))

    def sensed(x: np.ndarray) -> float:
        f_load, f_env = kernel.sensed_force(x, y_m, 0.0, cyl._cyl, cyl._load, env, rig)
        return f_env if sensor == "env" else f_load

    for j, idx in enumerate(keep):
        e = np.zeros(n_full)
        e[idx] = steps[idx]
        if contact and idx in (kernel.V, kernel.Y):  # the merged body: y_e, v_e move with y, v
            e[idx + 2] = steps[idx]
        a[:, j] = (deriv(x0 + e, 0.0)[keep] - deriv(x0 - e, 0.0)[keep]) / (2 * steps[idx])
        force[j] = (sensed(x0 + e) - sensed(x0 - e)) / (2 * steps[idx])
    pos[3] = 1.0
    du = 1e-6
    b = (deriv(x0, du)[keep] - deriv(x0, -du)[keep]) / (2 * du)
    if kernel.has_spool(cyl._rig):  # the valve's opening s lags the command: ds/dt = (u - s) / tau_open
        tau = float(cyl._rig[kernel.R_SPOOL + 1])
        n = len(keep)
        a_s = np.zeros((n + 1, n + 1))
        a_s[:n, :n] = a
        a_s[:n, n] = b
        a_s[n, n] = -1.0 / tau
        b_s = np.zeros(n + 1)
        b_s[n] = 1.0 / tau
        return KernelLinearization(a_s, b_s, np.append(pos, 0.0), np.append(force, 0.0),
                                   np.append(x0[keep], 0.0))
    return KernelLinearization(a, b, pos, force, x0[keep].copy())


def discretize(a: np.ndarray, b: np.ndarray, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization ``(Phi, Gamma)``."""
    from scipy import linalg

    n = a.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n] = a
    block[:n, n] = b
    e = linalg.expm(block * period_s)
    return e[:n, :n], e[:n, n]


@dataclass(frozen=True)
class Validation:
    """Nonlinear vs linear response to ``u = U cos(ω t)`` (Section I-D).

    ``max_relative_error`` and ``rms_relative_error`` compare the error with
    the displacement from the set point (the stricter figures);
    ``paper_relative_error`` is the paper's ``|x_NL - x_L| / |x_NL|`` with
    absolute positions, as 2-norms over the run.
    """

    omega_rad_s: float
    amplitude_V: float
    duration_s: float
    displacement_amplitude_m: float
    max_relative_error: float
    rms_relative_error: float
    paper_relative_error: float
    time_s: np.ndarray
    y_nonlinear_m: np.ndarray
    y_linear_m: np.ndarray


def simulate_nonlinear(cyl: CylinderParams, valve: ValvePolynomial, x0: np.ndarray, u: np.ndarray,
                       period_s: float, substeps: int, f_ext_N: float = 0.0) -> np.ndarray:
    """Positions (m) at each period boundary for ZOH inputs ``u`` (bare cylinder, no load).

    A constant external force is applied as a spring-free reference load
    ``B_L`` of zero with a constant offset, i.e. through ``K_L = 0``; it is
    represented by shifting the valve-balanced equilibrium (see caller).
    """
    if f_ext_N != 0.0:
        raise NotImplementedError("validation uses symmetric set points (f_ext = 0)")
    x = kernel.new_state(float(x0[0]), float(x0[1]), float(x0[3]), 2.0 * cyl.stroke_m)
    x[2] = float(x0[2])
    work = kernel.new_work()
    cylp = pack_cylinder(cyl)
    poly = valve.packed()
    load = np.zeros(3)
    env = np.zeros(5)
    ref = np.zeros(4)
    out = np.empty(u.size + 1)
    out[0] = x[3]
    for i, ui in enumerate(u):
        kernel.advance(x, float(ui), period_s, substeps, ref, cylp, poly, load, env, work)
        out[i + 1] = x[3]
    return out


def validate(cyl: CylinderParams, valve: ValvePolynomial, *, y_m: float, omega_rad_s: float,
             amplitude_V: float, duration_s: float = 10.0, period_s: float = 0.002,
             substeps: int = 4) -> Validation:
    """Section I-D: ``u = U cos(ω t)`` (ZOH at ``period_s``) through both models."""
    lin = linearize(cyl, valve, y_m, 0.0)
    n = int(round(duration_s / period_s))
    t = np.arange(n + 1) * period_s
    u = amplitude_V * np.cos(omega_rad_s * t[:-1])
    y_nl = simulate_nonlinear(cyl, valve, lin.point.state, u, period_s, substeps)
    phi, gam = discretize(lin.A, lin.B, period_s)
    dx = np.zeros(4)
    y_l = np.empty(n + 1)
    y_l[0] = y_m
    for i in range(n):
        dx = phi @ dx + gam * u[i]
        y_l[i + 1] = y_m + dx[3]
    disp = y_nl - y_m
    err = y_nl - y_l
    return Validation(omega_rad_s, amplitude_V, duration_s, float(np.max(np.abs(disp))),
                      float(np.max(np.abs(err)) / np.max(np.abs(disp))),
                      float(np.sqrt(np.mean(err ** 2)) / np.sqrt(np.mean(disp ** 2))),
                      float(np.linalg.norm(err) / np.linalg.norm(y_nl)), t, y_nl, y_l)


def amplitude_for(lin: LinearModel, omega_rad_s: float, displacement_m: float) -> float:
    """Input amplitude (V) giving a linear displacement amplitude ``displacement_m`` at ω."""
    num, den = lin.transfer()
    s = 1j * omega_rad_s
    gain = abs(np.polyval(num, s) / np.polyval(den, s))
    return float(displacement_m / gain)


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.linearize",
                                     description="Tangent linearized model (Eq. 5-8) and its validation.")
    parser.add_argument("--y", type=float, default=None, help="set-point position, m (default mid-stroke)")
    parser.add_argument("--u", type=float, default=0.0, help="set-point input, V")
    parser.add_argument("--stroke-fraction", type=float, default=0.8,
                        help="1 rad/s validation amplitude as a fraction of the distance from the set "
                             "point to the nearer end stop (default 0.8: 40 mm at mid-stroke)")
    parser.add_argument("--params-dir", default=None)
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = parser.parse_args(argv)
    model = load_model(args.params_dir)
    cyl, valve = model.cylinder, model.valve
    y = args.y if args.y is not None else 0.5 * cyl.stroke_m
    if not (math.isfinite(y) and 0.0 < y < cyl.stroke_m):
        raise ScenarioError("--y", f"must lie in (0, {cyl.stroke_m}) m")
    if not (math.isfinite(args.u) and abs(args.u) <= valve.rated_input_V):
        raise ScenarioError("--u", f"must lie within +-{valve.rated_input_V} V")
    if not (math.isfinite(args.stroke_fraction) and 0.0 < args.stroke_fraction <= 1.0):
        raise ScenarioError("--stroke-fraction", "must be in (0, 1]")
    lin = linearize(cyl, valve, y, args.u)
    a_num, b_num = numerical_jacobian(cyl, valve, lin.point)
    row_scale = np.abs(lin.A).max(axis=1, keepdims=True)
    jac_err = float(max(np.max(np.abs(a_num - lin.A) / row_scale),
                        np.max(np.abs(b_num - lin.B)) / np.abs(lin.B).max()))
    results = []
    amp_v = amplitude_for(lin, 1.0, args.stroke_fraction * min(y, cyl.stroke_m - y))
    if args.u == 0.0:
        for w in (1.0, 10.0):
            results.append(validate(cyl, valve, y_m=y, omega_rad_s=w, amplitude_V=amp_v,
                                    period_s=model.period_ns / 1e9, substeps=model.substeps))
    out = {
        "set_point": {"position_m": y, "input_V": args.u, "pressure_p_Pa": lin.point.pressure_p_Pa,
                      "pressure_n_Pa": lin.point.pressure_n_Pa},
        "A": lin.A.tolist(), "B": lin.B.tolist(),
        "tau_p_s": lin.tau_p_s, "tau_n_s": lin.tau_n_s,
        "Lambda_m_per_Vs3": lin.lam, "xi": lin.xi, "omega0_rad_s": lin.omega0_rad_s,
        "static_force_gain_N_per_V": lin.static_force_gain_N_per_V,
        "jacobian_max_rel_diff": jac_err,
        "validation": [{"omega_rad_s": r.omega_rad_s, "amplitude_V": r.amplitude_V,
                        "displacement_amplitude_m": r.displacement_amplitude_m,
                        "max_relative_error": r.max_relative_error,
                        "rms_relative_error": r.rms_relative_error,
                        "paper_relative_error": r.paper_relative_error} for r in results],
    }
    if args.json:
        print(json.dumps(out))
        return 0
    np.set_printoptions(precision=4, suppress=False, linewidth=110)
    print(f"set point y = {y:.4f} m, u = {args.u:g} V: P_p = {lin.point.pressure_p_Pa:.0f} Pa, "
          f"P_n = {lin.point.pressure_n_Pa:.0f} Pa")
    print("A =\n" + str(lin.A))
    print("B = " + str(lin.B))
    print(f"tau_P = {lin.tau_p_s * 1e3:.2f} ms, tau_N = {lin.tau_n_s * 1e3:.2f} ms")
    print(f"Eq. (8): Lambda = {lin.lam:.5g} m/(V s^3), xi = {lin.xi:.4f}, omega0 = {lin.omega0_rad_s:.3f} rad/s "
          f"({lin.omega0_rad_s / (2 * math.pi):.2f} Hz)")
    print(f"blocked-actuator force gain K_F = {lin.static_force_gain_N_per_V:.3f} N/V")
    print(f"analytic vs numerical Jacobian: max difference {jac_err:.2e} (relative to each row's largest entry)")
    if not results:
        print("validation: only at a null set point (--u 0), where the piston rests without an external force")
    for r in results:
        print(f"validation u = {r.amplitude_V:.4f} V cos({r.omega_rad_s:g} t), {r.duration_s:g} s: "
              f"displacement amplitude {r.displacement_amplitude_m * 1e3:.2f} mm; relative error of the "
              f"displacement max {r.max_relative_error:.3e}, RMS {r.rms_relative_error:.3e}; "
              f"paper's |y_NL - y_L| / |y_NL| {r.paper_relative_error:.3e} (paper: 2.5e-3 at 1 rad/s)")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
