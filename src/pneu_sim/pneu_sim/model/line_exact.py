"""Exact laminar transmission-line solution of a rigid hose: the reference for :mod:`pneu_sim.model.lines`.

Small-amplitude (acoustic) waves in a rigid circular tube of radius ``R``
filled with a perfect gas at rest at mean pressure ``p``, with the viscous
and the thermal boundary layers solved exactly in the radius (Bessel
functions) and the pressure uniform over a cross-section: the
"low reduced frequency" solution of Zwikker and Kosten (Sound Absorbing
Materials, 1949), the same as Iberall (1950), Nichols (1962) and Brown
(F. T. Brown, "The transient response of fluid lines", ASME J. Basic Eng.
84, 547-553, 1962); Tijdeman ("On the propagation of sound waves in
cylindrical tubes", J. Sound Vib. 39(1), 1-33, 1975) shows that it covers
all analytical solutions whose reduced frequency ``omega R / c`` is small
(here < 0.02 up to 500 Hz); Stecki and Davis ("Fluid transmission lines -
distributed parameter models", Proc. IMechE A 200, 1986) review it.  No
mean flow, no wall elasticity, no heat capacity of the wall beyond holding
it at the mean temperature.

Per unit length, for the pressure ``p(x)`` (Pa) and the *mass* flow ``q(x)``
(kg/s) of :mod:`pneu_sim.model.lines`, in the Laplace variable ``s`` (1/s)::

    -dp/dx = Z(s) q,   Z(s) = (s / A) / (1 - G(s R^2 / nu))            Pa s / (kg m)
    -dq/dx = Y(s) p,   Y(s) = (A s / (gamma r T)) (1 + (gamma - 1) G(s R^2 Pr / nu))
                                                                       kg / (Pa s m)

    G(z^2) = 2 I1(z) / (z I0(z)) = 2 J1(x) / (x J0(x)),  x = j z,

with ``A = pi R^2``, ``nu = mu / rho`` the kinematic viscosity at the mean
density ``rho = p / (r T)`` and ``Pr`` the Prandtl number.  ``G`` is a
function of ``z^2`` alone (``I0``, ``I1 / z`` are even), so ``Z`` and ``Y``
are meromorphic in ``s``: no branch cut, the modes are plain roots.
Limits: at low frequency ``Z -> 8 nu / (A R^2) + (4/3) s / A`` (Poiseuille
resistance, 4/3 of the plug-flow inertance) and ``Y -> A s / (r T)``
(isothermal compliance); at high frequency ``Z -> s / A``,
``Y -> A s / (gamma r T)`` (lossless, adiabatic, ``c = sqrt(gamma r T)``).
The volume-flow impedance of the literature is ``rho Z`` (Poiseuille
``8 mu / (pi R^4)``) and its admittance ``Y / rho``.

Propagation operator ``Gamma = sqrt(Z Y)`` (1/m) and characteristic impedance
``Z_c = sqrt(Z / Y)`` (Pa s / kg; ``c / A`` when lossless).  A line of length
``L`` is the two-port::

    [p_0]   [cosh(Gamma L)        Z_c sinh(Gamma L)] [p_L]
    [q_0] = [sinh(Gamma L) / Z_c  cosh(Gamma L)    ] [q_L]

(``q_L`` leaves the line at ``x = L``).  Blocked far end: ``p_L / p_0 = 1 /
cosh(Gamma L)``, modes ``Gamma L = j (k - 1/2) pi``; open far end (``p_L``
held): ``q_L / p_0 = 1 / (Z_c sinh(Gamma L))``, modes ``Gamma L = j k pi``;
a volume ``V`` at the far end (``q_L = s V p_L / (kappa r T)``):
``p_L / p_0 = 1 / (cosh(Gamma L) + Z_c (s V / (kappa r T)) sinh(Gamma L))``.

Modes are described by their pole ``s_k = -sigma_k + j omega_d``:
natural frequency ``f_n = |s_k| / (2 pi)``, damping ratio
``zeta = sigma_k / |s_k|``, decay rate ``sigma_k`` (1/s), damped frequency
``omega_d / (2 pi)``.

Everything here is plain numpy/scipy for validation and studies; nothing
is used by the kernel.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.special import ive

from pneu_sim.model.lines import LineGas, LineParams
from pneu_sim.model.plant import CylinderParams

GAMMA_AIR = 1.4
"""Ratio of specific heats of air, dimensionless: 7/5 of a diatomic ideal gas; the 1 atm air table
of Cengel and Ghajar (Heat and Mass Transfer, Table A-15) gives c_p = 1007 J/(kg K) at 20 degC,
and c_p / (c_p - r) = 1007 / 720 = 1.40."""
PRANDTL_AIR = 0.71
"""Prandtl number of air at 20 degC, dimensionless (nearly independent of pressure): the
correlations of Poling, Prausnitz and O'Connell (The Properties of Gases and Liquids, 5th ed.,
2001) for mu, k and c_p give c_p mu / k = 1006 * 1.821e-5 / 0.02560 = 0.716 at 293.15 K;
Cengel and Ghajar, Table A-15, give 0.7309 at 20 degC.  0.71 to 0.73 moves the first
blocked mode of the 5 m hose by < 0.1 % and its decay rate by < 0.4 %."""

_SERIES_LIMIT = 1.0
"""|z| below which ``1 - G`` and ``G`` are summed from their power series (no cancellation)."""
_SERIES_TERMS = 16
"""Terms of that series: the 16th is below 1e-26 of the first for |z| <= 1."""

End = Literal["blocked", "open"]


@dataclass(frozen=True)
class TubeAir:
    """A rigid hose full of air at rest at a mean pressure: what the exact solution needs.

    Attributes
    ----------
    length_m : float
        L, m.
    inner_diameter_m : float
        d = 2 R, m.
    mean_pressure_Pa : float
        p, absolute mean pressure, Pa.
    gas_constant_J_per_kgK : float
        r, J/(kg K).
    temperature_K : float
        T (gas and wall), K.
    dynamic_viscosity_Pa_s : float
        mu, Pa s.
    gamma : float
        Ratio of specific heats, dimensionless (default :data:`GAMMA_AIR`).
    prandtl : float
        Prandtl number, dimensionless (default :data:`PRANDTL_AIR`).
    """

    length_m: float
    inner_diameter_m: float
    mean_pressure_Pa: float
    gas_constant_J_per_kgK: float
    temperature_K: float
    dynamic_viscosity_Pa_s: float
    gamma: float = GAMMA_AIR
    prandtl: float = PRANDTL_AIR

    def __post_init__(self) -> None:
        for name in ("length_m", "inner_diameter_m", "mean_pressure_Pa", "gas_constant_J_per_kgK",
                     "temperature_K", "dynamic_viscosity_Pa_s", "prandtl"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be finite and > 0, got {value!r}")
        if not self.gamma > 1.0:
            raise ValueError(f"gamma must exceed 1, got {self.gamma!r}")

    @classmethod
    def from_params(cls, line: LineParams, gas: LineGas, cylinder: CylinderParams,
                    mean_pressure_Pa: float, *, gamma: float = GAMMA_AIR,
                    prandtl: float = PRANDTL_AIR) -> TubeAir:
        """The project's hose (``L``, ``d``), gas (``mu``; its ``k_L`` is not used) and ``r``, ``T``."""
        return cls(line.length_m, line.inner_diameter_m, mean_pressure_Pa, cylinder.gas_constant_J_per_kgK,
                   cylinder.temperature_K, gas.dynamic_viscosity_Pa_s, gamma, prandtl)

    @property
    def radius_m(self) -> float:
        """R, m."""
        return 0.5 * self.inner_diameter_m

    @property
    def area_m2(self) -> float:
        """A = pi R^2, m^2."""
        return math.pi * self.radius_m ** 2

    @property
    def rT_J_per_kg(self) -> float:
        """r T, J/kg (the isothermal wave speed squared, m^2/s^2)."""
        return self.gas_constant_J_per_kgK * self.temperature_K

    @property
    def density_kg_per_m3(self) -> float:
        """rho = p / (r T), kg/m^3."""
        return self.mean_pressure_Pa / self.rT_J_per_kg

    @property
    def kinematic_viscosity_m2_per_s(self) -> float:
        """nu = mu / rho, m^2/s."""
        return self.dynamic_viscosity_Pa_s / self.density_kg_per_m3

    @property
    def viscous_rate_per_s(self) -> float:
        """nu / R^2, 1/s: the scale of the dimensionless frequency ``omega R^2 / nu``."""
        return self.kinematic_viscosity_m2_per_s / self.radius_m ** 2

    @property
    def adiabatic_wave_speed_m_per_s(self) -> float:
        """sqrt(gamma r T), m/s: the high-frequency limit."""
        return math.sqrt(self.gamma * self.rT_J_per_kg)

    @property
    def isothermal_wave_speed_m_per_s(self) -> float:
        """sqrt(r T), m/s."""
        return math.sqrt(self.rT_J_per_kg)

    @property
    def poiseuille_resistance_per_m(self) -> float:
        """8 mu / (pi R^4) / rho = 8 nu / (A R^2): Z(0) for the mass flow, Pa s / (kg m)."""
        return 8.0 * self.viscous_rate_per_s / self.area_m2


@dataclass(frozen=True)
class Mode:
    """One mode of a line: a complex pole of its transfer function.

    Attributes
    ----------
    index : int
        k = 1, 2, ...
    pole_per_s : complex
        s_k, 1/s (upper half plane; its conjugate is a pole too).
    """

    index: int
    pole_per_s: complex

    @property
    def natural_frequency_Hz(self) -> float:
        """f_n = |s_k| / (2 pi), Hz."""
        return abs(self.pole_per_s) / (2.0 * math.pi)

    @property
    def damped_frequency_Hz(self) -> float:
        """Im(s_k) / (2 pi), Hz: the ringing frequency."""
        return self.pole_per_s.imag / (2.0 * math.pi)

    @property
    def decay_rate_per_s(self) -> float:
        """sigma_k = -Re(s_k), 1/s."""
        return -self.pole_per_s.real

    @property
    def damping_ratio(self) -> float:
        """zeta = -Re(s_k) / |s_k|, dimensionless."""
        return -self.pole_per_s.real / abs(self.pole_per_s)


# --------------------------------------------------------------------------
# Boundary-layer functions
# --------------------------------------------------------------------------

def _one_minus_g_series(w: np.ndarray) -> np.ndarray:
    """1 - G with ``w = z^2 / 4``: sum k w^k / ((k+1) k!^2) over I0's sum w^k / k!^2 (|z| <= 1)."""
    num = np.zeros_like(w)
    den = np.zeros_like(w)
    term = np.ones_like(w)  # w^k / k!^2
    for k in range(_SERIES_TERMS):
        den += term
        num += term * (k / (k + 1.0))
        term = term * w / ((k + 1.0) ** 2)
    return num / den


def wall_function(z2: complex | np.ndarray) -> complex | np.ndarray:
    """G(z^2) = 2 I1(z) / (z I0(z)), dimensionless; 1 at 0, ~ 2 / z for large z.

    Parameters
    ----------
    z2 : complex or array
        z^2 = s R^2 / nu (viscous) or s R^2 Pr / nu (thermal), dimensionless.
    """
    return 1.0 - one_minus_wall_function(z2)


def one_minus_wall_function(z2: complex | np.ndarray) -> complex | np.ndarray:
    """1 - G(z^2), dimensionless, accurate also where G is close to 1 (``z^2 / 8`` at small z)."""
    arr = np.asarray(z2, dtype=complex)
    small = np.abs(arr) <= _SERIES_LIMIT ** 2
    z = np.sqrt(np.where(small, 4.0, arr))
    out = np.where(small, _one_minus_g_series(np.where(small, arr, 0.0) / 4.0),
                   1.0 - 2.0 * ive(1, z) / (z * ive(0, z)))
    return complex(out) if out.ndim == 0 else out


# --------------------------------------------------------------------------
# Line constants
# --------------------------------------------------------------------------

def series_impedance_per_m(s: complex | np.ndarray, tube: TubeAir) -> complex | np.ndarray:
    """Z(s) = (s / A) / (1 - G(s R^2 / nu)): pressure gradient per mass flow, Pa s / (kg m).

    ``rho Z`` is the usual volume-flow impedance, Pa s / m^4.  At ``s = 0``
    it is the Poiseuille resistance (:attr:`TubeAir.poiseuille_resistance_per_m`).
    """
    s = np.asarray(s, dtype=complex)
    z2 = s * tube.radius_m ** 2 / tube.kinematic_viscosity_m2_per_s
    small = np.abs(z2) < 1e-30
    one_minus = np.asarray(one_minus_wall_function(np.where(small, 1.0, z2)))
    # s / (1 - G) -> 8 nu / R^2 as s -> 0
    ratio = np.where(small, 8.0 * tube.viscous_rate_per_s, s / np.where(small, 1.0, one_minus))
    out = ratio / tube.area_m2
    return complex(out) if out.ndim == 0 else out


def shunt_admittance_per_m(s: complex | np.ndarray, tube: TubeAir) -> complex | np.ndarray:
    """Y(s) = (A s / (gamma r T)) (1 + (gamma - 1) G(s R^2 Pr / nu)): mass-flow loss per pressure, kg/(Pa s m).

    Isothermal (``A s / (r T)``) at low frequency, adiabatic (``A s / (gamma r T)``) at high.
    """
    s = np.asarray(s, dtype=complex)
    z2 = s * tube.radius_m ** 2 * tube.prandtl / tube.kinematic_viscosity_m2_per_s
    g = np.asarray(wall_function(z2))
    out = tube.area_m2 * s / (tube.gamma * tube.rT_J_per_kg) * (1.0 + (tube.gamma - 1.0) * g)
    return complex(out) if out.ndim == 0 else out


def propagation_per_m(s: complex | np.ndarray, tube: TubeAir) -> complex | np.ndarray:
    """Gamma(s) = sqrt(Z Y), 1/m: the branch that continues ``s / c`` (``Re(Gamma conj(s)) >= 0``).

    On the imaginary axis that is the decaying wave, ``Re Gamma >= 0``
    (attenuation) and ``Im Gamma >= 0`` for ``omega > 0``; off it (at a pole)
    it keeps ``Gamma(s_k) L = j theta_k`` with ``theta_k > 0`` for ``Im s_k > 0``.
    """
    s = np.asarray(s, dtype=complex)
    g = np.sqrt(np.asarray(series_impedance_per_m(s, tube)) * np.asarray(shunt_admittance_per_m(s, tube)))
    g = np.where(np.real(g * np.conj(s)) < 0.0, -g, g)
    return complex(g) if np.ndim(g) == 0 else g


def characteristic_impedance(s: complex | np.ndarray, tube: TubeAir) -> complex | np.ndarray:
    """Z_c(s) = Z / Gamma = sqrt(Z / Y), Pa s / kg (``c / A`` for a lossless line)."""
    out = np.asarray(series_impedance_per_m(s, tube)) / np.asarray(propagation_per_m(s, tube))
    return complex(out) if out.ndim == 0 else out


def attenuation_per_m(frequency_Hz: float | np.ndarray, tube: TubeAir) -> float | np.ndarray:
    """Re Gamma(j omega): amplitude attenuation of a travelling wave, 1/m (Np/m)."""
    g = np.asarray(propagation_per_m(2j * np.pi * np.asarray(frequency_Hz, dtype=float), tube))
    return float(g.real) if g.ndim == 0 else g.real


def phase_velocity_m_per_s(frequency_Hz: float | np.ndarray, tube: TubeAir) -> float | np.ndarray:
    """omega / Im Gamma(j omega): phase velocity of a travelling wave, m/s."""
    f = np.asarray(frequency_Hz, dtype=float)
    g = np.asarray(propagation_per_m(2j * np.pi * f, tube))
    out = 2.0 * np.pi * f / g.imag
    return float(out) if out.ndim == 0 else out


# --------------------------------------------------------------------------
# Two-port and transfer functions
# --------------------------------------------------------------------------

def transmission_matrix(s: complex, tube: TubeAir) -> np.ndarray:
    """[[cosh, Z_c sinh], [sinh / Z_c, cosh]] of ``Gamma L``: ``(p_0, q_0) = M (p_L, q_L)``; SI (Pa, kg/s)."""
    gl = complex(propagation_per_m(s, tube)) * tube.length_m
    zc = complex(characteristic_impedance(s, tube))
    ch, sh = cmath.cosh(gl), cmath.sinh(gl)
    return np.array([[ch, zc * sh], [sh / zc, ch]], dtype=complex)


def _parts(s: complex | np.ndarray, tube: TubeAir) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(s, Gamma L, Z L) as arrays; ``Z_c = Z L / (Gamma L)`` (infinite at s = 0, so never formed there)."""
    s = np.asarray(s, dtype=complex)
    z = np.asarray(series_impedance_per_m(s, tube))
    gamma = np.asarray(propagation_per_m(s, tube))
    return s, gamma * tube.length_m, z * tube.length_m


def _sinhc(x: np.ndarray) -> np.ndarray:
    """sinh(x) / x, 1 at 0."""
    small = np.abs(x) < 1e-6
    return np.where(small, 1.0 + x * x / 6.0, np.sinh(x) / np.where(small, 1.0, x))


def _tanhc(x: np.ndarray) -> np.ndarray:
    """tanh(x) / x, 1 at 0."""
    small = np.abs(x) < 1e-6
    return np.where(small, 1.0 - x * x / 3.0, np.tanh(x) / np.where(small, 1.0, x))


def _out(x: np.ndarray) -> complex | np.ndarray:
    return complex(x) if np.ndim(x) == 0 else x


def blocked_pressure_ratio(s: complex | np.ndarray, tube: TubeAir) -> complex | np.ndarray:
    """p_L / p_0 = 1 / cosh(Gamma L): far-end pressure of a blocked line driven in pressure, dimensionless."""
    _, gl, _ = _parts(s, tube)
    return _out(1.0 / np.cosh(gl))


def blocked_input_admittance(s: complex | np.ndarray, tube: TubeAir) -> complex | np.ndarray:
    """q_0 / p_0 = tanh(Gamma L) / Z_c of a blocked line, kg / (Pa s); 0 at s = 0."""
    _, gl, zl = _parts(s, tube)
    # tanh(GL) / Z_c = (GL)^2 tanhc(GL) / (Z L)
    return _out(gl * gl * _tanhc(gl) / zl)


def open_flow_ratio(s: complex | np.ndarray, tube: TubeAir) -> complex | np.ndarray:
    """q_L / p_0 = 1 / (Z_c sinh(Gamma L)): flow out of the open (pressure-held) far end per input pressure, kg / (Pa s).

    At ``s = 0``: ``1 / (Z(0) L)``, the Poiseuille conductance of the whole line.
    """
    _, gl, zl = _parts(s, tube)
    return _out(1.0 / (zl * _sinhc(gl)))


def volume_pressure_ratio(s: complex | np.ndarray, tube: TubeAir, volume_m3: float,
                          polytropic_index: float) -> complex | np.ndarray:
    """p_L / p_0 of a line closed by a rigid volume (a chamber, piston held), dimensionless.

    ``1 / (cosh(Gamma L) + Z_c C s sinh(Gamma L))`` with the chamber's
    capacitance ``C = V / (kappa r T)`` (kg/Pa), ``kappa`` its polytropic
    index (the cylinder's ``k``); ``volume_m3 = 0`` is the blocked line.
    """
    s, gl, zl = _parts(s, tube)
    cap = volume_m3 / (polytropic_index * tube.rT_J_per_kg)
    # Z_c sinh(GL) = Z L sinhc(GL)
    return _out(1.0 / (np.cosh(gl) + zl * _sinhc(gl) * cap * s))


def frequency_response(frequency_Hz: np.ndarray, tube: TubeAir, end: End = "blocked") -> np.ndarray:
    """The line's transfer function on a frequency grid (Hz), at ``s = j 2 pi f``.

    ``end = "blocked"``: ``p_L / p_0`` (dimensionless); ``"open"``:
    ``q_L / p_0`` (kg / (Pa s)).
    """
    s = 2j * np.pi * np.asarray(frequency_Hz, dtype=float)
    if end == "blocked":
        return np.asarray(blocked_pressure_ratio(s, tube))
    if end == "open":
        return np.asarray(open_flow_ratio(s, tube))
    raise ValueError(f"end must be 'blocked' or 'open', got {end!r}")


# --------------------------------------------------------------------------
# Modes
# --------------------------------------------------------------------------

def _newton(f, s0: complex, scale: float) -> complex:
    """Secant iteration on an analytic f, complex s; raises if it does not converge."""
    s1 = s0 * (1.0 + 1e-4) + 1e-4j * scale
    f0, f1 = f(s0), f(s1)
    for _ in range(100):
        if f1 == f0:
            break
        s2 = s1 - f1 * (s1 - s0) / (f1 - f0)
        s0, f0 = s1, f1
        s1, f1 = s2, f(s2)
        if abs(s1 - s0) <= 1e-13 * scale:
            return s1
    if abs(s1 - s0) <= 1e-9 * scale:
        return s1
    raise RuntimeError(f"mode search did not converge near s = {s0}")


def modes(tube: TubeAir, end: End = "blocked", count: int = 3) -> tuple[Mode, ...]:
    """The first ``count`` modes of a line driven in pressure at ``x = 0``.

    ``end = "blocked"``: the zeros of ``cosh(Gamma L)``, ``Gamma L = j (k - 1/2) pi``;
    ``"open"`` (far-end pressure held): the zeros of ``sinh(Gamma L)``,
    ``Gamma L = j k pi``.  Each is the root of ``Z(s) Y(s) L^2 + theta_k^2``
    in the upper half plane, found by the secant method from
    ``s = j theta_k c_m / L`` (``c_m`` the mean of the isothermal and
    adiabatic wave speeds).

    Raises
    ------
    RuntimeError
        If a root is not found (e.g. an overdamped first mode).
    """
    if end not in ("blocked", "open"):
        raise ValueError(f"end must be 'blocked' or 'open', got {end!r}")
    c_m = 0.5 * (tube.adiabatic_wave_speed_m_per_s + tube.isothermal_wave_speed_m_per_s)
    out = []
    for k in range(1, count + 1):
        theta = (k - 0.5) * math.pi if end == "blocked" else k * math.pi
        scale = theta * tube.adiabatic_wave_speed_m_per_s / tube.length_m
        lsq = tube.length_m ** 2

        def f(s: complex, theta: float = theta, lsq: float = lsq) -> complex:
            return (complex(series_impedance_per_m(s, tube)) * complex(shunt_admittance_per_m(s, tube)) * lsq
                    + theta * theta) / (theta * theta)

        s0 = 1j * theta * c_m / tube.length_m - 0.1 * scale
        root = _newton(f, s0, scale)
        if root.imag <= 0.0:
            raise RuntimeError(f"mode {k} of the {end} line is not oscillatory (s = {root})")
        out.append(Mode(k, complex(root)))
    return tuple(out)


def volume_modes(tube: TubeAir, volume_m3: float, polytropic_index: float, count: int = 3) -> tuple[Mode, ...]:
    """The first ``count`` modes of a line closed by a rigid volume (:func:`volume_pressure_ratio`).

    Roots of ``cosh(Gamma L) + Z_c C s sinh(Gamma L)``, started from the
    lossless adiabatic ones, ``s = j c theta / L`` with
    ``theta tan(theta) = A L / (c^2 C)``, ``theta in ((k - 1) pi, (k - 1/2) pi)``.
    """
    from scipy.optimize import brentq

    c = tube.adiabatic_wave_speed_m_per_s
    cap = volume_m3 / (polytropic_index * tube.rT_J_per_kg)
    out = []
    for k in range(1, count + 1):
        if cap == 0.0:
            theta = (k - 0.5) * math.pi
        else:
            rhs = tube.area_m2 * tube.length_m / (c * c * cap)
            lo = (k - 1) * math.pi + 1e-12
            hi = (k - 0.5) * math.pi - 1e-12
            theta = brentq(lambda th, rhs=rhs: th * math.tan(th) - rhs, lo, hi, xtol=1e-14)
        scale = theta * c / tube.length_m

        def f(s: complex) -> complex:
            return 1.0 / complex(volume_pressure_ratio(s, tube, volume_m3, polytropic_index))

        root = _newton(f, 0.9j * scale - 0.1 * scale, scale)
        if root.imag <= 0.0:
            raise RuntimeError(f"mode {k} of the volume-closed line is not oscillatory (s = {root})")
        out.append(Mode(k, complex(root)))
    return tuple(out)
