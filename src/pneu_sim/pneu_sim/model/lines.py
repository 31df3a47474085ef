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
30 % of the damping) makes slow filling isothermal.  Two states per segment
are added, with ``a_v = mu r T / (p R^2)`` (``nu / R^2`` at the local
pressure, ``R = d / 2``)::

    dq_i/dt = (A / dx)(p_i - p_{i+1}) - a_v [8 phi q_i + 4 (m q_i - w_i)]     link i (unsteady wall shear)
    dw_i/dt = n a_v (m q_i - w_i)
    dp_j/dt = gamma r T / (A dx) (q_{j-1} - q_j) - (gamma - 1) a (a_v / Pr) (p_j - theta_j)    node j
    dtheta_j/dt = a (a_v / Pr) (p_j - theta_j)                                   (heat exchange)

(``gamma = k_L``, node 0 with twice the flow term: the half cell).  At
steady state ``w = m q`` (Poiseuille) and ``theta = p`` (isothermal
compliance ``A dx / (r T)``); at high frequency the lossless adiabatic line.
Each node's mass ``A dx (p + (gamma - 1) theta) / (gamma r T)`` is conserved
exactly.  ``m``, ``n``, ``a`` (:data:`UNSTEADY_FRICTION_M`,
:data:`UNSTEADY_FRICTION_N`, :data:`THERMAL_RATE_A`) are dimensionless in
``omega R^2 / nu``, so they hold at any pressure; they were fitted to the
exact line's first three modes (2-10 m, 1-5 bar, blocked and open), which
the model meets within 1.96 % in frequency and 14 % in decay rate; its
pressure response is within 20.4 % up to 200 Hz (the segmented ladder's own
dispersion is 11-24 % near 200 Hz).  More segments do not help: at 2x and 4x
(substeps of 0.25 and 0.125 ms) the response is off by up to 34 % and 41 %,
worst at 5 bar.  The single relaxation state per link and per node, fitted
at ~6 segments per metre, partly offsets that ladder's dispersion, and it
cannot follow the wall shear's growth with frequency (~ sqrt(omega) in the
exact line).  What the 10 % would take was measured in the frequency domain
(the ladder's transfer function with given per-metre impedance and
admittance): the ladder's dispersion falls to 1-2.5 % with the exact
impedances when each node's capacitance is the mean of the lumped and the
consistent (finite-element) one, a tridiagonal solve per evaluation, 22 %
fewer segments for the same RK4 limit; the losses then need relaxation rates
fixed in 1/s (up to the RK4 limit) with weights that change with the local
pressure, and the heat exchange written on the node's mass so that mass is
still conserved: 3 friction and 4 heat-exchange states per segment reach
8.8 %, 3 + 3 reach 14.9 %.  That is 9 states per segment instead of 4 (1.8x
the line states after the 22 %, and the lines dominate a hosed run): the
10 m rig's 16x real time would fall to about 9x, below the 10x it must keep,
so it was not built.  The loss states relax at up to
``619 a_v`` (2.6e3 1/s at 0.9 bar in 4 mm): :func:`pack_line` refuses a hose
so narrow that RK4 could not integrate them.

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
resonances).  A line shorter than about ``c h`` (its quarter wave above
500 Hz, beyond what the controller can see) gets ``N = 0``: no line dynamics,
its volume (:func:`added_volume_m3`, ``A L k / k_L``) is added to the
chamber's dead volume; that is also the "added volume" model the validation
compares with.
Length 0 is exactly "no line": no states, no added volume, the valve sees
the chamber pressure and the chamber receives the valve flow.

Kernel interface: :func:`port_pressure` (what the valve sees) and
:func:`line_rhs` on a packed parameter array (:func:`pack_line`) and a slice
``x[offset : offset + line_states]`` of the state (``[p_0 .. p_{N-1},
q_0 .. q_{N-1}]``, then ``[w_0 .. w_{N-1}, theta_0 .. theta_{N-1}]`` with
frequency-dependent losses).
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

UNSTEADY_FRICTION_M = 15.19
"""m of the unsteady wall-friction state (module docstring), dimensionless."""
UNSTEADY_FRICTION_N = 557.3
"""n of the unsteady wall-friction state: its rate is ``n a_v``, dimensionless."""
THERMAL_RATE_A = 32.04
"""a of the heat-exchange state: its rate is ``a a_v / Pr``, dimensionless.  m, n and a were fitted (least
squares, then minimax) to the first three modes of the exact laminar line (:mod:`pneu_sim.model.line_exact`) of
2, 5 and 10 m x 4 mm hoses at 1-5 bar, blocked and open; being dimensionless in ``omega R^2 / nu`` they hold at
every pressure."""
LOWEST_PRESSURE_FRACTION = 0.9
"""The loss states' rates are checked against RK4's limit down to this fraction of the exhaust pressure (the
rates grow as 1/p; the valve's balance pressure at full negative input is 0.97 P_e)."""
LOSS_MODELS = ("frequency-dependent", "quasi-steady")
"""``lines.gas.losses``: the wall friction and heat exchange of the exact line, or steady Poiseuille friction
with a fixed polytropic index."""

# Packed parameter layout (see pack_line).
(L_SEGMENTS, L_C2, L_AREA, L_DX, L_FRICTION, L_REYNOLDS, L_TURBULENT, L_ADDED_VOLUME, L_UNSTEADY, L_M, L_N,
 L_THERMAL, L_GAMMA_MINUS_1) = range(13)
LINE_PACK_SIZE = 13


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
        Pr of the gas (heat exchange with the wall), dimensionless.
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
                   added_m3: float) -> np.ndarray:
    """Lossless linearized ladder + chamber, valve closed: ``[p_0..p_{N-1}, q_0..q_{N-1}, P]``."""
    dx = line.length_m / n
    a = line.area_m2
    m = np.zeros((2 * n + 1, 2 * n + 1))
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
    (default: the cylinder's dead volume, its smallest).
    """
    v_end = cylinder.dead_volume_m3 if end_volume_m3 is None else end_volume_m3
    c = wave_speed_m_per_s(gas, cylinder)
    m = _ladder_matrix(segments, line, c * c, cylinder.krT, v_end, added_volume_m3(line, gas, cylinder, segments))
    return float(np.max(np.abs(np.linalg.eigvals(m))))


def auto_segments(line: LineParams, gas: LineGas, cylinder: CylinderParams, substep_s: float) -> int:
    """Segments for the kernel's fixed-step RK4 with substep ``substep_s`` (module docstring).

    The largest ``N <= L / (c h)`` with ``spectral radius * h <= RK4_SPECTRAL_MARGIN``
    (chamber at its dead volume); 0 for length 0 or a hose too short to resolve.
    """
    if line.length_m == 0.0:
        return 0
    c = wave_speed_m_per_s(gas, cylinder)
    n = int(math.floor(line.length_m / (c * substep_s)))
    while n >= 1:
        if spectral_radius_per_s(line, gas, cylinder, n) * substep_s <= RK4_SPECTRAL_MARGIN:
            return n
        n -= 1
    return 0


def pack_line(line: LineParams, gas: LineGas, cylinder: CylinderParams, substep_s: float | None = None,
              *, turbulent: bool = True, segments: int | None = None) -> np.ndarray:
    """Packed parameter array of :func:`line_rhs`.

    ``[N, c^2, A, dx, 32 mu r T / d^2, 4 / (pi d mu), Blasius ratio coefficient, added volume,
    frequency-dependent (0|1), m, n, a / Pr, gamma - 1]``.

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
        out[L_M] = UNSTEADY_FRICTION_M
        out[L_N] = UNSTEADY_FRICTION_N
        out[L_THERMAL] = THERMAL_RATE_A / gas.prandtl_number
        out[L_GAMMA_MINUS_1] = gas.polytropic_index - 1.0
        if n > 0 and substep_s is not None:
            problem = loss_rate_problem(line, gas, cylinder, substep_s)
            if problem:
                raise ValueError(problem)
    return out


def loss_rate_problem(line: LineParams, gas: LineGas, cylinder: CylinderParams, substep_s: float) -> str | None:
    """Why RK4 at ``substep_s`` cannot integrate this hose's loss states, or None.

    They relax at up to 619 ``a_v`` (:func:`loss_rate_per_s`), ``a_v = mu r T / (p R^2)``, fastest at the lowest
    pressure a hose sees (the
    valve's balance at full negative input is 0.97 P_e; checked at :data:`LOWEST_PRESSURE_FRACTION` P_e).
    Independent of the length.
    """
    if not gas.frequency_dependent:
        return None
    probe = dataclasses.replace(line, length_m=max(line.length_m, 1.0), segments=1)
    packed = pack_line(probe, dataclasses.replace(gas, losses="quasi-steady"), cylinder, None)
    packed[L_UNSTEADY], packed[L_N] = 1.0, UNSTEADY_FRICTION_N
    packed[L_THERMAL], packed[L_GAMMA_MINUS_1] = THERMAL_RATE_A / gas.prandtl_number, gas.polytropic_index - 1.0
    rate = loss_rate_per_s(packed, LOWEST_PRESSURE_FRACTION * cylinder.exhaust_pressure_Pa)
    if rate * substep_s <= RK4_SPECTRAL_MARGIN:
        return None
    return (f"a {line.inner_diameter_m:g} m hose's wall-friction state relaxes at {rate:.0f} 1/s at "
            f"{LOWEST_PRESSURE_FRACTION:g} x the exhaust pressure: |lambda| h = {rate * substep_s:.2f} > "
            f"{RK4_SPECTRAL_MARGIN} at the {substep_s:g} s RK4 substep (a wider hose, more substeps, or "
            "losses: quasi-steady)")


def loss_rate_per_s(packed: np.ndarray, pressure_Pa: float) -> float:
    """Fastest relaxation of the frequency-dependent loss states at ``pressure_Pa``, 1/s (0 quasi-steady).

    With ``a_v = mu r T / (p R^2)``: the link's flow and its wall-friction state form the pair
    ``[[-(8 + 4 m) a_v, 4 a_v], [n m a_v, -n a_v]]`` (laminar), whose faster root is the larger of
    ``lambda^2 + (8 + 4 m + n) a_v lambda + 8 n a_v^2 = 0`` (619 a_v); the heat exchange relaxes at
    ``gamma a a_v / Pr`` (63 a_v).
    """
    if packed[L_UNSTEADY] < 0.5:
        return 0.0
    a_v = packed[L_FRICTION] / (8.0 * pressure_Pa)
    b = 8.0 + 4.0 * packed[L_M] + packed[L_N]
    friction_pair = 0.5 * (b + math.sqrt(b * b - 32.0 * packed[L_N]))
    return a_v * max(friction_pair, (1.0 + packed[L_GAMMA_MINUS_1]) * packed[L_THERMAL])


@_jit
def line_states(line):
    """States the line adds to the kernel: ``2 N`` (pressures, flows), ``4 N`` with frequency-dependent losses
    (and the wall-friction and heat-exchange states)."""
    n = int(line[0])
    return 4 * n if line[8] > 0.5 else 2 * n


def line_state_size(packed: np.ndarray) -> int:
    """States the line adds to the kernel (:func:`line_states`)."""
    return int(line_states(packed))


def flow_states(packed: np.ndarray) -> np.ndarray:
    """Which of the line's states are mass flows (kg/s) rather than pressures (Pa): ``q`` and ``w``."""
    n = int(packed[L_SEGMENTS])
    mask = np.zeros(line_state_size(packed), dtype=bool)
    mask[n:2 * n] = True
    if packed[L_UNSTEADY] > 0.5:
        mask[2 * n:3 * n] = True
    return mask


def line_initial_state(packed: np.ndarray, pressure_Pa: float) -> np.ndarray:
    """Line at rest at ``pressure_Pa``: ``[p = P, q = 0]``, and ``[w = 0, theta = P]`` with frequency-dependent
    losses."""
    n = int(packed[L_SEGMENTS])
    x = np.zeros(line_state_size(packed), dtype=np.float64)
    x[:n] = pressure_Pa
    if packed[L_UNSTEADY] > 0.5:
        x[3 * n:] = pressure_Pa
    return x


# --------------------------------------------------------------------------
# Kernel function
# --------------------------------------------------------------------------

@_jit
def port_pressure(line, x, offset, p_chamber):
    """Pressure at the valve port, Pa: node 0 of the line, or the chamber's when N = 0.

    The kernel evaluates the valve's flow ``q(u, p_port)`` with it before
    calling :func:`line_rhs`.
    """
    if int(line[0]) == 0:
        return p_chamber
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
    k_p = line[1] / (line[2] * line[3])
    k_q = line[2] / line[3]
    friction = line[4]
    reynolds = line[5]
    blasius = line[6]
    unsteady = line[8] > 0.5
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
        phi = 1.0
        if blasius > 0.0:
            re = reynolds * abs(q_i)
            if re > LAMINAR_REYNOLDS_BOUND:  # below it Blasius is under Poiseuille: skip the power
                turb = blasius * re ** BLASIUS_EXPONENT
                if turb > phi:
                    phi = turb
        per_p = friction / (0.5 * (p_i + p_next))   # 8 a_v at the link's mean pressure
        drag = per_p * phi * q_i
        if unsteady:
            # unsteady wall shear: w_i relaxes towards m q_i at n a_v; the lag adds 4 a_v (m q_i - w_i)
            lag = line[9] * q_i - x[offset + 2 * n + i]
            drag += 0.5 * per_p * lag
            out[offset + 2 * n + i] = 0.125 * line[10] * per_p * lag
            # heat exchange with the wall: theta_i (the isothermal-equivalent pressure) relaxes towards p_i
            exchange = 0.125 * line[11] * friction / p_i * (p_i - x[offset + 3 * n + i])
            out[offset + i] -= line[12] * exchange
            out[offset + 3 * n + i] = exchange
        out[offset + n + i] = k_q * (p_i - p_next) - drag
        q_in = q_i
    return x[offset], x[offset + 2 * n - 1]
