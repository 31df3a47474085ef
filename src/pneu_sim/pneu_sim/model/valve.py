"""Servovalve flow stage: physical stand-in characteristic and Eq. (4) polynomial.

The paper characterises its Atchley jet-pipe servovalve globally (Fig. 2: the
measured static map ``q(u, P)`` at constant supply pressure) and fits Eq. (4),
``q(u, P) = sum_{i<=N, j<=M} a_ij u^i P^j`` with N = M = 3, to the
measurements (fit error in Fig. 3).  It publishes no coefficients, so this
module supplies

* :func:`physical_flow`: a physically based static characteristic standing in
  for the measured map.  One stage per chamber: the jet pipe splits the
  supply flow between the receiver of that chamber and the exhaust, so the
  chamber sees an inlet restriction from ``P_s`` and an outlet restriction to
  ``P_e`` whose openings are split smoothly by ``u`` (linear in ``u`` up to
  the rated input, plus a null leakage that keeps both open).  Each
  restriction follows ISO 6358 (sonic conductance ``C``, critical pressure
  ratio ``b``).
* :class:`ValvePolynomial`: Eq. (4), evaluated in scaled variables
  ``û = u / u_rated`` and ``P̂ = (P - P_c) / P_w`` (the same cubic function
  space as Eq. (4), well conditioned); :meth:`ValvePolynomial.raw_coefficients`
  gives the ``a_ij`` of Eq. (4) in SI units.
* :func:`fit_polynomial`: least-squares fit of Eq. (4) to a table of
  ``(u, P, q)`` samples, the paper's method; :mod:`pneu_sim.tools.fit_valve` is its
  command line.

As in the paper, the simulator uses the fitted polynomial, not the physical
map.  A user with a real valve's measured table fits their own.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from pneu_sim.model.params import InvalidField, positive

if TYPE_CHECKING:
    from pneu_sim.model.plant import CylinderParams


@dataclass(frozen=True)
class ValveParams:
    """Physical stand-in characteristic of one valve stage.

    Attributes
    ----------
    rated_input_V : float
        Input voltage at full opening; inputs saturate at +-this value, V.
    sonic_conductance_m3_per_sPa : float
        ISO 6358 sonic conductance C of a restriction at full opening,
        m^3/(s Pa) (standard reference conditions).
    critical_pressure_ratio : float
        ISO 6358 critical pressure ratio b, in (0, 1).
    null_leak_fraction : float
        Opening fraction left on the closed side at full input, in [0, 0.5).
    reference_density_kg_per_m3 : float
        Density of air at the ISO 8778 reference conditions, kg/m^3.
    reference_temperature_K : float
        Reference temperature of C, K.
    """

    rated_input_V: float
    sonic_conductance_m3_per_sPa: float
    critical_pressure_ratio: float
    null_leak_fraction: float
    reference_density_kg_per_m3: float
    reference_temperature_K: float

    def __post_init__(self) -> None:
        positive(self, "rated_input_V", "sonic_conductance_m3_per_sPa",
                 "reference_density_kg_per_m3", "reference_temperature_K")
        if not 0.0 < self.critical_pressure_ratio < 1.0:
            raise InvalidField("critical_pressure_ratio", "must be in (0, 1)")
        if not 0.0 <= self.null_leak_fraction < 0.5:
            raise InvalidField("null_leak_fraction", "must be in [0, 0.5)")


def iso6358_flow(conductance: float, p_up: float, p_down: float, b: float,
                 rho0: float, t0: float, temperature: float) -> float:
    """ISO 6358 mass flow through a restriction, kg/s, signed (+ from up to down).

    ``q = C rho0 P_up sqrt(T0/T) psi(P_down/P_up)``, ``psi = 1`` when choked
    (ratio <= b), else ``sqrt(1 - ((r - b)/(1 - b))^2)``.  Reverse flow when
    ``p_down > p_up``.
    """
    if p_up < p_down:
        return -iso6358_flow(conductance, p_down, p_up, b, rho0, t0, temperature)
    if p_up <= 0.0:
        return 0.0
    r = p_down / p_up
    psi = 1.0 if r <= b else math.sqrt(max(0.0, 1.0 - ((r - b) / (1.0 - b)) ** 2))
    return conductance * rho0 * p_up * math.sqrt(t0 / temperature) * psi


def openings(u: float, valve: ValveParams) -> tuple[float, float]:
    """Opening fractions ``(inlet, outlet)`` of a stage for input ``u`` (V)."""
    s = min(1.0, max(-1.0, u / valve.rated_input_V))
    eps = valve.null_leak_fraction
    return eps + (1.0 - eps) * 0.5 * (1.0 + s), eps + (1.0 - eps) * 0.5 * (1.0 - s)


def physical_flow(u: float, pressure: float, valve: ValveParams, supply_Pa: float,
                  exhaust_Pa: float, temperature_K: float) -> float:
    """Mass flow into a chamber at ``pressure`` (Pa) for stage input ``u`` (V), kg/s."""
    a_in, a_out = openings(u, valve)
    c = valve.sonic_conductance_m3_per_sPa
    b = valve.critical_pressure_ratio
    rho0, t0 = valve.reference_density_kg_per_m3, valve.reference_temperature_K
    q_in = iso6358_flow(a_in * c, supply_Pa, pressure, b, rho0, t0, temperature_K)
    q_out = iso6358_flow(a_out * c, pressure, exhaust_Pa, b, rho0, t0, temperature_K)
    return q_in - q_out


@dataclass(frozen=True)
class ValvePolynomial:
    """Eq. (4) in scaled variables.

    ``q(u, P) = sum_ij c[i, j] û^i P̂^j`` with ``û = u / u_scale_V`` and
    ``P̂ = (P - p_center_Pa) / p_halfwidth_Pa``.

    Attributes
    ----------
    degree_u, degree_p : int
        N and M of Eq. (4).
    u_scale_V, p_center_Pa, p_halfwidth_Pa : float
        Scalings (V, Pa, Pa).
    coefficients : tuple of float
        ``c[i, j]`` row-major, ``(N + 1) * (M + 1)`` values, kg/s.
    rated_input_V : float
        Saturation of the valve input, V.
    """

    degree_u: int
    degree_p: int
    u_scale_V: float
    p_center_Pa: float
    p_halfwidth_Pa: float
    coefficients: tuple[float, ...]
    rated_input_V: float

    def __post_init__(self) -> None:
        if self.degree_u < 0 or self.degree_p < 0:
            raise InvalidField("degree_u", "degrees must be >= 0")
        positive(self, "u_scale_V", "p_halfwidth_Pa", "rated_input_V")
        n = (self.degree_u + 1) * (self.degree_p + 1)
        if len(self.coefficients) != n:
            raise InvalidField("coefficients", f"needs {n} values for degrees "
                               f"({self.degree_u}, {self.degree_p}), got {len(self.coefficients)}")
        if not all(math.isfinite(c) for c in self.coefficients):
            raise InvalidField("coefficients", "must be finite")

    @property
    def matrix(self) -> np.ndarray:
        """``c[i, j]`` as an array of shape (N + 1, M + 1), kg/s."""
        return np.asarray(self.coefficients, dtype=float).reshape(self.degree_u + 1, self.degree_p + 1)

    def packed(self) -> np.ndarray:
        """Flat float64 array for the compiled kernel.

        Layout: ``[N, M, u_scale, p_center, p_halfwidth, c00, c01, ...]``.
        """
        head = [float(self.degree_u), float(self.degree_p), self.u_scale_V,
                self.p_center_Pa, self.p_halfwidth_Pa]
        return np.array(head + list(self.coefficients), dtype=np.float64)

    def __call__(self, u: np.ndarray | float, pressure: np.ndarray | float) -> np.ndarray | float:
        """Mass flow rate (kg/s) for input ``u`` (V) and chamber pressure (Pa)."""
        uh = np.asarray(u, dtype=float) / self.u_scale_V
        ph = (np.asarray(pressure, dtype=float) - self.p_center_Pa) / self.p_halfwidth_Pa
        c = self.matrix
        out = np.zeros(np.broadcast(uh, ph).shape)
        for i in range(self.degree_u, -1, -1):
            row = np.zeros_like(out)
            for j in range(self.degree_p, -1, -1):
                row = row * ph + c[i, j]
            out = out * uh + row
        return float(out) if out.ndim == 0 else out

    def derivatives(self, u: float, pressure: float) -> tuple[float, float]:
        """Analytic ``(dq/du, dq/dP)`` in kg/(s V) and kg/(s Pa)."""
        uh = u / self.u_scale_V
        ph = (pressure - self.p_center_Pa) / self.p_halfwidth_Pa
        c = self.matrix
        dq_du = 0.0
        dq_dp = 0.0
        for i in range(self.degree_u + 1):
            for j in range(self.degree_p + 1):
                if i > 0:
                    dq_du += c[i, j] * i * uh ** (i - 1) * ph ** j
                if j > 0:
                    dq_dp += c[i, j] * uh ** i * j * ph ** (j - 1)
        return float(dq_du / self.u_scale_V), float(dq_dp / self.p_halfwidth_Pa)

    def raw_coefficients(self) -> np.ndarray:
        """The ``a_ij`` of Eq. (4), ``q = sum a_ij u^i P^j`` with u in V, P in Pa.

        Returns an array of shape (N + 1, M + 1); ``a_ij`` has units
        kg/(s V^i Pa^j).  (Expanding the scaled form; evaluating it in raw
        form loses digits, which is why the scaled form is what is used.)
        """
        c = self.matrix
        n, m = self.degree_u, self.degree_p
        a = np.zeros_like(c)
        pc, pw = self.p_center_Pa, self.p_halfwidth_Pa
        for i in range(n + 1):
            for j in range(m + 1):
                # ((P - pc)/pw)^j = sum_q binom(j,q) P^q (-pc)^(j-q) / pw^j
                for q in range(j + 1):
                    a[i, q] += c[i, j] * math.comb(j, q) * (-pc) ** (j - q) / pw ** j / self.u_scale_V ** i
        return a


@dataclass(frozen=True)
class FitReport:
    """Result of :func:`fit_polynomial`.

    Attributes
    ----------
    polynomial : ValvePolynomial
    rms_error_kg_per_s, max_error_kg_per_s : float
        RMS and maximum absolute residual over the table, kg/s.
    max_flow_kg_per_s : float
        Largest ``|q|`` in the table, kg/s (to read the errors relative to it).
    n_samples : int
    """

    polynomial: ValvePolynomial
    rms_error_kg_per_s: float
    max_error_kg_per_s: float
    max_flow_kg_per_s: float
    n_samples: int


def design_matrix(u: np.ndarray, pressure: np.ndarray, degree_u: int, degree_p: int, u_scale_V: float,
                  p_center_Pa: float, p_halfwidth_Pa: float) -> np.ndarray:
    """The least-squares matrix of Eq. (4) in the scaled variables of :class:`ValvePolynomial`.

    One row per sample, one column per coefficient ``c_ij`` (row-major, ``i``
    the power of ``u / u_scale_V``, ``j`` of ``(P - p_center_Pa) / p_halfwidth_Pa``).
    Its condition number bounds how far rounding can move a fit: about
    ``cond * eps * max |c|`` per coefficient.
    """
    uh = np.asarray(u, dtype=float).ravel() / u_scale_V
    ph = (np.asarray(pressure, dtype=float).ravel() - p_center_Pa) / p_halfwidth_Pa
    return np.stack([uh ** i * ph ** j for i in range(degree_u + 1) for j in range(degree_p + 1)], axis=1)


POINTS_U = 41
"""Inputs of the characterization grid, -rated..+rated (:func:`characterization_table`)."""
POINTS_P = 43
"""Pressures of the characterization grid, P_e..P_s."""


def characterization_table(valve: ValveParams, plant: CylinderParams, points_u: int = POINTS_U,
                           points_p: int = POINTS_P) -> np.ndarray:
    """:func:`physical_flow` on a regular grid over the rated input and ``[P_e, P_s]`` of ``plant``
    (a :class:`pneu_sim.model.plant.CylinderParams`), like the paper's global characterization (Fig. 2):
    rows ``(u_V, P_Pa, q_kg_per_s)``."""
    us = np.linspace(-valve.rated_input_V, valve.rated_input_V, points_u)
    ps = np.linspace(plant.exhaust_pressure_Pa, plant.supply_pressure_Pa, points_p)
    rows = [(u, p, physical_flow(u, p, valve, plant.supply_pressure_Pa, plant.exhaust_pressure_Pa,
                                 plant.temperature_K)) for u in us for p in ps]
    return np.array(rows)


def fit_polynomial(u: np.ndarray, pressure: np.ndarray, q: np.ndarray, *, degree_u: int = 3,
                   degree_p: int = 3, rated_input_V: float | None = None) -> FitReport:
    """Least-squares fit of Eq. (4) to samples ``(u_k, P_k, q_k)``.

    Parameters
    ----------
    u : array_like
        Inputs, V.
    pressure : array_like
        Chamber pressures, Pa (absolute).
    q : array_like
        Measured mass flow rates into the chamber, kg/s.
    degree_u, degree_p : int
        N and M of Eq. (4) (paper: 3 and 3).
    rated_input_V : float, optional
        Valve saturation; default ``max |u|`` of the table.

    Raises
    ------
    ValueError
        If the arrays differ in length, hold non-finite values, or the table
        has too few distinct points to determine the coefficients.
    """
    u = np.asarray(u, dtype=float).ravel()
    pressure = np.asarray(pressure, dtype=float).ravel()
    q = np.asarray(q, dtype=float).ravel()
    if not (u.shape == pressure.shape == q.shape):
        raise ValueError("u, P and q must have the same length")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(pressure)) and np.all(np.isfinite(q))):
        raise ValueError("table holds non-finite values")
    n_coef = (degree_u + 1) * (degree_p + 1)
    if len(np.unique(u)) <= degree_u or len(np.unique(pressure)) <= degree_p or u.size < n_coef:
        raise ValueError(f"table too small for degrees ({degree_u}, {degree_p}): "
                         f"need > {degree_u} distinct u, > {degree_p} distinct P, >= {n_coef} rows")
    u_scale = float(np.max(np.abs(u)))
    if u_scale == 0.0:
        raise ValueError("all inputs u are zero")
    p_lo, p_hi = float(pressure.min()), float(pressure.max())
    p_center, p_half = 0.5 * (p_lo + p_hi), 0.5 * (p_hi - p_lo)
    design = design_matrix(u, pressure, degree_u, degree_p, u_scale, p_center, p_half)
    coef, *_ = np.linalg.lstsq(design, q, rcond=None)
    poly = ValvePolynomial(degree_u, degree_p, u_scale, p_center, p_half,
                           tuple(float(c) for c in coef),
                           float(rated_input_V) if rated_input_V is not None else u_scale)
    resid = design @ coef - q
    return FitReport(poly, float(np.sqrt(np.mean(resid ** 2))), float(np.max(np.abs(resid))),
                     float(np.max(np.abs(q))), int(q.size))


def balance_pressure(flow: Callable[[float, float], Any], u: float, p_lo: float, p_hi: float) -> float:
    """Pressure (Pa) in ``[p_lo, p_hi]`` at which ``flow(u, P) = 0`` (bisection-safe Brent).

    :func:`pneu_sim.base.roots.brentq` gives the same float as ``scipy.optimize.brentq``
    without importing SciPy (which cost most of the model's loading time).
    """
    from pneu_sim.base.roots import brentq

    f_lo, f_hi = flow(u, p_lo), flow(u, p_hi)
    if f_lo * f_hi > 0:
        raise ValueError(f"no zero of q({u} V, P) in [{p_lo}, {p_hi}] Pa")
    return float(brentq(lambda p: flow(u, p), p_lo, p_hi, xtol=1e-9, rtol=1e-14))
