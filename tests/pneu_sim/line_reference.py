"""The hose model's references and validation helpers, used only by the tests: analytic figures of a
laminar line, the lumped line simulated alone and linearized at rest, and a method-of-characteristics
solution (:mod:`pneu_sim.model.lines`'s model, integrated and solved here to check it).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from pneu_sim.model.lines import (
    BLASIUS_COEFFICIENT,
    BLASIUS_EXPONENT,
    L_ADDED_VOLUME,
    L_AREA,
    L_C2,
    L_SEGMENTS,
    LAMINAR_FRICTION_CONSTANT,
    LAMINAR_RESISTANCE_CONSTANT,
    LineGas,
    LineParams,
    flow_states,
    line_initial_state,
    line_rhs,
    line_state_size,
    port_pressure,
    wave_speed_m_per_s,
)
from pneu_sim.model.plant import CylinderParams

InletFlow = Callable[[float, float], float]
"""``q(t, p_port)``: mass flow (kg/s) the valve delivers into the hose at time t (s)."""
InletPressure = Callable[[float], float]
"""``p(t)``: pressure (Pa) imposed at the valve port at time t (s)."""



def travel_time_s(line: LineParams, gas: LineGas, cylinder: CylinderParams) -> float:
    """L / c: time a pressure front needs from one end of the hose to the other, s."""
    return line.length_m / wave_speed_m_per_s(gas, cylinder)


def laminar_damping_per_s(line: LineParams, gas: LineGas, cylinder: CylinderParams,
                          pressure_Pa: float) -> float:
    """alpha = 32 mu r T / (p d^2): decay rate of the laminar friction term at ``pressure_Pa``, 1/s."""
    rt = cylinder.gas_constant_J_per_kgK * cylinder.temperature_K
    return LAMINAR_RESISTANCE_CONSTANT * gas.dynamic_viscosity_Pa_s * rt / (pressure_Pa * line.inner_diameter_m ** 2)


def end_volume_lag_s(line: LineParams, gas: LineGas, cylinder: CylinderParams, end_volume_m3: float) -> float:
    """tau = Z_c V / (k r T): a volume at the end of a lossless hose fills with this time constant, s.

    ``Z_c = c / A`` is the characteristic impedance of the hose (Pa per kg/s)
    and ``V / (k r T)`` the capacitance of the chamber (Eq. 1).  A front of
    amplitude ``dp`` arriving at the chamber raises it as
    ``2 dp (1 - exp(-t / tau))``: its half-rise comes ``tau ln 2`` after ``L / c``.
    """
    return wave_speed_m_per_s(gas, cylinder) * end_volume_m3 / (line.area_m2 * cylinder.krT)


def blocked_resonance_Hz(line: LineParams, gas: LineGas, cylinder: CylinderParams,
                         mean_pressure_Pa: float | None = None, end_volume_m3: float = 0.0) -> float:
    """First resonance of a hose driven in pressure at the valve end and closed at the other, Hz.

    Distributed line with steady laminar friction, terminated by a chamber of
    volume ``end_volume_m3`` (0: blocked).  The characteristic equation
    ``cosh(g L / c) + (c V / (A k r T)) g sinh(g L / c) = 0``,
    ``g^2 = s (s + alpha)``, has the roots ``g L / c = j theta`` with
    ``theta tan(theta) = A L k r T / (c^2 V)`` (``theta = pi / 2``: the
    quarter wave ``c / (4 L)`` when ``V = 0``); the first pole is
    ``s = -alpha / 2 + j sqrt((c theta / L)^2 - alpha^2 / 4)``.  Returned: its
    damped natural frequency, the ringing frequency of a step response.

    Parameters
    ----------
    mean_pressure_Pa : float, optional
        Pressure at which the laminar damping ``alpha`` is taken; None: lossless.
    end_volume_m3 : float
        Volume closing the chamber end, m^3 (the chamber's, polytropic index of the cylinder).
    """
    from scipy.optimize import brentq

    if line.length_m <= 0.0:
        raise ValueError("a hose of length 0 has no resonance")
    c = wave_speed_m_per_s(gas, cylinder)
    if end_volume_m3 > 0.0:
        rhs = line.volume_m3 * cylinder.krT / (c * c * end_volume_m3)
        theta = brentq(lambda th: th * math.tan(th) - rhs, 1e-12, math.pi / 2.0 - 1e-12, xtol=1e-14)
    else:
        theta = math.pi / 2.0
    omega = c * theta / line.length_m
    alpha = 0.0 if mean_pressure_Pa is None else laminar_damping_per_s(line, gas, cylinder, mean_pressure_Pa)
    if alpha >= 2.0 * omega:
        return 0.0
    return math.sqrt(omega * omega - alpha * alpha / 4.0) / (2.0 * math.pi)


@dataclass(frozen=True)
class LineRun:
    """Time series of a hose feeding a rigid chamber.

    Attributes
    ----------
    time_s : numpy.ndarray
        Sample times, s.
    port_pressure_Pa : numpy.ndarray
        Pressure at the valve port, Pa.
    chamber_pressure_Pa : numpy.ndarray
        Chamber pressure, Pa.
    chamber_flow_kg_per_s : numpy.ndarray
        Mass flow into the chamber, kg/s.
    """

    time_s: np.ndarray
    port_pressure_Pa: np.ndarray
    chamber_pressure_Pa: np.ndarray
    chamber_flow_kg_per_s: np.ndarray


def simulate_line(packed: np.ndarray, cylinder: CylinderParams, chamber_volume_m3: float,
                  initial_pressure_Pa: float, duration_s: float, substep_s: float, *,
                  inlet_flow: InletFlow | None = None, inlet_pressure: InletPressure | None = None) -> LineRun:
    """Integrate a hose and a rigid chamber with the kernel's fixed-step RK4.

    The chamber follows Eq. (1) with the piston held:
    ``dP/dt = k r T q_chamber / (V + added volume)``.  The valve end is driven
    either by a flow ``inlet_flow(t, p_port)`` (a valve) or by an imposed
    pressure ``inlet_pressure(t)`` (an ideal source: node 0 follows it).
    Samples are taken at every substep (``t = 0, h, 2h, ...``).
    """
    if (inlet_flow is None) == (inlet_pressure is None):
        raise ValueError("give exactly one of inlet_flow and inlet_pressure")
    n = int(packed[L_SEGMENTS])
    ns = line_state_size(packed)
    size = ns + 1
    volume = chamber_volume_m3 + packed[L_ADDED_VOLUME]
    krt = cylinder.krT
    steps = int(round(duration_s / substep_s))
    x = np.empty(size, dtype=np.float64)
    x[:ns] = line_initial_state(packed, initial_pressure_Pa)
    x[ns] = initial_pressure_Pa
    ks = [np.zeros(size) for _ in range(4)]
    tmp = np.empty(size)
    t_out = np.arange(steps + 1) * substep_s
    p_port = np.empty(steps + 1)
    p_ch = np.empty(steps + 1)
    q_ch = np.empty(steps + 1)

    def deriv(state: np.ndarray, t: float, out: np.ndarray) -> tuple[float, float]:
        if inlet_pressure is not None:
            if n > 0:
                state[0] = inlet_pressure(t)
            else:
                state[ns] = inlet_pressure(t)
            qv = 0.0
        else:
            qv = inlet_flow(t, port_pressure(packed, state, 0, state[ns]))
        port, qc = line_rhs(packed, state, 0, qv, state[ns], out)
        out[ns] = krt * qc / volume
        if inlet_pressure is not None:
            out[0 if n > 0 else ns] = 0.0
        return port, qc

    def sample(k: int) -> None:
        port, qc = deriv(x, t_out[k], ks[0])
        p_port[k] = port
        p_ch[k] = x[ns]
        q_ch[k] = qc

    sample(0)
    h = substep_s
    for k in range(steps):
        t = k * h
        deriv(x, t, ks[0])
        np.add(x, 0.5 * h * ks[0], out=tmp)
        deriv(tmp, t + 0.5 * h, ks[1])
        np.add(x, 0.5 * h * ks[1], out=tmp)
        deriv(tmp, t + 0.5 * h, ks[2])
        np.add(x, h * ks[2], out=tmp)
        deriv(tmp, t + h, ks[3])
        x += h / 6.0 * (ks[0] + 2.0 * ks[1] + 2.0 * ks[2] + ks[3])
        sample(k + 1)
    return LineRun(t_out, p_port, p_ch, q_ch)


def characteristics_reference(line: LineParams, gas: LineGas, cylinder: CylinderParams,
                              chamber_volume_m3: float, initial_pressure_Pa: float, duration_s: float,
                              reaches: int, *, inlet_flow: InletFlow | None = None,
                              inlet_pressure: InletPressure | None = None, turbulent: bool = True) -> LineRun:
    """Method-of-characteristics solution of the same distributed hose, for reference.

    The acoustic equations of the module docstring along ``dx/dt = +-c``,
    ``dp +- (c/A) dq = -+(c/A) R q dt``, on ``reaches`` reaches with
    ``dt = dx / c`` (Courant number 1: exact for the lossless wave equation;
    friction first order, explicit).  The valve end solves
    ``p = C_M + (c/A) q(t, p)`` by bisection (``q`` falls with ``p``); the
    chamber end ``p_N = P`` integrates Eq. (1) with the trapezoidal rule
    (``chamber_volume_m3 = 0``: a blocked end, ``q_N = 0``).
    Independent of :func:`line_rhs`: no lumping, no RK4.
    """
    from scipy.optimize import brentq

    if (inlet_flow is None) == (inlet_pressure is None):
        raise ValueError("give exactly one of inlet_flow and inlet_pressure")
    c = wave_speed_m_per_s(gas, cylinder)
    a = line.area_m2
    b = c / a
    dx = line.length_m / reaches
    dt = dx / c
    rt = cylinder.gas_constant_J_per_kgK * cylinder.temperature_K
    fr = LAMINAR_RESISTANCE_CONSTANT * gas.dynamic_viscosity_Pa_s * rt / line.inner_diameter_m ** 2
    re_coef = 4.0 / (math.pi * line.inner_diameter_m * gas.dynamic_viscosity_Pa_s)
    blasius = BLASIUS_COEFFICIENT / LAMINAR_FRICTION_CONSTANT if turbulent else 0.0
    kv = cylinder.krT / chamber_volume_m3 if chamber_volume_m3 > 0.0 else 0.0
    p = np.full(reaches + 1, initial_pressure_Pa)
    q = np.zeros(reaches + 1)
    steps = int(math.ceil(duration_s / dt))
    t_out = np.arange(steps + 1) * dt
    p_port = np.empty(steps + 1)
    p_ch = np.empty(steps + 1)
    q_ch = np.empty(steps + 1)

    def valve_end(t: float, cm: float) -> tuple[float, float]:
        if inlet_pressure is not None:
            p0 = inlet_pressure(t)
            return p0, (p0 - cm) / b
        g = lambda pp: pp - cm - b * inlet_flow(t, pp)  # noqa: E731 - increasing in pp
        lo, hi = cm, cm
        step = max(1.0, abs(b * inlet_flow(t, cm)))
        while g(lo) > 0.0:
            lo -= step
            step *= 2.0
        step = max(1.0, abs(b * inlet_flow(t, cm)))
        while g(hi) < 0.0:
            hi += step
            step *= 2.0
        p0 = brentq(g, lo, hi, xtol=1e-9, rtol=1e-15) if lo < hi else lo
        return p0, inlet_flow(t, p0)

    if inlet_pressure is not None:
        p[0] = inlet_pressure(0.0)
    else:
        p[0], q[0] = valve_end(0.0, p[1] - b * q[1])
    p_port[0], p_ch[0], q_ch[0] = p[0], p[-1], q[-1]
    for k in range(steps):
        t1 = (k + 1) * dt
        phi = np.ones_like(q)
        if blasius > 0.0:
            phi = np.maximum(1.0, blasius * (re_coef * np.abs(q)) ** BLASIUS_EXPONENT)
        f = fr * phi / p * q  # R q, kg/s^2
        cp = p[:-1] + b * q[:-1] - b * f[:-1] * dt   # arriving from the left at nodes 1..N
        cm = p[1:] - b * q[1:] + b * f[1:] * dt      # arriving from the right at nodes 0..N-1
        pn = np.empty_like(p)
        qn = np.empty_like(q)
        pn[1:-1] = 0.5 * (cp[:-1] + cm[1:])
        qn[1:-1] = (cp[:-1] - cm[1:]) / (2.0 * b)
        pn[0], qn[0] = valve_end(t1, cm[0])
        # chamber: P' = kv q_N, q_N = (C_P - P) / b, trapezoidal in time
        cpl = cp[-1]
        if kv > 0.0:
            pn[-1] = (p[-1] + 0.5 * dt * kv * (q[-1] + cpl / b)) / (1.0 + 0.5 * dt * kv / b)
            qn[-1] = (cpl - pn[-1]) / b
        else:  # blocked end
            pn[-1] = cpl
            qn[-1] = 0.0
        p, q = pn, qn
        p_port[k + 1], p_ch[k + 1], q_ch[k + 1] = p[0], p[-1], q[-1]
    return LineRun(t_out, p_port, p_ch, q_ch)


def linearized_line(packed: np.ndarray, cylinder: CylinderParams, end_volume_m3: float,
                    pressure_Pa: float) -> np.ndarray:
    """Jacobian of the lumped line + chamber at rest at ``pressure_Pa`` (valve end closed), 1/s.

    States ``[line states (:func:`line_initial_state`'s order), P]``; central
    differences of :func:`line_rhs` (the kernel's equations, laminar at rest).
    """
    return _linearized(packed, cylinder, end_volume_m3, pressure_Pa)[0]


def _linearized(packed: np.ndarray, cylinder: CylinderParams, end_volume_m3: float,
                pressure_Pa: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, b, c)``: the Jacobian (:func:`linearized_line`), the derivatives' response to the valve's flow
    (per kg/s) and the port pressure's row (:func:`port_pressure`, per state), by central differences."""
    n = int(packed[L_SEGMENTS])
    if n == 0:
        return np.zeros((1, 1)), np.zeros(1), np.ones(1)
    ns = line_state_size(packed)
    size = ns + 1
    flows = flow_states(packed)
    x0 = np.concatenate([line_initial_state(packed, pressure_Pa), [pressure_Pa]])
    krt_v = cylinder.krT / (end_volume_m3 + packed[L_ADDED_VOLUME])

    def f(x: np.ndarray, q_valve: float = 0.0) -> np.ndarray:
        out = np.zeros(size)
        _, qc = line_rhs(packed, x, 0, q_valve, x[ns], out)
        out[ns] = krt_v * qc
        return out

    jac = np.empty((size, size))
    port = np.empty(size)
    for j in range(size):
        dxj = 1e-9 if j < ns and flows[j] else 1e-3
        e = np.zeros(size)
        e[j] = dxj
        jac[:, j] = (f(x0 + e) - f(x0 - e)) / (2.0 * dxj)
        port[j] = (port_pressure(packed, x0 + e, 0, x0[ns] + e[ns])
                   - port_pressure(packed, x0 - e, 0, x0[ns] - e[ns])) / (2.0 * dxj)
    b = (f(x0, 1e-9) - f(x0, -1e-9)) / 2e-9
    return jac, b, port


def linearized_line_poles(packed: np.ndarray, cylinder: CylinderParams, end_volume_m3: float,
                          pressure_Pa: float, *, pressure_inlet: bool = True) -> np.ndarray:
    """Eigenvalues of the lumped line + chamber linearized at rest at ``pressure_Pa``, 1/s.

    :func:`linearized_line`; ``pressure_inlet``: the port's pressure held (ideal pressure source: the
    transmission zeros from the valve's flow to the port pressure, the poles under infinite source
    admittance), else the valve end is closed.  Sorted by frequency.
    """
    if int(packed[L_SEGMENTS]) == 0:
        return np.zeros(0, dtype=complex)
    jac, b, port = _linearized(packed, cylinder, end_volume_m3, pressure_Pa)
    if pressure_inlet:
        size = jac.shape[0]
        # [[A - s I, b], [c, 0]] singular: the generalized eigenproblem of the Rosenbrock pencil, in states
        # scaled to one size (a flow by a wave's flow per pascal, A / c) and b and c normalized: unscaled
        # (b ~ 1e11) the QZ eigenvalues are off by 25 % in decay rate
        scale = np.where(np.concatenate([flow_states(packed), [False]]),
                         packed[L_AREA] / math.sqrt(packed[L_C2]), 1.0)
        pencil = np.zeros((size + 1, size + 1))
        pencil[:size, :size] = jac * scale[None, :] / scale[:, None]
        pencil[:size, size] = b / scale / np.linalg.norm(b / scale)
        pencil[size, :size] = port * scale / np.linalg.norm(port * scale)
        lhs = np.eye(size + 1)
        lhs[size, size] = 0.0
        ev = scipy.linalg.eigvals(pencil, lhs)
        ev = ev[np.isfinite(ev)]
    else:
        ev = np.linalg.eigvals(jac)
    return ev[np.argsort(np.abs(ev.imag))]


def line_frequency_response(packed: np.ndarray, cylinder: CylinderParams, end_volume_m3: float,
                            pressure_Pa: float, frequency_Hz: np.ndarray) -> np.ndarray:
    """``P / p_0``: the chamber's pressure over the valve port's (the lumped line linearized at
    ``pressure_Pa``), complex, at each of ``frequency_Hz``.

    Driven in flow at the port; the ratio of two responses to one input at the port is the same for any
    source there, so it is also the ratio under an imposed port pressure, which the exact line gives.
    """
    jac, b, port = _linearized(packed, cylinder, end_volume_m3, pressure_Pa)
    out = np.empty(len(frequency_Hz), dtype=complex)
    for k, f in enumerate(np.asarray(frequency_Hz, dtype=float)):
        x = np.linalg.solve(2j * math.pi * f * np.eye(jac.shape[0]) - jac, b)
        out[k] = x[-1] / (port @ x)
    return out


def line_input_admittance(packed: np.ndarray, cylinder: CylinderParams, end_volume_m3: float, pressure_Pa: float,
                          frequency_Hz: np.ndarray) -> np.ndarray:
    """``q_0 / p_0``: the valve's flow into the port over the port's pressure (the lumped line linearized at
    ``pressure_Pa``, the far end at ``end_volume_m3``), kg / (Pa s), complex, at each of ``frequency_Hz``."""
    jac, b, port = _linearized(packed, cylinder, end_volume_m3, pressure_Pa)
    out = np.empty(len(frequency_Hz), dtype=complex)
    for k, f in enumerate(np.asarray(frequency_Hz, dtype=float)):
        out[k] = 1.0 / (port @ np.linalg.solve(2j * math.pi * f * np.eye(jac.shape[0]) - jac, b))
    return out
