"""Transparency: the hybrid matrix H (Eq. 9), identified and predicted.

``[f_h, -y_s]^T = H [y_m, f_e]^T``.  Units: h11 N/m, h12 and h21 none, h22 m/N.

Identification (:func:`identify_hybrid`): two experiments with periodic
broadband excitation (a multisine on a grid of lines ``k / T_p``).  At each
excited line the spectra of the last whole periods give, per experiment ``j``,
``U_j = [Y_m, F_e]`` and ``F_j = [F_h, -Y_s]``; stacking both, ``H = F U^-1``.
This needs no perfect ``f_e = 0`` or ``y_m = 0``: any two experiments whose
inputs are independent at each line determine H, so a slave "in free space"
(``f_e = 0`` exactly) and a master "locked" by a firm grip (``y_m`` small but
not zero) are enough.  The spread of the per-period estimates gives a standard
error.

Experiments on the simulator (:func:`run_experiments`), around the middle of
the stroke, with the scenario's controller and delay line
(:class:`pneu_sim.studies.simulate.Simulation` with a test rig's cylinders):

1. *slave free*: the operator's hand (Eq. 17) on the master follows ``y_0 +
   r(t)``; the slave touches nothing;
2. *master locked*: the master is held by a stiff grip at ``y_0``; the slave is
   coupled through a spring and damper to a shaker moving ``y_0 + r(t)``, its
   force sensor reading the rod's force on the shaker (``f_e``).

Predictions:

* :func:`predicted_hybrid`: Eq. (12) for the linearized plant, exactly: each
  cylinder ``y = P(s) Z(s) u + Q(s) f`` (``P = Y/U``, ``Q = Y/F`` of the
  4-state model of Eq. 5 at ``y_0``; ``Z`` the zero-order hold
  ``(1 - e^{-sT})/(sT)``), the 4-channel law of :mod:`pneu_sim.control.four_channel` with
  its remote terms ``e^{-s T_d}`` late.  In the paper's notation this is
  Eq. (12) with ``Z = 1/(P Z)`` and the "1" of the force paths replaced by
  ``Q/(P Z)`` (newtons to volts; ``1/K_F`` at DC);
* :func:`ideal_hybrid`: the paper's Eq. (13) (``h11 = Z_s / C_f`` with
  ``Z_s`` the inverse of Eq. 8, ``h12 = 1``, ``h21 = -1``, ``h22 = 0``), with
  delay its Eq. (15) (``h12 = e^{-sT_d}``, ``h21 = -e^{-sT_d}``, h11 kept
  from Eq. 13).

``python -m pneu_sim.transparency [--gains sim] [--delay 0] [--plot FILE.png] [--json]``
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model

import argparse
import json
import math
import sys
from dataclasses import dataclass

import numpy as np

from pneu_sim.analysis.plots import plot_hybrid
from pneu_sim.base.cli import check_writable, run_command
from pneu_sim.base.errors import ScenarioError

#: The operator's band, Hz.
BAND_HZ = (0.1, 20.0)
#: Names and units of the four elements.
ELEMENTS = (("h11", "N/m"), ("h12", "-"), ("h21", "-"), ("h22", "m/N"))


@dataclass(frozen=True)
class Multisine:
    """Periodic excitation ``r(t) = sum_k a_k cos(2 pi k t / T_p + phi_k)``.

    Attributes
    ----------
    period_s : float
        ``T_p``, s; the frequency resolution is ``1 / T_p``.
    lines : ndarray of int
        Harmonic numbers ``k`` (excited frequencies ``k / T_p``).
    amplitudes : ndarray
        ``a_k`` in the unit of the signal (m here).
    phases_rad : ndarray
        ``phi_k``.
    """

    period_s: float
    lines: np.ndarray
    amplitudes: np.ndarray
    phases_rad: np.ndarray

    def __post_init__(self) -> None:
        if not (math.isfinite(self.period_s) and self.period_s > 0.0):
            raise ValueError("period_s must be > 0")
        if not (self.lines.shape == self.amplitudes.shape == self.phases_rad.shape and self.lines.ndim == 1):
            raise ValueError("lines, amplitudes and phases_rad must be 1-D of the same length")
        if self.lines.size == 0 or np.any(self.lines < 1) or np.unique(self.lines).size != self.lines.size:
            raise ValueError("lines must be distinct integers >= 1")

    @property
    def frequencies_Hz(self) -> np.ndarray:
        return self.lines / self.period_s

    def __call__(self, t_s: float) -> tuple[float, float]:
        """``r(t)`` and ``dr/dt``."""
        w = 2.0 * math.pi * self.lines / self.period_s
        arg = w * t_s + self.phases_rad
        return float(np.dot(self.amplitudes, np.cos(arg))), float(-np.dot(self.amplitudes * w, np.sin(arg)))

    def sample(self, t_s: np.ndarray) -> np.ndarray:
        w = 2.0 * math.pi * self.lines / self.period_s
        return np.cos(np.outer(t_s, w) + self.phases_rad) @ self.amplitudes


def multisine(rms: float, *, band_Hz: tuple[float, float] = BAND_HZ, period_s: float = 10.0,
              lines: int = 32, corner_Hz: float = 2.0, seed: int = 0) -> Multisine:
    """Log-spaced lines over ``band_Hz``, amplitudes rolling off as ``1/(1 + f/corner)``, random phases.

    The roll-off keeps the velocity and the valve flow of a position excitation
    bounded at 20 Hz; ``rms`` is the RMS of the whole signal.
    """
    lo, hi = band_Hz
    if not 0.0 < lo < hi:
        raise ValueError("band_Hz must be 0 < low < high")
    k = np.unique(np.round(np.geomspace(max(1.0, lo * period_s), hi * period_s, lines)).astype(int))
    f = k / period_s
    a = 1.0 / (1.0 + f / corner_Hz)
    a *= rms / math.sqrt(0.5 * np.sum(a ** 2))
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, k.size)
    return Multisine(float(period_s), k, a, phases)


@dataclass(frozen=True)
class Experiment:
    """Uniformly sampled signals of one experiment: ``y_m, y_s`` (m), ``f_h, f_e`` (N)."""

    sample_period_s: float
    y_m: np.ndarray
    f_h: np.ndarray
    y_s: np.ndarray
    f_e: np.ndarray


@dataclass(frozen=True)
class HybridEstimate:
    """H at a set of frequencies.

    Attributes
    ----------
    frequencies_Hz : ndarray (n,)
    H : ndarray (n, 2, 2), complex
    std_error : ndarray (n, 2, 2)
        Standard error of each element's estimate from the spread between
        periods (zeros for a prediction).
    """

    frequencies_Hz: np.ndarray
    H: np.ndarray
    std_error: np.ndarray

    def element(self, name: str) -> np.ndarray:
        i, j = int(name[1]) - 1, int(name[2]) - 1
        return self.H[:, i, j]


def _line_spectra(x: np.ndarray, samples_per_period: int, periods: int, lines: np.ndarray) -> np.ndarray:
    """Per-period DFT of the last ``periods`` whole periods of ``x`` at ``lines``: (periods, n_lines)."""
    need = samples_per_period * periods
    if x.size < need:
        raise ValueError(f"record of {x.size} samples is shorter than {periods} periods of {samples_per_period}")
    seg = x[x.size - need:].reshape(periods, samples_per_period)
    return np.fft.rfft(seg, axis=1)[:, lines]


def identify_hybrid(slave_free: Experiment, master_locked: Experiment, excitation: Multisine,
                    periods: int) -> HybridEstimate:
    """H from two experiments at the excitation's lines, from their last ``periods`` periods.

    Raises
    ------
    ValueError
        Records of different sampling, too short, a period that is not a whole
        number of samples, or inputs that do not determine H at some line.
    """
    if periods < 1:
        raise ValueError("periods must be >= 1")
    dt = slave_free.sample_period_s
    if not math.isclose(dt, master_locked.sample_period_s, rel_tol=1e-9):
        raise ValueError("the two experiments are sampled differently")
    n_per = excitation.period_s / dt
    if abs(n_per - round(n_per)) > 1e-6:
        raise ValueError(f"the excitation period {excitation.period_s} s is not a whole number of samples")
    n_per = int(round(n_per))
    if np.max(excitation.lines) >= n_per // 2:
        raise ValueError("an excited line is above the Nyquist frequency")
    spectra = []
    for ex in (slave_free, master_locked):
        u = [_line_spectra(s, n_per, periods, excitation.lines) for s in (ex.y_m, ex.f_e)]
        y = [_line_spectra(s, n_per, periods, excitation.lines) for s in (ex.f_h, -ex.y_s)]
        spectra.append((np.stack(u, -1), np.stack(y, -1)))  # (periods, lines, 2)
    (u1, y1), (u2, y2) = spectra
    # columns = experiments: U[p, k] = [[ym1, ym2], [fe1, fe2]], F[p, k] = [[fh1, fh2], [-ys1, -ys2]]
    u_mat = np.stack([u1, u2], -1)
    f_mat = np.stack([y1, y2], -1)
    u_mean, f_mean = u_mat.mean(0), f_mat.mean(0)
    rows = np.max(np.abs(u_mean), axis=2, keepdims=True)  # each input row to its own scale (m, N)
    cond = np.linalg.cond(u_mean / np.where(rows > 0, rows, 1.0))
    if not np.all(np.isfinite(cond)) or np.max(cond) > 1e8:
        raise ValueError("the two experiments' inputs do not determine H (singular at some line)")
    h = f_mean @ np.linalg.inv(u_mean)
    if periods > 1:
        per = f_mat @ np.linalg.inv(u_mat)
        err = np.sqrt(np.sum(np.abs(per - per.mean(0)) ** 2, axis=0) / ((periods - 1) * periods))
    else:
        err = np.full(h.shape, np.nan)
    return HybridEstimate(excitation.frequencies_Hz.astype(float), h, err)


# --- predictions -----------------------------------------------------------------------------

def _plant_responses(model: Model, y0_m: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``P = Y/U`` (m/V) and ``Q = Y/F`` (m/N) of the linearized cylinder at ``y0_m``."""
    from pneu_sim.analysis.linearize import linearize

    lin = linearize(model.cylinder, model.valve, y0_m, 0.0)
    e = np.array([0.0, 0.0, 1.0 / model.cylinder.mass_kg, 0.0])
    eye = np.eye(4)
    p = np.empty(s.size, complex)
    q = np.empty(s.size, complex)
    for i, si in enumerate(s):
        x = np.linalg.solve(si * eye - lin.A, np.column_stack([lin.B, e]))
        p[i], q[i] = x[3, 0], x[3, 1]
    return p, q


def predicted_hybrid(model: Model, gains, delay_s: float, frequencies_Hz: np.ndarray,
                     y0_m: float | None = None, zoh: bool = True) -> HybridEstimate:
    """H of the linearized teleoperator (Eq. 12 generalized; see the module notes).

    Parameters
    ----------
    model : pneu_sim.config.loader.Model
    gains : pneu_sim.control.four_channel.FourChannelGains
    delay_s : float
        One-way delay, s.
    frequencies_Hz : array
    y0_m : float, optional
        Set point (default: the middle of the stroke).
    zoh : bool
        Include the zero-order hold of the sampled controller.
    """
    f = np.asarray(frequencies_Hz, dtype=float)
    s = 2j * math.pi * f
    y0 = 0.5 * model.cylinder.stroke_m if y0_m is None else y0_m
    p, q = _plant_responses(model, y0, s)
    period = model.period_ns / 1e9
    if zoh:
        p = p * (1.0 - np.exp(-s * period)) / (s * period)
    e = np.exp(-s * delay_s)
    g = gains
    m = np.zeros((f.size, 2, 2), complex)
    n = np.zeros((f.size, 2, 2), complex)
    m[:, 0, 0] = p * g.c6 + q
    m[:, 0, 1] = -p * g.c4 * e
    m[:, 1, 0] = -p * g.c3 * e
    m[:, 1, 1] = 1.0 + p * g.cs
    n[:, 0, 0] = 1.0 + p * g.cm
    n[:, 0, 1] = p * g.c2 * e
    n[:, 1, 0] = p * g.c1 * e
    n[:, 1, 1] = -(p * g.c5 + q)
    h = np.linalg.solve(m, n)
    h[:, 1, :] *= -1.0  # second output is -y_s
    return HybridEstimate(f, h, np.zeros(h.shape))


def ideal_hybrid(model: Model, force_gain_V_per_N: float, delay_s: float, frequencies_Hz: np.ndarray,
                 y0_m: float | None = None) -> HybridEstimate:
    """The paper's Eq. (13) (and with delay Eq. 15): h11 = Z_s/C_f, h12 = e^{-sT}, h21 = -e^{-sT}, h22 = 0."""
    from pneu_sim.analysis.linearize import linearize

    f = np.asarray(frequencies_Hz, dtype=float)
    s = 2j * math.pi * f
    y0 = 0.5 * model.cylinder.stroke_m if y0_m is None else y0_m
    lin = linearize(model.cylinder, model.valve, y0, 0.0)
    w = lin.omega0_rad_s
    z_s = s * (s * s + 2.0 * lin.xi * w * s + w * w) / lin.lam  # inverse of Eq. (8), V/m
    e = np.exp(-s * delay_s)
    h = np.zeros((f.size, 2, 2), complex)
    h[:, 0, 0] = z_s / force_gain_V_per_N
    h[:, 0, 1] = e
    h[:, 1, 0] = -e
    return HybridEstimate(f, h, np.zeros(h.shape))


# --- experiments on the simulator ---------------------------------------------------------------

@dataclass(frozen=True)
class Rig:
    """The test rig of the two experiments.

    Attributes
    ----------
    position_rms_m : float
        RMS of the hand's excursion in the slave-free experiment, m.
    shaker_rms_m : float
        RMS of the shaker's excursion in the master-locked experiment, m.
    shaker_stiffness_N_per_m, shaker_damping_Ns_per_m : float
        Coupling of the shaker to the slave's rod.
    grip_stiffness_N_per_m, grip_damping_Ns_per_m : float
        The grip that locks the master (with the hand's mass).
    period_s : float
        Excitation period, s (resolution 1/period).
    settle_periods, periods : int
        Periods discarded (transient), then periods analysed.
    """

    position_rms_m: float = 1.0e-3
    shaker_rms_m: float = 1.0e-3
    shaker_stiffness_N_per_m: float = 2000.0
    shaker_damping_Ns_per_m: float = 20.0
    grip_stiffness_N_per_m: float = 2.0e4
    grip_damping_Ns_per_m: float = 200.0
    period_s: float = 10.0
    settle_periods: int = 1
    periods: int = 2

    def __post_init__(self) -> None:
        for name in ("position_rms_m", "shaker_rms_m", "shaker_stiffness_N_per_m", "grip_stiffness_N_per_m",
                     "period_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v!r}")
        if self.settle_periods < 0 or self.periods < 1:
            raise ValueError("settle_periods must be >= 0 and periods >= 1")


def _offset(y0: float, r: Multisine):
    def ref(t: float) -> tuple[float, float]:
        x, dx = r(t)
        return y0 + x, dx
    return ref


def run_experiments(model: Model, gains: str, delay_s: float, *, architecture: str = "4ch", rig: Rig = Rig(),
                    y0_m: float | None = None, seed: int = 0) -> tuple[Experiment, Experiment, Multisine]:
    """The slave-free and master-locked experiments on the nonlinear simulator."""
    import dataclasses

    from pneu_sim.config.scenario import Scenario
    from pneu_sim.drivers.sim_plant import SimulatedCylinder
    from pneu_sim.model.hand import HandParams
    from pneu_sim.studies.simulate import Simulation

    y0 = 0.5 * model.cylinder.stroke_m if y0_m is None else y0_m
    duration = rig.period_s * (rig.settle_periods + rig.periods)
    period = model.period_ns / 1e9
    scenario = Scenario("free", delay_s, gains=gains, architecture=architecture, duration_s=duration - period)
    cyl, valve, sub = model.cylinder, model.valve, model.substeps
    hand = model.hand
    grip = dataclasses.replace(hand, stiffness_N_per_m=rig.grip_stiffness_N_per_m,
                               damping_Ns_per_m=rig.grip_damping_Ns_per_m)
    shaker = HandParams(rig.shaker_stiffness_N_per_m, rig.shaker_damping_Ns_per_m, 0.0, y0, 0.0, 0.0, 0.0)
    r_hand = multisine(rig.position_rms_m, period_s=rig.period_s, seed=seed)
    r_shaker = dataclasses.replace(r_hand, amplitudes=r_hand.amplitudes * (rig.shaker_rms_m / rig.position_rms_m))
    rigs = (
        (SimulatedCylinder(cyl, valve, y0, hand=hand, reference=_offset(y0, r_hand), substeps=sub),
         SimulatedCylinder(cyl, valve, y0, substeps=sub)),
        (SimulatedCylinder(cyl, valve, y0, hand=grip, reference=lambda t: (y0, 0.0), substeps=sub),
         SimulatedCylinder(cyl, valve, y0, hand=shaker, reference=_offset(y0, r_shaker), substeps=sub,
                           load_reaction=True)),
    )
    out = []
    for drivers in rigs:
        run = Simulation(scenario, model, drivers=drivers, rest_position_m=y0).run()
        out.append(Experiment(period, run.master.position_m - y0, run.master.force_N,
                              run.slave.position_m - y0, run.slave.force_N))
    return out[0], out[1], r_hand


@dataclass(frozen=True)
class Comparison:
    """Identified H beside the two predictions, for one configuration."""

    gains: str
    delay_s: float
    identified: HybridEstimate
    linear: HybridEstimate
    ideal: HybridEstimate
    linear_dense: HybridEstimate
    ideal_dense: HybridEstimate

    def errors(self) -> dict[str, dict[str, float]]:
        """Per element: median relative magnitude error (vs the linear model) and median phase error, deg.

        For h22 (zero ideally) the magnitude error is relative to the largest
        linear-model |h22| over the band.
        """
        out = {}
        for name, _unit in ELEMENTS:
            hi, hl = self.identified.element(name), self.linear.element(name)
            scale = np.abs(hl) if name != "h22" else np.full(hl.shape, np.max(np.abs(hl)))
            rel = np.abs(hi - hl) / scale
            dphi = np.degrees(np.abs(np.angle(hi / hl)))
            out[name] = {"median_rel_error": float(np.median(rel)), "max_rel_error": float(np.max(rel)),
                         "median_phase_error_deg": float(np.median(dphi))}
        return out

    def to_json(self) -> dict:
        def pack(est: HybridEstimate) -> dict:
            return {name: {"abs": np.abs(est.element(name)).tolist(),
                           "phase_deg": np.degrees(np.angle(est.element(name))).tolist()}
                    for name, _ in ELEMENTS}
        return {"gains": self.gains, "delay_s": self.delay_s,
                "frequencies_Hz": self.identified.frequencies_Hz.tolist(),
                "identified": pack(self.identified), "linear_model": pack(self.linear),
                "paper_eq13_15": pack(self.ideal), "errors": self.errors()}


def compare(model: Model, gains: str, delay_s: float, *, architecture: str = "4ch", rig: Rig = Rig()) -> Comparison:
    """Identify H on the simulator and compute both predictions at the same lines."""
    from pneu_sim.config.scenario import Scenario
    from pneu_sim.control.law import linear_gains

    Scenario("free", delay_s, gains=gains, architecture=architecture)  # the scenario's checks, naming the flags
    fg = linear_gains(model, architecture, gains)
    free, locked, exc = run_experiments(model, gains, delay_s, architecture=architecture, rig=rig)
    ident = identify_hybrid(free, locked, exc, rig.periods)
    f = ident.frequencies_Hz
    dense = np.geomspace(BAND_HZ[0], BAND_HZ[1], 600)
    cf = model.gain_sets[gains].force_gain_V_per_N
    return Comparison(gains, delay_s, ident, predicted_hybrid(model, fg, delay_s, f),
                      ideal_hybrid(model, cf, delay_s, f), predicted_hybrid(model, fg, delay_s, dense),
                      ideal_hybrid(model, cf, delay_s, dense))


def command(argv: list[str] | None) -> int:
    from pneu_sim.config.loader import load_model

    parser = argparse.ArgumentParser(prog="python -m pneu_sim.transparency", description=__doc__.split("\n\n")[0])
    parser.add_argument("--gains", default="sim")
    parser.add_argument("--arch", default="4ch")
    parser.add_argument("--delay", default="0", help="one-way delay, s")
    parser.add_argument("--params-dir", default=None)
    parser.add_argument("--plot", default=None, metavar="FILE.png")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    try:
        delay = float(args.delay)
    except ValueError:
        raise ScenarioError("--delay", f"not a number: {args.delay!r}") from None
    if not (math.isfinite(delay) and 0.0 <= delay <= 1.0):
        raise ScenarioError("--delay", "must be in [0, 1] s")
    if args.plot is not None:
        check_writable("--plot", args.plot, ".png")
    model = load_model(args.params_dir)
    if args.gains not in model.gain_sets:
        raise ScenarioError("--gains", f"unknown gain set {args.gains!r}; choose one of "
                            f"{', '.join(sorted(model.gain_sets))}")
    from pneu_sim.config.scenario import Scenario

    Scenario("free", delay, gains=args.gains, architecture=args.arch)
    cmp = compare(model, args.gains, delay, architecture=args.arch)
    if args.plot is not None:
        plot_hybrid([cmp], args.plot, elements=ELEMENTS, band_Hz=BAND_HZ)
    if args.json:
        print(json.dumps(cmp.to_json()))
        return 0
    print(f"hybrid matrix, gains {args.gains}, {args.arch}, delay {delay:g} s: identified on the simulator "
          f"vs the linearized model (Eq. 12) at {cmp.identified.frequencies_Hz.size} lines "
          f"{cmp.identified.frequencies_Hz[0]:g}-{cmp.identified.frequencies_Hz[-1]:g} Hz")
    for name, e in cmp.errors().items():
        print(f"  {name}: median |error| {100 * e['median_rel_error']:.1f} % (max {100 * e['max_rel_error']:.1f} %), "
              f"median phase error {e['median_phase_error_deg']:.1f} deg")
    for fr in (0.1, 1.0, 10.0, 20.0):
        i = int(np.argmin(np.abs(cmp.identified.frequencies_Hz - fr)))
        vals = ", ".join(f"{n} {abs(cmp.identified.element(n)[i]):.3g} ({abs(cmp.linear.element(n)[i]):.3g}, "
                         f"Eq.13 {abs(cmp.ideal.element(n)[i]):.3g})" for n, _ in ELEMENTS)
        print(f"  |h| at {cmp.identified.frequencies_Hz[i]:g} Hz, identified (linear model, paper): {vals}")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
