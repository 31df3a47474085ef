"""Pneumatic transmission line (hose) between a valve port and a cylinder chamber.

On the MRI rig the servovalves stay outside the scanner room and drive the
cylinder through hoses several metres long (Yang, Tan, McMillan, Gullapalli,
Desai, "Design and control of a 1-DOF MRI compatible pneumatically actuated
robot with long transmission lines", IEEE/ASME Trans. Mechatronics 16(6),
1040-1048, 2011, PMC3205926).  A hose delays and filters what the valve does:
a pressure wave needs ``L / c`` to reach the chamber, the line rings at its
quarter-wave frequency ``c / (4 L)`` when the chamber end is (nearly)
closed, and its volume adds to the chamber's.

Model
-----
One-dimensional acoustic (small Mach number) flow in a rigid tube of length
``L`` and inner diameter ``d`` (area ``A = pi d^2 / 4``), written for the
pressure ``p(x, t)`` and the mass flow ``q(x, t)``::

    dp/dt = -(c^2 / A) dq/dx
    dq/dt = -A dp/dx - R(p, q) q,      R = 32 mu r T phi(Re) / (p d^2)

with ``c^2 = k_L r T`` (``k_L`` the line's polytropic index, see
:class:`LineGas`), ``32 mu / d^2`` the Hagen-Poiseuille resistance per unit
length (laminar, ``phi = 1``) and the Blasius correction
``phi = max(1, 0.3164 Re^(3/4) / 64)`` above ``Re ~ 1.2e3`` (the two laws
meet there, so ``R`` stays continuous), as in the line of Richer and
Hurmuzlu ("A high performance pneumatic force actuator system: Part I -
nonlinear mathematical model", ASME J. Dyn. Syst. Meas. Control 122(3),
416-425, 2000) and the telegraph equation of Yang et al. (2011).  The
convective term is dropped (``u / c < 0.15`` at the valve's largest flow in
a 4 mm hose).

Frequency-dependent losses (``losses: frequency-dependent``, the default of
``params/lines.yaml``).  Quasi-steady friction and a fixed ``k_L`` miss what
the boundary layers do at the line's resonances (Womersley number ~ 10 at
30 Hz in a 4 mm hose): against the exact laminar line
(:mod:`pneu_sim.model.line_exact`) the first mode of a 5 m hose is 9-18 % too
high and 1.8-3.4x too little damped, and heat exchange with the wall (about
30 % of the damping) makes slow filling isothermal.  The line then has five
states per segment.  The node states are masses, ``sigma_j = r T m_j / (A dx)``
(the isothermal-equivalent pressure), so every node conserves mass exactly;
each node has one heat-exchange state ``theta_j`` and each link two
wall-friction states ``w1_i``, ``w2_i``; with ``a_v = mu r T / (p R^2)``
(``nu / R^2`` at the link's mean pressure) and ``x = sqrt(a_v)``::

    dsigma_j/dt = r T / (A dx) (q_{j-1} - q_j)                      node j (twice at node 0)
    dtheta_j/dt = mu (sigma_j - theta_j)
    pi_j = gamma sigma_j - (gamma - 1) theta_j                      (adiabatic fast, isothermal slow)
    p_j = 7/6 pi_j - 1/12 (pi_{j-1} + pi_{j+1})                    (p_0 = 7/6 pi_0 - 1/6 pi_1; pi_N = P)
    (1 + kappa) dq_i/dt = (A / dx)(p_i - p_{i+1}) - 8 a_v phi q_i - g_1 (q_i - w1_i) - g_2 (q_i - w2_i)
    dw_k,i/dt = lambda_k (q_i - w_k,i),   g_k = x (u_k + v_k x),   kappa = x (u_3 + v_3 x)

(``gamma = k_L``).  At steady state ``w = q`` (Poiseuille) and ``theta = sigma``
(isothermal compliance ``A dx / (r T)``); at high frequency the adiabatic line
with the boundary layer's added inertance ``kappa`` and resistance ``g_1 + g_2``.
Each ``g_k s / (s + lambda_k)`` is positive real while ``g_k > 0`` (and
``kappa > 0``), so the losses only dissipate: that holds for ``a_v`` below 160 1/s,
every pressure above 0.1 bar in a 4 mm hose, and :func:`pack_line` refuses a
hose where a weight would turn negative at its lowest pressure.  The rates ``lambda_1``, ``lambda_2``
and ``mu`` are fixed in 1/s and the weights change with the local pressure
(:data:`FRICTION_RATES_PER_S`, :data:`FRICTION_WEIGHTS`,
:data:`INERTANCE_WEIGHT`, :data:`HEAT_RATE_PER_S`): fitted by
``scripts/fit_line_losses.py`` to the exact line's blocked response, 2-10 m x
4 mm, 1-5 bar, 1-200 Hz.  The kernel's model meets it within 3.9 % in
amplitude, and the first three modes (blocked and open) within 1.4 % in
frequency and 5.2 % in decay rate (tests/pneu_sim/test_sim_line_losses.py).
In the delayed loop's band (0.1-5 Hz, below the first mode) the input
admittance ``q_0 / p_0`` is within 11.9 % (the quasi-steady model: 16.5 %): a
fixed heat-exchange rate cannot follow the thermal boundary layer's
transition, whose frequency falls as the pressure rises.
A narrower bore gets the rates times ``(4 mm / d)^2`` with the weights scaled
to keep its response in ``s R^2 / nu`` (2.5 and 3 mm: within 5.8 and 6.6 %); a
wider one keeps the fitted rates (5 mm: 9.9 %; 6 mm: 16.8 %, 8 mm: 28 %, not
fitted for).

The links see the node pressures through a three-point capacitance
correction, ``p = (I - E) pi`` with ``I + E`` the mean of the lumped and the
consistent (linear finite-element) capacitance, ``[1/12, 5/6, 1/12]``, and
``I - E`` its inverse to first order: the ladder's phase error becomes fourth
order in ``dx`` (lumped alone, its dispersion put the blocked response 11-24 %
off near 200 Hz, which loss states fitted at every pressure could only partly
offset: 20.4 % before this model).  In the capacitance-weighted inner product
(half weight at node 0) ``I - E`` is symmetric.  It makes the cell-to-cell mode
``sqrt(4/3)`` faster, so :func:`auto_segments` takes 13 % fewer segments for
the same RK4 limit (50 for 10 m at 0.5 ms, against 58).  The loss states relax
at up to about 1020 1/s in a 4 mm hose at 0.9 bar (:func:`loss_rate_per_s`);
:func:`pack_line` refuses a hose so narrow that RK4 could not integrate them
(the scaled rates grow as ``1 / d^2``).

Discretization: a segmented lumped line (the control-volume R-C-I model of
"A simplified lumped parameter model for pneumatic tubes", Math. Comput.
Model. Dyn. Syst. 23(5), 523-535, 2017, doi:10.1080/13873954.2017.1280512)
on a staggered grid: ``N`` equal reaches of length ``dx = L / N``, pressure
nodes at ``x_j = j dx`` (capacitance ``A dx / c^2``, half of it at the two
ends) and mass-flow links between them (inertance ``dx / A``, resistance
``R dx``).  Node 0 is the valve port (the valve's flow enters it, its
pressure is what the valve sees); node N is the chamber itself, which takes
the line's last half cell ``A dx / 2`` into its volume
(:func:`added_volume_m3`, scaled by ``k / k_L`` so that the chamber's
Eq. (1) gives it the capacitance of hose air); link ``N - 1`` delivers into
it::

    valve -> [p_0] -q_0-> [p_1] -q_1-> ... [p_{N-1}] -q_{N-1}-> chamber (P, V + A dx k / (2 k_L))

    dp_0/dt = 2 c^2 / (A dx) (q_valve - q_0)
    dp_i/dt =   c^2 / (A dx) (q_{i-1} - q_i),          0 < i < N
    dq_i/dt = A / dx (p_i - p_{i+1}) - R_i q_i,        p_N = P_chamber

N links of ``dx / c`` each give the wave travel time ``L / c`` exactly in the
low-frequency limit, the total volume and inertance are the hose's, and both
ends sit exactly at ``x = 0`` and ``x = L`` (second-order accurate in ``dx``).

Segment rule (:func:`auto_segments`): the explicit RK4 of the kernel is
stable for eigenvalues with ``|lambda| h <= 2.83`` on the imaginary axis.
The stiffest mode of the ladder is the cell-to-cell oscillation,
``|lambda| ~ 2 c / dx``, plus the last link ringing into the chamber at its
smallest volume (``V_0`` and the half cell).  The rule takes the largest
``N <= L / (c h)`` whose lossless linearized line + chamber has spectral radius
``<= RK4_SPECTRAL_MARGIN / h`` (2.0, a 30 % margin for the valve's
pressure-flow coupling and the friction's variation).  Friction only damps:
an underdamped pair keeps ``|lambda| = omega``.  With ``h = 0.5 ms`` and
``c = 343 m/s`` this is ``dx ~ c h ~ 0.17 m`` (5.8 segments per metre): 8
nodes per wavelength at the 250 Hz Nyquist frequency of the 500 Hz
controller (phase-speed error 2.6 % there, negligible at the line's first
resonances); with the capacitance correction of the frequency-dependent
losses ``dx ~ 0.2 m`` (5 per metre), its phase error fourth order.  A line shorter than about ``c h`` (its quarter wave above
500 Hz, beyond what the controller can see) gets ``N = 0``: no line dynamics,
its volume (:func:`added_volume_m3`, ``A L k / k_L``) is added to the
chamber's dead volume; that is also the "added volume" model the validation
compares with.
Length 0 is exactly "no line": no states, no added volume, the valve sees
the chamber pressure and the chamber receives the valve flow.

Kernel interface: :func:`port_pressure` (what the valve sees) and
:func:`line_rhs` on a packed parameter array (:func:`pack_line`) and a slice
``x[offset : offset + line_states]`` of the state (``[p_0 .. p_{N-1},
q_0 .. q_{N-1}]``; with frequency-dependent losses ``[sigma_0 .. sigma_{N-1},
q_0 .. q_{N-1}, w1_0 .. w1_{N-1}, w2_0 .. w2_{N-1}, theta_0 .. theta_{N-1}]``).
``line_rhs`` takes the valve's flow and the chamber pressure and returns the
port pressure and the mass flow into the chamber; the chamber's volume gains
``line[L_ADDED_VOLUME]``.  The references the model is checked against (its
analytic figures, the line simulated alone and linearized at rest, a
method-of-characteristics solution) serve only the tests and live with them
(``tests/pneu_sim/line_reference.py``); the exact laminar line is
:mod:`pneu_sim.model.line_exact`.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pneu_sim.base.jit import _jit
from pneu_sim.model.params import InvalidField, load_sections, non_negative, positive
from pneu_sim.model.plant import CylinderParams

RK4_SPECTRAL_MARGIN = 2.0
"""Largest ``|lambda| h`` :func:`auto_segments` allows (RK4's limit is 2.83 on the imaginary axis)."""
LAMINAR_FRICTION_CONSTANT = 64.0
"""Darcy friction factor of laminar pipe flow times Re (Hagen-Poiseuille), dimensionless."""
LAMINAR_RESISTANCE_CONSTANT = 32.0
"""Hagen-Poiseuille: pressure gradient ``32 mu u / d^2`` of laminar pipe flow, dimensionless."""
BLASIUS_COEFFICIENT = 0.3164
"""Blasius smooth-pipe friction factor ``f = 0.3164 Re^-1/4``, dimensionless."""
BLASIUS_EXPONENT = 0.75
"""Exponent of Re in the Blasius-to-laminar friction ratio."""
LAMINAR_REYNOLDS_BOUND = 1000.0
"""Re below which ``0.3164 Re^0.75 / 64 < 1`` (it reaches 1 at Re = 1198): the friction is Poiseuille's."""

FIT_DIAMETER_M = 4.0e-3
"""Inner diameter of the hoses the loss states were fitted for, m; a narrower bore ``d`` gets the rates times
``(FIT_DIAMETER_M / d)^2`` and its weights scaled to match (:func:`pack_line`), so that its response in
``s R^2 / nu`` is the fitted one's; a wider one keeps them (module docstring: the accuracy off 4 mm)."""
FIT_PRANDTL = 0.71
"""Prandtl number of the fit; another Pr scales the heat-exchange rate by ``FIT_PRANDTL / Pr`` (the exact line's
thermal response is a function of ``s R^2 Pr / nu``)."""
FRICTION_RATES_PER_S = (130.6, 893.4)
"""lambda_1, lambda_2: relaxation rates of the two wall-friction states of each link, 1/s (fixed: the same at
every pressure, module docstring)."""
FRICTION_WEIGHTS = ((19.14, 1.852), (60.65, -1.032))
"""(u_k, v_k) of the wall-friction weights ``g_k = x (u_k + v_k x)``, ``x = sqrt(a_v)``: u_k in s^-1/2, v_k
dimensionless (g_k in 1/s)."""
INERTANCE_WEIGHT = (0.03092, -0.00244)
"""(u, v) of the inertance increment ``kappa = x (u + v x)`` (dimensionless; u in s^1/2, v in s): the wall
shear's part that stays in phase with the acceleration up to 200 Hz (a friction state too fast to resolve)."""
HEAT_RATE_PER_S = 27.78
"""mu: relaxation rate of each node's heat-exchange state, 1/s.  Rates, weights and this were fitted (least
squares, then minimax) to the blocked-end pressure response of the exact laminar line
(:mod:`pneu_sim.model.line_exact`) of 2, 5 and 10 m x 4 mm hoses at 1, 2, 3 and 5 bar, 1-200 Hz, on the
segments the kernel uses (``scripts/fit_line_losses.py``)."""
LOWEST_PRESSURE_FRACTION = 0.9
"""The loss states' rates are checked against RK4's limit down to this fraction of the exhaust pressure (the
rates grow as 1/p; the valve's balance pressure at full negative input is 0.97 P_e)."""
LOSS_MODELS = ("frequency-dependent", "quasi-steady")
"""``lines.gas.losses``: the wall friction and heat exchange of the exact line, or steady Poiseuille friction
with a fixed polytropic index."""

# Packed parameter layout (see pack_line).
(L_SEGMENTS, L_C2, L_AREA, L_DX, L_FRICTION, L_REYNOLDS, L_TURBULENT, L_ADDED_VOLUME, L_UNSTEADY, L_RATE_1,
 L_RATE_2, L_HEAT_RATE, L_GAMMA_MINUS_1, L_U1, L_V1, L_U2, L_V2, L_KAPPA_U, L_KAPPA_V) = range(19)
LINE_PACK_SIZE = 19
CORRECTION_SELF = 7.0 / 6.0
"""Weight of a node's own value in its pressure (the three-point capacitance correction, module docstring)."""
CORRECTION_NEIGHBOUR = 1.0 / 12.0
"""Weight of each neighbour's value (twice it at the valve end's half cell, whose mirror image is node 1)."""


@dataclass(frozen=True)
class LineGas:
    """Gas properties of the air in the hoses (shared by both lines).

    Attributes
    ----------
    dynamic_viscosity_Pa_s : float
        mu of air at the supply temperature, Pa s.
    polytropic_index : float
        k_L of the pressure waves in the hose, ``c = sqrt(k_L r T)``; 1 is
        isothermal (``sqrt(r T)``, 290 m/s at 293 K), 1.4 adiabatic (343 m/s).
        With frequency-dependent losses it is the ratio of specific heats
        ``gamma``, the high-frequency limit; the heat-exchange state takes
        the compliance to isothermal at low frequency.
    losses : str
        ``frequency-dependent`` or ``quasi-steady`` (:data:`LOSS_MODELS`).
    prandtl_number : float
        Pr of the gas (heat exchange with the wall), dimensionless: the heat-exchange state's rate is
        scaled by :data:`FIT_PRANDTL` / Pr.
    """

    dynamic_viscosity_Pa_s: float
    polytropic_index: float
    losses: str = "quasi-steady"
    prandtl_number: float = 0.71

    def __post_init__(self) -> None:
        positive(self, "dynamic_viscosity_Pa_s", "polytropic_index", "prandtl_number")
        if not 1.0 <= self.polytropic_index <= 1.4:
            raise InvalidField("polytropic_index", "must lie in [1, 1.4] (isothermal to adiabatic air)")
        if self.losses not in LOSS_MODELS:
            raise InvalidField("losses", f"must be one of {', '.join(LOSS_MODELS)}, got {self.losses!r}")

    @property
    def frequency_dependent(self) -> bool:
        return self.losses == "frequency-dependent"


@dataclass(frozen=True)
class LineParams:
    """One hose between a valve port and a chamber.

    Attributes
    ----------
    length_m : float
        L, m; 0 means no hose (the valve sits on the chamber).
    inner_diameter_m : float
        d, inner diameter, m.
    segments : int
        N; 0 chooses it with :func:`auto_segments` for the kernel's substep.
    """

    length_m: float
    inner_diameter_m: float
    segments: int = 0

    def __post_init__(self) -> None:
        non_negative(self, "length_m")
        positive(self, "inner_diameter_m")
        if isinstance(self.segments, bool) or not isinstance(self.segments, int) or self.segments < 0:
            raise InvalidField("segments", f"must be an integer >= 0 (0: automatic), got {self.segments!r}")

    @property
    def area_m2(self) -> float:
        """A, bore area of the hose, m^2."""
        return math.pi * self.inner_diameter_m ** 2 / 4.0

    @property
    def volume_m3(self) -> float:
        """A L, the air the hose holds, m^3."""
        return self.area_m2 * self.length_m


@dataclass(frozen=True)
class Lines:
    """The gas and the two hoses, as read from ``params/lines.yaml``."""

    gas: LineGas
    p: LineParams
    n: LineParams


def load_lines(file: str | Path) -> Lines:
    """Read ``lines.gas``, ``lines.p`` and ``lines.n`` from a parameter file (:func:`~pneu_sim.model.params.load_sections`)."""
    return load_sections(Lines, file, gas=(LineGas, "lines.gas"), p=(LineParams, "lines.p"),
                         n=(LineParams, "lines.n"))


# --------------------------------------------------------------------------
# Analytic references
# --------------------------------------------------------------------------

def wave_speed_m_per_s(gas: LineGas, cylinder: CylinderParams) -> float:
    """c = sqrt(k_L r T), speed of pressure waves in the hose, m/s."""
    return math.sqrt(gas.polytropic_index * cylinder.gas_constant_J_per_kgK * cylinder.temperature_K)


def added_volume_m3(line: LineParams, gas: LineGas, cylinder: CylinderParams, segments: int) -> float:
    """Volume the chamber must add to its dead volume for this line, m^3.

    The air of the hose that shares the chamber's pressure: all of it,
    ``A L``, when the line is modelled without dynamics (``segments == 0``,
    the simpler model and the fallback for hoses too short to resolve); the
    last half cell ``A L / (2 N)`` when it has ``N`` segments (node N of the
    staggered grid is the chamber); nothing for length 0.  Scaled by
    ``k / k_L`` so that the chamber's Eq. (1), which compresses its gas with
    the cylinder's ``k``, holds the capacitance ``V / (k_L r T)`` of hose air.
    """
    share = 1.0 if segments == 0 else 0.5 / segments
    return share * line.volume_m3 * cylinder.polytropic_index / gas.polytropic_index


# --------------------------------------------------------------------------
# Segment rule and packing
# --------------------------------------------------------------------------

def _ladder_matrix(n: int, line: LineParams, c2: float, chamber_krt: float, end_volume_m3: float,
                   added_m3: float, gamma: float = 0.0) -> np.ndarray:
    """Lossless linearized ladder + chamber, valve closed: ``[p_0..p_{N-1}, q_0..q_{N-1}, P]``.

    ``gamma > 0``: the ladder of frequency-dependent losses, whose node states are ``sigma_j``
    (pressure ``gamma sigma`` when lossless) and whose links see the corrected pressures
    (:func:`_corrected_pressure`).
    """
    dx = line.length_m / n
    a = line.area_m2
    m = np.zeros((2 * n + 1, 2 * n + 1))
    if gamma > 0.0:
        # node pressure as a row over the states: 7/6 gamma sigma_j - 1/12 gamma (sigma_{j-1} + sigma_{j+1}),
        # the chamber's P for j = N and beyond, the valve end mirrored
        rows = np.zeros((n + 1, 2 * n + 1))
        node = [gamma * np.eye(2 * n + 1)[j] for j in range(n)] + [np.eye(2 * n + 1)[2 * n]]
        for j in range(n):
            rows[j] = CORRECTION_SELF * node[j] - CORRECTION_NEIGHBOUR * (
                2.0 * node[1] if j == 0 else node[j - 1] + node[j + 1])
        rows[n] = node[n]
        for i in range(n):
            cap = 2.0 if i == 0 else 1.0
            if i > 0:
                m[i, n + i - 1] = c2 / (gamma * a * dx)
            m[i, n + i] = -cap * c2 / (gamma * a * dx)
            m[n + i] = a / dx * (rows[i] - rows[i + 1])
        m[2 * n, 2 * n - 1] = chamber_krt / (end_volume_m3 + added_m3)
        return m
    for i in range(n):
        cap = 2.0 if i == 0 else 1.0
        if i > 0:
            m[i, n + i - 1] = c2 / (a * dx)
        m[i, n + i] = -cap * c2 / (a * dx)
        m[n + i, i] = a / dx
        m[n + i, i + 1 if i < n - 1 else 2 * n] = -a / dx
    m[2 * n, 2 * n - 1] = chamber_krt / (end_volume_m3 + added_m3)
    return m


def spectral_radius_per_s(line: LineParams, gas: LineGas, cylinder: CylinderParams, segments: int,
                          end_volume_m3: float | None = None) -> float:
    """Largest ``|lambda|`` of the lossless linearized line with ``segments`` and its chamber, 1/s.

    The chamber is closed (piston held) with volume ``end_volume_m3``
    (default: the cylinder's dead volume, its smallest).  With frequency-dependent losses the ladder has
    the capacitance correction, whose cell-to-cell mode is ``sqrt(4/3)`` faster.
    """
    v_end = cylinder.dead_volume_m3 if end_volume_m3 is None else end_volume_m3
    c = wave_speed_m_per_s(gas, cylinder)
    m = _ladder_matrix(segments, line, c * c, cylinder.krT, v_end, added_volume_m3(line, gas, cylinder, segments),
                       gas.polytropic_index if gas.frequency_dependent else 0.0)
    return float(np.max(np.abs(np.linalg.eigvals(m))))


def auto_segments(line: LineParams, gas: LineGas, cylinder: CylinderParams, substep_s: float) -> int:
    """Segments for the kernel's fixed-step RK4 with substep ``substep_s`` (module docstring).

    The largest ``N <= L / (c h)`` with ``spectral radius * h <= RK4_SPECTRAL_MARGIN``
    (chamber at its dead volume); 0 for length 0 or a hose too short to resolve.
    """
    if line.length_m == 0.0:
        return 0
    return _auto_segments(line.length_m, line.inner_diameter_m, gas, cylinder, substep_s)


@functools.lru_cache(maxsize=64)
def _auto_segments(length_m: float, diameter_m: float, gas: LineGas, cylinder: CylinderParams,
                   substep_s: float) -> int:
    """:func:`auto_segments`, searched from the cell-to-cell mode's estimate (``sqrt(4/3)`` fewer segments with
    the capacitance correction) and cached: each eigenvalue solve of a 10 m ladder takes milliseconds."""
    line = LineParams(length_m, diameter_m)
    c = wave_speed_m_per_s(gas, cylinder)
    top = int(math.floor(length_m / (c * substep_s)))

    def stable(n: int) -> bool:
        return spectral_radius_per_s(line, gas, cylinder, n) * substep_s <= RK4_SPECTRAL_MARGIN

    n = min(top, int(top / math.sqrt(4.0 / 3.0)) + 1) if gas.frequency_dependent else top
    while n < top and stable(n + 1):
        n += 1
    while n >= 1:
        if stable(n):
            return n
        n -= 1
    return 0


def pack_line(line: LineParams, gas: LineGas, cylinder: CylinderParams, substep_s: float | None = None,
              *, turbulent: bool = True, segments: int | None = None) -> np.ndarray:
    """Packed parameter array of :func:`line_rhs`.

    ``[N, c^2, A, dx, 32 mu r T / d^2, 4 / (pi d mu), Blasius ratio coefficient, added volume,
    frequency-dependent (0|1), lambda_1, lambda_2, mu, gamma - 1, u_1, v_1, u_2, v_2, u_3, v_3]`` (the loss
    constants scaled to the bore, module docstring).

    Parameters
    ----------
    substep_s : float, optional
        RK4 substep the line will be integrated with, s; needed when the
        number of segments is automatic, and used to refuse an unstable one.
    turbulent : bool
        Blasius correction of the friction above Re ~ 1.2e3 (False: laminar only).
    segments : int, optional
        Overrides ``line.segments`` (e.g. 0 for the added-volume model).

    Raises
    ------
    ValueError
        If a fixed number of segments makes RK4 unstable at ``substep_s``.
    """
    n = line.segments if segments is None else segments
    if line.length_m == 0.0:
        n = 0
    elif segments is None and line.segments == 0:
        if substep_s is None:
            raise ValueError("automatic segments need the RK4 substep")
        n = auto_segments(line, gas, cylinder, substep_s)
    elif n > 0 and substep_s is not None:
        rho = spectral_radius_per_s(line, gas, cylinder, n) * substep_s
        if rho > RK4_SPECTRAL_MARGIN:
            raise ValueError(f"{n} segments are unstable with RK4 at {substep_s} s "
                             f"(|lambda| h = {rho:.2f} > {RK4_SPECTRAL_MARGIN}); use fewer or a smaller substep")
    c = wave_speed_m_per_s(gas, cylinder)
    mu = gas.dynamic_viscosity_Pa_s
    d = line.inner_diameter_m
    rt = cylinder.gas_constant_J_per_kgK * cylinder.temperature_K
    out = np.zeros(LINE_PACK_SIZE, dtype=np.float64)
    out[L_SEGMENTS] = float(n)
    out[L_C2] = c * c
    out[L_AREA] = line.area_m2
    out[L_DX] = line.length_m / n if n > 0 else 0.0
    out[L_FRICTION] = LAMINAR_RESISTANCE_CONSTANT * mu * rt / (d * d)
    out[L_REYNOLDS] = 4.0 / (math.pi * d * mu)
    out[L_TURBULENT] = BLASIUS_COEFFICIENT / LAMINAR_FRICTION_CONSTANT if turbulent else 0.0
    out[L_ADDED_VOLUME] = added_volume_m3(line, gas, cylinder, n) if line.length_m > 0.0 else 0.0
    if gas.frequency_dependent:
        out[L_UNSTEADY] = 1.0
        # a narrower bore: the fit's rates and weights scaled to it, the same response in s R^2 / nu (module
        # docstring); a wider one keeps them (measured closer to the exact line than scaled ones)
        scale = max(1.0, (FIT_DIAMETER_M / d) ** 2)
        root = math.sqrt(scale)
        out[L_RATE_1], out[L_RATE_2] = (scale * rate for rate in FRICTION_RATES_PER_S)
        out[L_HEAT_RATE] = scale * HEAT_RATE_PER_S * FIT_PRANDTL / gas.prandtl_number
        out[L_GAMMA_MINUS_1] = gas.polytropic_index - 1.0
        (u1, out[L_V1]), (u2, out[L_V2]) = FRICTION_WEIGHTS
        out[L_U1], out[L_U2] = root * u1, root * u2
        out[L_KAPPA_U] = INERTANCE_WEIGHT[0] / root
        out[L_KAPPA_V] = INERTANCE_WEIGHT[1] / scale
        if n > 0 and substep_s is not None:
            problem = loss_rate_problem(line, gas, cylinder, substep_s)
            if problem:
                raise ValueError(problem)
    return out


def loss_weights(packed: np.ndarray, pressure_Pa: float) -> tuple[float, float, float]:
    """``(g_1, g_2, kappa)`` of a link at mean pressure ``pressure_Pa``: the wall-friction weights (1/s) and the
    inertance increment (dimensionless), with ``x = sqrt(a_v)``, ``a_v = mu r T / (p R^2)`` (module docstring)."""
    x = math.sqrt(packed[L_FRICTION] / (8.0 * pressure_Pa))
    return (x * (packed[L_U1] + packed[L_V1] * x), x * (packed[L_U2] + packed[L_V2] * x),
            x * (packed[L_KAPPA_U] + packed[L_KAPPA_V] * x))


def loss_rate_problem(line: LineParams, gas: LineGas, cylinder: CylinderParams, substep_s: float) -> str | None:
    """Why RK4 at ``substep_s`` cannot integrate this hose's loss states, or None.

    A link's flow and its two wall-friction states relax at up to :func:`loss_rate_per_s`, fastest at the
    lowest pressure a hose sees (the valve's balance at full negative input is 0.97 P_e; checked at
    :data:`LOWEST_PRESSURE_FRACTION` P_e), where ``a_v = mu r T / (p R^2)`` is largest; there too the fitted
    weights must stay positive (dissipative).  Independent of the length.
    """
    if not gas.frequency_dependent:
        return None
    probe = dataclasses.replace(line, length_m=max(line.length_m, 1.0), segments=1)
    packed = pack_line(probe, gas, cylinder, None)
    lowest = LOWEST_PRESSURE_FRACTION * cylinder.exhaust_pressure_Pa
    if min(loss_weights(packed, lowest)) < 0.0:
        return (f"a {line.inner_diameter_m:g} m hose is outside the fitted range of the wall-friction model "
                f"(a weight turns negative at {LOWEST_PRESSURE_FRACTION:g} x the exhaust pressure; a wider "
                "hose, or losses: quasi-steady)")
    rate = loss_rate_per_s(packed, lowest)
    if rate * substep_s <= RK4_SPECTRAL_MARGIN:
        return None
    return (f"a {line.inner_diameter_m:g} m hose's wall-friction states relax at {rate:.0f} 1/s at "
            f"{LOWEST_PRESSURE_FRACTION:g} x the exhaust pressure: |lambda| h = {rate * substep_s:.2f} > "
            f"{RK4_SPECTRAL_MARGIN} at the {substep_s:g} s RK4 substep (a wider hose, more substeps, or "
            "losses: quasi-steady)")


def loss_rate_per_s(packed: np.ndarray, pressure_Pa: float) -> float:
    """Fastest relaxation of a link's flow and its loss states at ``pressure_Pa``, 1/s (0 quasi-steady).

    The laminar link at rest with its node pressures held: ``(1 + kappa) dq/dt = -8 a_v q - sum_k g_k (q - w_k)``,
    ``dw_k/dt = lambda_k (q - w_k)``: the largest ``|lambda|`` of that 3 x 3 system, or the heat exchange's
    rate ``mu``, whichever is larger.
    """
    if packed[L_UNSTEADY] < 0.5:
        return 0.0
    g1, g2, kappa = loss_weights(packed, pressure_Pa)
    lam1, lam2 = packed[L_RATE_1], packed[L_RATE_2]
    jac = np.array([[-(packed[L_FRICTION] / pressure_Pa + g1 + g2) / (1.0 + kappa), g1 / (1.0 + kappa),
                     g2 / (1.0 + kappa)],
                    [lam1, -lam1, 0.0],
                    [lam2, 0.0, -lam2]])
    return float(max(np.max(np.abs(np.linalg.eigvals(jac))), packed[L_HEAT_RATE]))


@_jit
def line_states(line):
    """States the line adds to the kernel: ``2 N`` (pressures, flows), ``5 N`` with frequency-dependent losses
    (masses, flows, the two wall-friction states of each link, the heat-exchange state of each node)."""
    n = int(line[0])
    return 5 * n if line[8] > 0.5 else 2 * n


def line_state_size(packed: np.ndarray) -> int:
    """States the line adds to the kernel (:func:`line_states`)."""
    return int(line_states(packed))


def flow_states(packed: np.ndarray) -> np.ndarray:
    """Which of the line's states are mass flows (kg/s) rather than pressures (Pa): ``q`` and ``w``."""
    n = int(packed[L_SEGMENTS])
    mask = np.zeros(line_state_size(packed), dtype=bool)
    mask[n:2 * n] = True
    if packed[L_UNSTEADY] > 0.5:
        mask[2 * n:4 * n] = True
    return mask


def line_initial_state(packed: np.ndarray, pressure_Pa: float) -> np.ndarray:
    """Line at rest at ``pressure_Pa``: ``[p = P, q = 0]``, and with frequency-dependent losses ``[sigma = P,
    q = 0, w_1 = w_2 = 0, theta = P]``."""
    n = int(packed[L_SEGMENTS])
    x = np.zeros(line_state_size(packed), dtype=np.float64)
    x[:n] = pressure_Pa
    if packed[L_UNSTEADY] > 0.5:
        x[4 * n:] = pressure_Pa
    return x


# --------------------------------------------------------------------------
# Kernel function
# --------------------------------------------------------------------------

@_jit
def _node_value(line, x, offset, n, j, p_chamber):
    """``pi_j = gamma sigma_j - (gamma - 1) theta_j`` of node ``j`` (the pressure before the capacitance
    correction), Pa; the chamber's pressure for ``j = N``."""
    if j >= n:
        return p_chamber
    return (1.0 + line[12]) * x[offset + j] - line[12] * x[offset + 4 * n + j]


@_jit
def port_pressure(line, x, offset, p_chamber):
    """Pressure at the valve port, Pa: node 0 of the line, or the chamber's when N = 0.

    The kernel evaluates the valve's flow ``q(u, p_port)`` with it before
    calling :func:`line_rhs`.
    """
    n = int(line[0])
    if n == 0:
        return p_chamber
    if line[8] > 0.5:
        return CORRECTION_SELF * _node_value(line, x, offset, n, 0, p_chamber) \
            - 2.0 * CORRECTION_NEIGHBOUR * _node_value(line, x, offset, n, 1, p_chamber)
    return x[offset]


@_jit
def line_rhs(line, x, offset, q_valve, p_chamber, out):
    """Time derivative of a segmented line, for the kernel's ``rhs``.

    Parameters
    ----------
    line : float64[LINE_PACK_SIZE]
        Packed parameters (:func:`pack_line`).
    x : float64[:]
        State vector holding the line at ``x[offset : offset + line_states]`` as
        ``[p_0 .. p_{N-1} (Pa), q_0 .. q_{N-1} (kg/s)]`` and, with
        frequency-dependent losses, ``[w_0 .. w_{N-1} (kg/s), theta_0 ..
        theta_{N-1} (Pa)]``; node 0 is the valve port, link ``N - 1`` feeds
        the chamber.
    offset : int
        Index of ``p_0`` in ``x`` (and of its derivative in ``out``).
    q_valve : float
        Mass flow from the valve into the line's valve end, kg/s.
    p_chamber : float
        Pressure of the chamber at the other end, Pa (its volume must
        include ``line[7]``, :func:`added_volume_m3`).
    out : float64[:]
        Derivatives, written at ``out[offset : offset + line_states]``;
        nothing is written when N = 0.

    Returns
    -------
    p_port : float
        Pressure at the valve port, Pa (the valve's flow is a function of it).
    q_chamber : float
        Mass flow delivered into the chamber, kg/s.

    With N = 0 (no hose, or a hose reduced to its volume) this returns
    ``(p_chamber, q_valve)`` unchanged.
    """
    n = int(line[0])
    if n == 0:
        return p_chamber, q_valve
    if line[8] > 0.5:
        return _line_rhs_losses(line, x, offset, n, q_valve, p_chamber, out)
    k_p = line[1] / (line[2] * line[3])
    k_q = line[2] / line[3]
    friction = line[4]
    reynolds = line[5]
    blasius = line[6]
    q_in = q_valve
    for i in range(n):
        p_i = x[offset + i]
        q_i = x[offset + n + i]
        if i < n - 1:
            p_next = x[offset + i + 1]
        else:
            p_next = p_chamber
        if i == 0:
            out[offset] = 2.0 * k_p * (q_in - q_i)
        else:
            out[offset + i] = k_p * (q_in - q_i)
        per_p = friction / (0.5 * (p_i + p_next))   # 8 a_v at the link's mean pressure
        drag = per_p * _blasius_factor(reynolds, blasius, q_i) * q_i
        out[offset + n + i] = k_q * (p_i - p_next) - drag
        q_in = q_i
    return x[offset], x[offset + 2 * n - 1]


@_jit
def _blasius_factor(reynolds, blasius, q):
    """phi = max(1, 0.3164 Re^(3/4) / 64) at the link's flow ``q`` (1 without the Blasius correction)."""
    phi = 1.0
    if blasius > 0.0:
        re = reynolds * abs(q)
        if re > LAMINAR_REYNOLDS_BOUND:  # below it Blasius is under Poiseuille: skip the power
            turb = blasius * re ** BLASIUS_EXPONENT
            if turb > phi:
                phi = turb
    return phi


@_jit
def _line_rhs_losses(line, x, offset, n, q_valve, p_chamber, out):
    """:func:`line_rhs` with frequency-dependent losses (module docstring): states ``[sigma_0 .. sigma_{N-1}
    (Pa), q_0 .. q_{N-1} (kg/s), w1_0 .. w1_{N-1}, w2_0 .. w2_{N-1} (kg/s), theta_0 .. theta_{N-1} (Pa)]``."""
    gm1 = line[12]
    gamma = 1.0 + gm1
    k_sigma = line[1] / (gamma * line[2] * line[3])   # r T / (A dx)
    k_q = line[2] / line[3]
    friction = line[4]
    reynolds = line[5]
    blasius = line[6]
    lam1 = line[9]
    lam2 = line[10]
    mu = line[11]
    u1 = line[13]
    v1 = line[14]
    u2 = line[15]
    v2 = line[16]
    ku = line[17]
    kv = line[18]
    sg = offset
    qo = offset + n
    w1 = offset + 2 * n
    w2 = offset + 3 * n
    th = offset + 4 * n
    c_self = CORRECTION_SELF
    c_next = CORRECTION_NEIGHBOUR
    pi_cur = gamma * x[sg] - gm1 * x[th]
    pi_next = gamma * x[sg + 1] - gm1 * x[th + 1] if n > 1 else p_chamber
    p_cur = c_self * pi_cur - 2.0 * c_next * pi_next
    p_port = p_cur
    q_in = q_valve
    for i in range(n):
        q_i = x[qo + i]
        sigma_i = x[sg + i]
        theta_i = x[th + i]
        flow = k_sigma * (q_in - q_i)
        out[sg + i] = 2.0 * flow if i == 0 else flow
        out[th + i] = mu * (sigma_i - theta_i)
        if i + 2 < n:
            pi_next2 = gamma * x[sg + i + 2] - gm1 * x[th + i + 2]
        else:
            pi_next2 = p_chamber
        if i + 1 < n:
            p_next = c_self * pi_next - c_next * (pi_cur + pi_next2)
        else:
            p_next = p_chamber
        per_p = friction / (0.5 * (p_cur + p_next))   # 8 a_v at the link's mean pressure
        xs = math.sqrt(0.125 * per_p)
        lag1 = q_i - x[w1 + i]
        lag2 = q_i - x[w2 + i]
        drive = k_q * (p_cur - p_next) - per_p * _blasius_factor(reynolds, blasius, q_i) * q_i \
            - xs * ((u1 + v1 * xs) * lag1 + (u2 + v2 * xs) * lag2)
        out[qo + i] = drive / (1.0 + xs * (ku + kv * xs))
        out[w1 + i] = lam1 * lag1
        out[w2 + i] = lam2 * lag2
        q_in = q_i
        pi_cur = pi_next
        pi_next = pi_next2
        p_cur = p_next
    return p_port, x[qo + n - 1]
