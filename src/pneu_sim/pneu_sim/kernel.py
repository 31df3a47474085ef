"""Compiled integration kernel: one cylinder, its load and its environment body.

This is the hot loop of the simulator (both the in-process simulator and the
simulated drivers of the nodes).  It integrates, over one control period with
the valve input held (zero-order hold, as a DAC does), the state

    x = [P_p, P_n, v, y, y_e, v_e, contact]      (Pa, Pa, m/s, m, m, m/s, 0|1)

of Eq. (1)-(2) with

* a *load* rigidly attached to the rod through the force sensor: mass
  ``M_L``, plus a spring ``K_L`` and damper ``B_L`` to a reference motion
  ``r(t)``.  The master uses it for the operator's hand (Eq. 17): the hand
  mass is integrated with the piston mass, never fed back as a force
  estimated by differencing.
* an *environment body* behind a unilateral contact at ``y_e``: mass ``M_e``,
  damper ``B_e`` and spring ``K_e`` to its rest position (Eq. 18).  When the
  slave reaches it the two collide inelastically (momentum conserved, the
  contact instant located by regula falsi within the substep) and move as one body
  until the contact force would pull; then they separate (the instant located
  the same way) and the body relaxes on its own.  The slave uses it; for a free environment it is disabled.
* physical end stops at 0 and ``l``: inelastic, no penetration.

Integration: classical RK4 with ``n_sub`` equal substeps per period.  The
reference ``r, dr/dt`` is a cubic Hermite interpolant between its values at
the period's ends.

Every function is plain Python on floats and float64 arrays; numba compiles
them when it is installed (``PNEU_NO_JIT=1`` forces the pure-Python path,
which gives the same numbers; a test checks it).

Packed parameter arrays (see :func:`pack_cylinder` and friends):

* ``cyl  = [krT, k, S, V0, l, b, M]``
* ``poly = [N, M, u_scale, p_center, p_halfwidth, c00, c01, ...]``
* ``load = [M_L, B_L, K_L]``
* ``env  = [enabled, M_e, B_e, K_e, y_rest]``
* ``ref  = [r0, dr0, r1, dr1]``  (m, m/s) at the start and end of the period.
"""
from __future__ import annotations

import os

import numpy as np

if os.environ.get("PNEU_NO_JIT", "") not in ("", "0"):
    JIT = False
else:
    try:
        import numba as _numba

        JIT = True
    except ImportError:  # pragma: no cover - numba is a pinned dependency
        JIT = False


def _jit(func):
    if JIT:
        return _numba.njit(cache=True, nogil=True)(func)
    return func


EVENT_ITERATIONS = 8
"""Regula-falsi iterations that locate an impact or a separation inside a substep."""
MAX_EVENTS = 6
"""Contact events (impacts, separations) resolved inside one substep; more are left to the next."""
GAP_TOLERANCE_M = 1e-10
FORCE_TOLERANCE_N = 1e-6

# State indices.
PP, PN, V, Y, YE, VE, CONTACT = 0, 1, 2, 3, 4, 5, 6
STATE_SIZE = 7


@_jit
def poly_flow(poly, u, p):
    """Eq. (4) in scaled variables (see :class:`pneu_sim.valve.ValvePolynomial`), kg/s."""
    n = int(poly[0])
    m = int(poly[1])
    uh = u / poly[2]
    ph = (p - poly[3]) / poly[4]
    out = 0.0
    for i in range(n, -1, -1):
        row = 0.0
        base = 5 + i * (m + 1)
        for j in range(m, -1, -1):
            row = row * ph + poly[base + j]
        out = out * uh + row
    return out


@_jit
def _hermite(ref, tau, period):
    t2 = tau * tau
    t3 = t2 * tau
    r = ((2 * t3 - 3 * t2 + 1) * ref[0] + (t3 - 2 * t2 + tau) * period * ref[1]
         + (-2 * t3 + 3 * t2) * ref[2] + (t3 - t2) * period * ref[3])
    dr = ((6 * t2 - 6 * tau) * ref[0] + (3 * t2 - 4 * tau + 1) * period * ref[1]
          + (-6 * t2 + 6 * tau) * ref[2] + (3 * t2 - 2 * tau) * period * ref[3]) / period
    return r, dr


@_jit
def rhs(x, u, r, dr, cyl, poly, load, env, out):
    """Time derivative of ``x`` into ``out``; returns the piston acceleration, m/s^2."""
    krt = cyl[0]
    k = cyl[1]
    s = cyl[2]
    v0 = cyl[3]
    stroke = cyl[4]
    b = cyl[5]
    mass = cyl[6]
    p_p = x[0]
    p_n = x[1]
    v = x[2]
    y = x[3]
    vol_p = v0 + y * s
    vol_n = v0 + (stroke - y) * s
    q_p = poly_flow(poly, u, p_p)
    q_n = poly_flow(poly, -u, p_n)
    out[0] = (krt * q_p - k * s * p_p * v) / vol_p
    out[1] = (krt * q_n + k * s * p_n * v) / vol_n
    force = s * (p_p - p_n) - b * v + load[2] * (r - y) + load[1] * (dr - v)
    if x[6] > 0.5:
        force -= env[2] * v + env[3] * (y - env[4])
        a = force / (mass + load[0] + env[1])
        out[4] = v
        out[5] = a
    else:
        a = force / (mass + load[0])
        out[4] = x[5]
        if env[0] > 0.5 and env[1] > 0.0:
            out[5] = (-env[2] * x[5] - env[3] * (x[4] - env[4])) / env[1]
        else:
            out[5] = 0.0
    out[2] = a
    out[3] = v
    out[6] = 0.0
    return a


@_jit
def _rk4(x, u, tau0, dtau, period, ref, cyl, poly, load, env, k1, k2, k3, k4, tmp):
    h = dtau * period
    r, dr = _hermite(ref, tau0, period)
    rhs(x, u, r, dr, cyl, poly, load, env, k1)
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + 0.5 * h * k1[i]
    r, dr = _hermite(ref, tau0 + 0.5 * dtau, period)
    rhs(tmp, u, r, dr, cyl, poly, load, env, k2)
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + 0.5 * h * k2[i]
    rhs(tmp, u, r, dr, cyl, poly, load, env, k3)
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + h * k3[i]
    r, dr = _hermite(ref, tau0 + dtau, period)
    rhs(tmp, u, r, dr, cyl, poly, load, env, k4)
    for i in range(STATE_SIZE - 1):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@_jit
def _end_stops(x, stroke):
    if x[3] < 0.0:
        x[3] = 0.0
        if x[2] < 0.0:
            x[2] = 0.0
    elif x[3] > stroke:
        x[3] = stroke
        if x[2] > 0.0:
            x[2] = 0.0
    if x[6] > 0.5:
        x[4] = x[3]
        x[5] = x[2]


@_jit
def contact_force(x, a, env):
    """Force the piston applies to the environment body (>= 0 pushes), N."""
    if x[6] > 0.5:
        return env[1] * a + env[2] * x[2] + env[3] * (x[3] - env[4])
    return 0.0


@_jit
def _env_force(x, u, tau, period, ref, cyl, poly, load, env, out):
    """Contact force (N) the piston applies to the body at state ``x`` and normalized time ``tau``."""
    r, dr = _hermite(ref, tau, period)
    a = _stop_reaction(x, rhs(x, u, r, dr, cyl, poly, load, env, out), cyl[4])
    return contact_force(x, a, env)


@_jit
def _locate(x, x0, u, tau0, frac, period, ref, cyl, poly, load, env, k1, k2, k3, k4, tmp, e0, e1, kind):
    """Regula falsi for the event inside ``[tau0, tau0 + frac]``; leaves ``x`` at the event.

    ``kind`` 0: the gap ``y_e - y`` falls through zero; 1: the contact force
    does.  ``e0 >= 0 > e1`` are the event function at the ends.  Returns the
    fraction of the interval at which the event happens.
    """
    lo, elo, hi, ehi = 0.0, e0, 1.0, e1
    theta = lo - elo * (hi - lo) / (ehi - elo)
    for _it in range(EVENT_ITERATIONS):
        for i in range(STATE_SIZE):
            x[i] = x0[i]
        _rk4(x, u, tau0, theta * frac, period, ref, cyl, poly, load, env, k1, k2, k3, k4, tmp)
        if kind == 0:
            e = x[4] - x[3]
            tol = GAP_TOLERANCE_M
        else:
            e = _env_force(x, u, tau0 + theta * frac, period, ref, cyl, poly, load, env, k1)
            tol = FORCE_TOLERANCE_N
        if abs(e) <= tol:
            break
        if e > 0.0:
            lo, elo = theta, e
        else:
            hi, ehi = theta, e
        theta = lo - elo * (hi - lo) / (ehi - elo)
    return theta


@_jit
def advance(x, u, period, n_sub, ref, cyl, poly, load, env, work):
    """Integrate ``x`` in place over one period with input ``u`` held.

    Contact events inside a substep are located by regula falsi on the event
    function (:func:`_locate`) and the substep is split there, then resumed
    (at most :data:`MAX_EVENTS` events a substep): an impact (gap
    ``y_e - y`` falling through zero) merges piston and body with momentum
    conserved; a separation (contact force falling through zero) releases
    them with their common velocity.

    Parameters
    ----------
    x : float64[7]
        State, updated in place.
    u : float
        Valve input, V (already saturated).
    period : float
        Control period, s.
    n_sub : int
        RK4 substeps per period.
    ref : float64[4]
        Load reference ``[r0, dr0, r1, dr1]`` over the period.
    cyl, poly, load, env : float64 arrays
        Packed parameters (module docstring).
    work : float64[6, 7]
        Scratch space (avoids allocation in the hot loop).

    Returns
    -------
    int
        Number of impacts (contact onsets) during the period.
    """
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    tmp = work[4]
    x0 = work[5]
    impacts = 0
    dtau = 1.0 / n_sub
    m_s = cyl[6] + load[0]
    m_e = env[1]
    for step in range(n_sub):
        tau = step * dtau
        remaining = dtau
        events = 0
        while remaining > 0.0:
            for i in range(STATE_SIZE):
                x0[i] = x[i]
            watch = env[0] > 0.5 and events < MAX_EVENTS
            if x[6] < 0.5:
                _rk4(x, u, tau, remaining, period, ref, cyl, poly, load, env, k1, k2, k3, k4, tmp)
                g0 = x0[4] - x0[3]
                g1 = x[4] - x[3]
                if watch and g1 < 0.0 and g0 >= 0.0:
                    theta = _locate(x, x0, u, tau, remaining, period, ref, cyl, poly, load, env,
                                    k1, k2, k3, k4, tmp, g0, g1, 0)
                    v_common = (m_s * x[2] + m_e * x[5]) / (m_s + m_e)
                    x[2] = v_common
                    x[4] = x[3]
                    x[5] = v_common
                    x[6] = 1.0
                    impacts += 1
                    events += 1
                    tau += theta * remaining
                    remaining -= theta * remaining
                    continue
            else:
                f0 = _env_force(x0, u, tau, period, ref, cyl, poly, load, env, k1)
                _rk4(x, u, tau, remaining, period, ref, cyl, poly, load, env, k1, k2, k3, k4, tmp)
                f1 = _env_force(x, u, tau + remaining, period, ref, cyl, poly, load, env, k1)
                if watch and f1 < 0.0:
                    theta = 0.0
                    if f0 > 0.0:
                        theta = _locate(x, x0, u, tau, remaining, period, ref, cyl, poly, load, env,
                                        k1, k2, k3, k4, tmp, f0, f1, 1)
                    else:
                        for i in range(STATE_SIZE):
                            x[i] = x0[i]
                    x[6] = 0.0
                    x[4] = x[3]
                    x[5] = x[2]
                    events += 1
                    tau += theta * remaining
                    remaining -= theta * remaining
                    continue
            remaining = 0.0
        _end_stops(x, cyl[4])
    return impacts


@_jit
def _stop_reaction(x, a, stroke):
    """Acceleration with the end stops' reaction: zero while pressed against one."""
    if x[3] <= 0.0 and x[2] <= 0.0 and a < 0.0:
        return 0.0
    if x[3] >= stroke and x[2] >= 0.0 and a > 0.0:
        return 0.0
    return a


@_jit
def sensed_force(x, u, r, dr, cyl, poly, load, env, scratch):
    """Force sensor readings at the current state.

    Returns ``(f_load, f_env)``: the force the load applies to the rod along
    +y (the operator's hand force ``f_h`` on the master), and the force the rod
    applies to the environment body along +y (``f_e`` on the slave), N.
    """
    a = _stop_reaction(x, rhs(x, u, r, dr, cyl, poly, load, env, scratch), cyl[4])
    f_load = load[2] * (r - x[3]) + load[1] * (dr - x[2]) - load[0] * a
    return f_load, contact_force(x, a, env)


def new_state(p_p: float, p_n: float, y: float, y_env: float) -> np.ndarray:
    """A state at rest: chamber pressures (Pa), position (m), environment surface (m)."""
    return np.array([p_p, p_n, 0.0, y, y_env, 0.0, 0.0], dtype=np.float64)


def new_work() -> np.ndarray:
    """Scratch array for :func:`advance`."""
    return np.zeros((6, STATE_SIZE), dtype=np.float64)
