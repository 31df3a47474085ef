"""Compiled integration kernel: one cylinder, its load and its environment body.

This is the hot loop of the simulator (both the in-process simulator and the
simulated drivers of the nodes).  It integrates, over one control period with
the valve input held (zero-order hold, as a DAC does), the state

    x = [P_p, P_n, v, y, y_e, v_e, contact, line P..., line N..., z_0, y_0, s]
                                                  (Pa, Pa, m/s, m, m, m/s, 0|1, ..., m, m, V)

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
* the real rig's additions, all off in the paper's model
  (:func:`no_rig`):

  - a hose between each valve port and its chamber (:mod:`pneu_sim.model.lines`):
    its states ``[p_0 .. p_{N-1}, q_0 .. q_{N-1}]`` (with
    frequency-dependent losses ``[sigma, q, w1, w2, theta]``, N of each)
    follow the contact flag, hose P first; the valve's flow is evaluated at the port pressure,
    the chamber receives the hose's last link and its volume gains the
    line's added volume;
  - leakage across the piston and to atmosphere (:mod:`pneu_sim.model.leakage`),
    added to the chambers' flows;
  - friction (:mod:`pneu_sim.model.friction`) on whatever moves with the piston,
    ``a = (f_a - F_f) / M_total`` with ``f_a`` every other force.  LuGre:
    two more states after the hoses' (:func:`friction_offset`), the bristle
    deflection ``z_0`` and the position ``y_0`` it was taken at, constant
    inside a substep; ``F_f`` uses the exact deflection ``z(y - y_0)`` at each
    evaluation and both move to the substep's end after it (after the end
    stops).  Karnopp: ``F_f(v, f_a)`` and the stick test after each substep,
    which zeroes a velocity inside the band while ``|f_a| <= F_S``.
  - the servovalve's spool lag (:mod:`pneu_sim.model.spool`): one more state, last
    (:func:`spool_offset`), the opening ``s`` (V) at the period's start,
    constant inside the period; each RK4 stage evaluates Eq. (4) at the
    lag's exact value at the stage's time, and ``s`` moves to the period's
    end after the last substep.

  With every addition off, each operation on the first seven states is the
  one of the paper's model, in the same order: the results are the same to
  the last bit (a test compares the bags).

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
* ``rig  = [friction on, F_C, F_S, v_S, delta, sigma_2, dv, model, sigma_0, sigma_1, leakage on, g_piston,
  g_P, g_N, P_a, line P (19), line N (19), spool on, tau_open, tau_close, spool index]`` (:func:`pack_rig`; the
  friction and leakage blocks are :meth:`pneu_sim.model.friction.FrictionParams.packed` and
  :func:`pneu_sim.model.leakage.pack_leakage`, the lines :func:`pneu_sim.model.lines.pack_line`, the spool
  :meth:`pneu_sim.model.spool.ValveDynamics.packed`).
"""
from __future__ import annotations

import numpy as np

from pneu_sim.base.jit import JIT, _jit  # noqa: F401 - JIT is part of this module's interface
from pneu_sim.model.friction import (
    FRICTION_PACK_SIZE,
    FRICTION_STATES,
    LUGRE,
    bristle_deflection,
    bristle_update,
    friction_force,
    lugre_force,
    stick_velocity,
)
from pneu_sim.model.leakage import leak_flows
from pneu_sim.model.lines import LINE_PACK_SIZE, line_rhs, line_states, port_pressure
from pneu_sim.model.spool import SPOOL_PACK_SIZE, SPOOL_STATES, spool_position

EVENT_ITERATIONS = 8
"""Regula-falsi iterations that locate an impact or a separation inside a substep."""
MAX_EVENTS = 6
"""Contact events (impacts, separations) resolved inside one substep; more are left to the next."""
GAP_TOLERANCE_M = 1e-10
FORCE_TOLERANCE_N = 1e-6

# State indices.
PP, PN, V, Y, YE, VE, CONTACT = 0, 1, 2, 3, 4, 5, 6
STATE_SIZE = 7
"""States of the paper's model; the hoses' states follow (``x.shape[0]`` is the full size)."""

# Packed rig layout (see pack_rig).
R_FRICTION, R_FRICTION_PARAMS = 0, 1      # flag, then FRICTION_PACK_SIZE values
R_LEAKAGE = R_FRICTION_PARAMS + FRICTION_PACK_SIZE
R_LEAKAGE_PARAMS = R_LEAKAGE + 1          # flag, then 4 values
R_LINE_P = R_LEAKAGE_PARAMS + 4
R_LINE_N = R_LINE_P + LINE_PACK_SIZE
R_SPOOL = R_LINE_N + LINE_PACK_SIZE       # flag, then tau_open, tau_close
R_SPOOL_INDEX = R_SPOOL + SPOOL_PACK_SIZE # the spool's index in the state, set by pack_rig (not recomputed per call)
RIG_SIZE = R_SPOOL_INDEX + 1


@_jit
def poly_flow(poly, u, p):
    """Eq. (4) in scaled variables (see :class:`pneu_sim.model.valve.ValvePolynomial`), kg/s."""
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
def _applied_force(x, r, dr, cyl, load, env):
    """Every force on the moving body but the cylinder's friction (gas, ``b``, load, environment), N."""
    s = cyl[2]
    p_p = x[0]
    p_n = x[1]
    v = x[2]
    y = x[3]
    force = s * (p_p - p_n) - cyl[5] * v + load[2] * (r - y) + load[1] * (dr - v)
    if x[6] > 0.5:
        force -= env[2] * v + env[3] * (y - env[4])
    return force


@_jit
def acceleration(x, r, dr, cyl, load, env, rig):
    """The piston's acceleration at state ``x``, m/s^2: every force (:func:`_applied_force`) less the cylinder's
    friction, over the moving mass (with the environment body's in contact).  It needs no hose: the event
    functions and the force sensors call it alone, without the lines' derivatives."""
    force = _applied_force(x, r, dr, cyl, load, env)
    if rig[R_FRICTION] > 0.5:
        fr = rig[R_FRICTION_PARAMS:R_FRICTION_PARAMS + FRICTION_PACK_SIZE]
        v = x[2]
        if fr[6] == LUGRE:
            fo = friction_offset(rig)
            force = force - lugre_force(fr, bristle_deflection(fr, x[fo], x[3] - x[fo + 1], v), v)
        else:
            force = force - friction_force(fr, v, force)
    if x[6] > 0.5:
        return force / (cyl[6] + load[0] + env[1])
    return force / (cyl[6] + load[0])


@_jit
def rhs(x, u, r, dr, cyl, poly, load, env, rig, out):
    """Time derivative of ``x`` into ``out``; returns the piston acceleration, m/s^2."""
    krt = cyl[0]
    k = cyl[1]
    s = cyl[2]
    v0 = cyl[3]
    stroke = cyl[4]
    p_p = x[0]
    p_n = x[1]
    v = x[2]
    y = x[3]
    line_p = rig[R_LINE_P:R_LINE_P + LINE_PACK_SIZE]
    line_n = rig[R_LINE_N:R_LINE_N + LINE_PACK_SIZE]
    off_p = STATE_SIZE
    off_n = STATE_SIZE + line_states(line_p)
    vol_p = v0 + y * s + line_p[7]
    vol_n = v0 + (stroke - y) * s + line_n[7]
    q_p = poly_flow(poly, u, port_pressure(line_p, x, off_p, p_p))
    q_n = poly_flow(poly, -u, port_pressure(line_n, x, off_n, p_n))
    q_p = line_rhs(line_p, x, off_p, q_p, p_p, out)[1]
    q_n = line_rhs(line_n, x, off_n, q_n, p_n, out)[1]
    if rig[R_LEAKAGE] > 0.5:
        l_p, l_n = leak_flows(rig[R_LEAKAGE_PARAMS:R_LEAKAGE_PARAMS + 4], p_p, p_n)
        q_p += l_p
        q_n += l_n
    out[0] = (krt * q_p - k * s * p_p * v) / vol_p
    out[1] = (krt * q_n + k * s * p_n * v) / vol_n
    a = acceleration(x, r, dr, cyl, load, env, rig)
    if rig[R_FRICTION] > 0.5 and rig[R_FRICTION_PARAMS + 6] == LUGRE:
        fo = off_n + line_states(line_n)
        out[fo] = 0.0  # the bristle state moves only between substeps (bristle_update)
        out[fo + 1] = 0.0
    if rig[R_SPOOL] > 0.5:
        out[spool_offset(rig)] = 0.0  # the spool's opening moves only between periods (advance_rig)
    if x[6] > 0.5:
        out[4] = v
        out[5] = a
    else:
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
def valve_opening(x, u, tau, period, rig):
    """The valve's opening (equivalent V) at normalized time ``tau`` of a period under command ``u``:
    ``u`` itself, or the spool lag's exact value from the period's start (:func:`pneu_sim.model.spool.spool_position`)."""
    if rig[R_SPOOL] > 0.5:
        return spool_position(x[spool_offset(rig)], u, tau * period, rig[R_SPOOL + 1], rig[R_SPOOL + 2])
    return u


@_jit
def _rk4(x, u, tau0, dtau, period, ref, cyl, poly, load, env, rig, k1, k2, k3, k4, tmp):
    h = dtau * period
    n = x.shape[0]
    r, dr = _hermite(ref, tau0, period)
    rhs(x, valve_opening(x, u, tau0, period, rig), r, dr, cyl, poly, load, env, rig, k1)
    for i in range(n):
        tmp[i] = x[i] + 0.5 * h * k1[i]
    r, dr = _hermite(ref, tau0 + 0.5 * dtau, period)
    u_mid = valve_opening(x, u, tau0 + 0.5 * dtau, period, rig)
    rhs(tmp, u_mid, r, dr, cyl, poly, load, env, rig, k2)
    for i in range(n):
        tmp[i] = x[i] + 0.5 * h * k2[i]
    rhs(tmp, u_mid, r, dr, cyl, poly, load, env, rig, k3)
    for i in range(n):
        tmp[i] = x[i] + h * k3[i]
    r, dr = _hermite(ref, tau0 + dtau, period)
    rhs(tmp, valve_opening(x, u, tau0 + dtau, period, rig), r, dr, cyl, poly, load, env, rig, k4)
    for i in range(n):
        if i != CONTACT:  # the contact flag changes only at located events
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
def _env_force(x, tau, period, ref, cyl, load, env, rig):
    """Contact force (N) the piston applies to the body at state ``x`` and normalized time ``tau``."""
    r, dr = _hermite(ref, tau, period)
    a = _stop_reaction(x, acceleration(x, r, dr, cyl, load, env, rig), cyl[4])
    return contact_force(x, a, env)


@_jit
def _locate(x, x0, u, tau0, frac, period, ref, cyl, poly, load, env, rig, k1, k2, k3, k4, tmp, e0, e1, kind):
    """Regula falsi for the event inside ``[tau0, tau0 + frac]``; leaves ``x`` at the event.

    ``kind`` 0: the gap ``y_e - y`` falls through zero; 1: the contact force
    does.  ``e0 >= 0 > e1`` are the event function at the ends.  Returns the
    fraction of the interval at which the event happens.
    """
    lo, elo, hi, ehi = 0.0, e0, 1.0, e1
    theta = lo - elo * (hi - lo) / (ehi - elo)
    for _it in range(EVENT_ITERATIONS):
        for i in range(x.shape[0]):
            x[i] = x0[i]
        _rk4(x, u, tau0, theta * frac, period, ref, cyl, poly, load, env, rig, k1, k2, k3, k4, tmp)
        if kind == 0:
            e = x[4] - x[3]
            tol = GAP_TOLERANCE_M
        else:
            e = _env_force(x, tau0 + theta * frac, period, ref, cyl, load, env, rig)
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
def advance_rig(x, u, period, n_sub, ref, cyl, poly, load, env, rig, work):
    """Integrate ``x`` in place over one period with input ``u`` held.

    Contact events inside a substep are located by regula falsi on the event
    function (:func:`_locate`) and the substep is split there, then resumed
    (at most :data:`MAX_EVENTS` events a substep): an impact (gap
    ``y_e - y`` falling through zero) merges piston and body with momentum
    conserved; a separation (contact force falling through zero) releases
    them with their common velocity.  After each substep Karnopp's stick
    test (with that friction), the end stops, then LuGre's bristle update
    (with that one); after the last substep the spool's opening moves to the period's end.

    Parameters
    ----------
    x : float64[n]
        State, updated in place (``n = STATE_SIZE`` + the hoses' states + LuGre's two + the spool's one).
    u : float
        Valve input, V (already saturated).
    period : float
        Control period, s.
    n_sub : int
        RK4 substeps per period.
    ref : float64[4]
        Load reference ``[r0, dr0, r1, dr1]`` over the period.
    cyl, poly, load, env, rig : float64 arrays
        Packed parameters (module docstring).
    work : float64[6, n]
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
    n = x.shape[0]
    impacts = 0
    dtau = 1.0 / n_sub
    m_s = cyl[6] + load[0]
    m_e = env[1]
    for step in range(n_sub):
        tau = step * dtau
        remaining = dtau
        events = 0
        while remaining > 0.0:
            for i in range(n):
                x0[i] = x[i]
            watch = env[0] > 0.5 and events < MAX_EVENTS
            if x[6] < 0.5:
                _rk4(x, u, tau, remaining, period, ref, cyl, poly, load, env, rig, k1, k2, k3, k4, tmp)
                g0 = x0[4] - x0[3]
                g1 = x[4] - x[3]
                if watch and g1 < 0.0 and g0 >= 0.0:
                    theta = _locate(x, x0, u, tau, remaining, period, ref, cyl, poly, load, env, rig,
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
                f0 = _env_force(x0, tau, period, ref, cyl, load, env, rig)
                _rk4(x, u, tau, remaining, period, ref, cyl, poly, load, env, rig, k1, k2, k3, k4, tmp)
                f1 = _env_force(x, tau + remaining, period, ref, cyl, load, env, rig)
                if watch and f1 < 0.0:
                    theta = 0.0
                    if f0 > 0.0:
                        theta = _locate(x, x0, u, tau, remaining, period, ref, cyl, poly, load, env, rig,
                                        k1, k2, k3, k4, tmp, f0, f1, 1)
                    else:
                        for i in range(n):
                            x[i] = x0[i]
                    x[6] = 0.0
                    x[4] = x[3]
                    x[5] = x[2]
                    events += 1
                    tau += theta * remaining
                    remaining -= theta * remaining
                    continue
            remaining = 0.0
        lugre = False
        if rig[R_FRICTION] > 0.5:
            fr = rig[R_FRICTION_PARAMS:R_FRICTION_PARAMS + FRICTION_PACK_SIZE]
            lugre = fr[6] == LUGRE
            if not lugre:
                r, dr = _hermite(ref, (step + 1) * dtau, period)
                x[2] = stick_velocity(fr, x[2], _applied_force(x, r, dr, cyl, load, env))
        _end_stops(x, cyl[4])
        if lugre:
            bristle_update(rig[R_FRICTION_PARAMS:R_FRICTION_PARAMS + FRICTION_PACK_SIZE], x,
                           friction_offset(rig), x[3], x[2])
    if rig[R_SPOOL] > 0.5:
        so = spool_offset(rig)
        x[so] = spool_position(x[so], u, period, rig[R_SPOOL + 1], rig[R_SPOOL + 2])
    return impacts


@_jit
def advance(x, u, period, n_sub, ref, cyl, poly, load, env, work):
    """:func:`advance_rig` with the paper's model (no hose, leakage or friction): 7 states."""
    return advance_rig(x, u, period, n_sub, ref, cyl, poly, load, env, np.zeros(RIG_SIZE), work)


@_jit
def _stop_reaction(x, a, stroke):
    """Acceleration with the end stops' reaction: zero while pressed against one."""
    if x[3] <= 0.0 and x[2] <= 0.0 and a < 0.0:
        return 0.0
    if x[3] >= stroke and x[2] >= 0.0 and a > 0.0:
        return 0.0
    return a


@_jit
def sensed_force(x, r, dr, cyl, load, env, rig):
    """Force sensor readings at the current state, with the load's reference at ``r`` (m), ``dr`` (m/s).

    Returns ``(f_load, f_env)``: the force the load applies to the rod along
    +y (the operator's hand force ``f_h`` on the master), and the force the rod
    applies to the environment body along +y (``f_e`` on the slave), N.
    """
    a = _stop_reaction(x, acceleration(x, r, dr, cyl, load, env, rig), cyl[4])
    f_load = load[2] * (r - x[3]) + load[1] * (dr - x[2]) - load[0] * a
    return f_load, contact_force(x, a, env)


def new_state(p_p: float, p_n: float, y: float, y_env: float, lines: int = 0) -> np.ndarray:
    """A state at rest: chamber pressures (Pa), position (m), environment surface (m).

    ``lines`` is the number of hose states (:func:`rig_state_size`); they are
    set by :func:`pneu_sim.model.lines.line_initial_state` (0 here).
    """
    x = np.zeros(STATE_SIZE + lines, dtype=np.float64)
    x[:STATE_SIZE] = (p_p, p_n, 0.0, y, y_env, 0.0, 0.0)
    return x


def new_work(size: int = STATE_SIZE) -> np.ndarray:
    """Scratch array for :func:`advance` / :func:`advance_rig` of a state of ``size`` values."""
    return np.zeros((6, size), dtype=np.float64)


def no_rig() -> np.ndarray:
    """Packed rig of the paper's model: no friction, no leakage, no hoses."""
    return np.zeros(RIG_SIZE, dtype=np.float64)


def pack_rig(friction: np.ndarray | None, leakage: np.ndarray | None, line_p: np.ndarray | None,
             line_n: np.ndarray | None, spool: np.ndarray | None = None) -> np.ndarray:
    """The ``rig`` array of :func:`advance_rig` from its parts (None: that part off).

    Parameters
    ----------
    friction : float64[9], optional
        :meth:`pneu_sim.model.friction.FrictionParams.packed`.
    leakage : float64[4], optional
        :func:`pneu_sim.model.leakage.pack_leakage`.
    line_p, line_n : float64[19], optional
        :func:`pneu_sim.model.lines.pack_line` of the hoses of chambers P and N.
    spool : float64[3], optional
        :meth:`pneu_sim.model.spool.ValveDynamics.packed` (None or its zeros: a static valve).
    """
    rig = no_rig()
    if friction is not None:
        rig[R_FRICTION] = 1.0
        rig[R_FRICTION_PARAMS:R_FRICTION_PARAMS + FRICTION_PACK_SIZE] = friction
    if leakage is not None:
        rig[R_LEAKAGE] = 1.0
        rig[R_LEAKAGE_PARAMS:R_LEAKAGE_PARAMS + 4] = leakage
    if line_p is not None:
        rig[R_LINE_P:R_LINE_P + LINE_PACK_SIZE] = line_p
    if line_n is not None:
        rig[R_LINE_N:R_LINE_N + LINE_PACK_SIZE] = line_n
    if spool is not None:
        rig[R_SPOOL:R_SPOOL + SPOOL_PACK_SIZE] = spool
    rig[R_SPOOL_INDEX] = _after_friction(rig)
    return rig


def rig_state_size(rig: np.ndarray) -> int:
    """States the rig adds after the contact flag: the hoses' (:func:`pneu_sim.model.lines.line_states`), then LuGre's
    two, then the spool's opening."""
    return _after_friction(rig) - STATE_SIZE + (SPOOL_STATES if has_spool(rig) else 0)


def has_spool(rig: np.ndarray) -> bool:
    """Whether the rig's valve lags its command (one spool state at :func:`spool_offset`)."""
    return bool(rig[R_SPOOL] > 0.5)


def has_bristles(rig: np.ndarray) -> bool:
    """Whether the rig's friction is LuGre (two friction states at :func:`friction_offset`)."""
    return bool(rig[R_FRICTION] > 0.5 and rig[R_FRICTION_PARAMS + 6] == LUGRE)


@_jit
def friction_offset(rig):
    """Index of LuGre's bristle deflection in the state (its anchor position follows): after the hoses."""
    return STATE_SIZE + line_states(rig[R_LINE_P:R_LINE_P + LINE_PACK_SIZE]) \
        + line_states(rig[R_LINE_N:R_LINE_N + LINE_PACK_SIZE])


def _after_friction(rig: np.ndarray) -> int:
    """The first index after the hoses' and LuGre's states: where the spool's opening goes."""
    return friction_offset(rig) + (FRICTION_STATES if has_bristles(rig) else 0)


@_jit
def spool_offset(rig):
    """Index of the spool's opening in the state (the last, after LuGre's two if any), as :func:`pack_rig`
    stored it."""
    return int(rig[R_SPOOL_INDEX])
