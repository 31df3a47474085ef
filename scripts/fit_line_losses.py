"""Fit the hose model's frequency-dependent loss states to the exact laminar line.

    bash scripts/dev.sh python scripts/fit_line_losses.py [--check]

The model is :mod:`pneu_sim.model.lines` with ``losses: frequency-dependent``, written here in the frequency
domain at rest (uniform mean pressure ``p``, ``a_v = mu r T / (p R^2)``, ``x = sqrt(a_v)``), on the segments
the kernel uses (:func:`pneu_sim.model.lines.auto_segments` at the 0.5 ms substep):

* link ``i``: ``(A / dx)(p_i - p_{i+1}) = Z(s) q_i`` with
  ``Z = s (1 + kappa) + 8 a_v + sum_k g_k s / (s + lambda_k)``, ``g_k = x (u_k + v_k x)``,
  ``kappa = x (u_3 + v_3 x)``;
* node ``j``: ``s sigma_j = (r T / (A dx)) (q_{j-1} - q_j)`` (twice at the valve end's half cell),
  ``pi_j = sigma_j (gamma - (gamma - 1) mu / (s + mu))``;
* the links see ``p = M pi``: 7/6 of a node's own value less 1/12 of each neighbour's (the valve end
  mirrored), the chamber's pressure at node N (its volume the last half cell of adiabatic hose air).

The target is the exact line (:mod:`pneu_sim.model.line_exact`) of 2, 5 and 10 m x 4 mm hoses at 1, 2, 3 and
5 bar: the blocked end's ``|p_L / p_0|`` from 1 to 200 Hz.  The fit is least squares on the relative
amplitude errors, then minimax (Powell on the p-norm, p = 8 and 32 on 100 frequencies, then 64 on 400).
``--check`` only evaluates the constants of ``lines.py``: the worst amplitude error and, from the poles of the
same model (Newton on the determinant with the port pressure held), the first three modes' errors, blocked
and open, against the targets (2 % in frequency, 15 % in decay rate).  The kernel's own linearization is
checked against the same references by tests/pneu_sim/test_sim_line_losses.py.
"""
from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from pneu_sim.config.loader import load_model
from pneu_sim.model import line_exact as E
from pneu_sim.model import lines as L
from pneu_sim.model.params import params_dir

SUBSTEP_S = 0.5e-3
LENGTHS_M = (2.0, 5.0, 10.0)
PRESSURES_BAR = (1.0, 2.0, 3.0, 5.0)
START = np.array([math.log(130.0), math.log(900.0), 20.0, 1.0, 60.0, 1.0, 0.025, 0.003, math.log(28.0)])
"""Initial guess: log lambda_1, log lambda_2 (1/s), u_1, v_1, u_2, v_2, u_3, v_3, log mu (1/s)."""


class Ladder:
    """The lumped line of one length on its kernel segments, in the frequency domain."""

    def __init__(self, length_m: float, model, gas: L.LineGas) -> None:
        self.line = L.LineParams(length_m, L.FIT_DIAMETER_M)
        self.n = L.auto_segments(self.line, gas, model.cylinder, SUBSTEP_S)
        self.gamma = gas.polytropic_index
        self.rt = model.cylinder.gas_constant_J_per_kgK * model.cylinder.temperature_K
        self.k_cyl = model.cylinder.polytropic_index
        self.a = self.line.area_m2
        self.dx = length_m / self.n
        n = self.n
        m = np.zeros((n + 1, n + 1))
        for j in range(n):
            m[j, j] = L.CORRECTION_SELF
            if j == 0:
                m[0, 1] -= 2.0 * L.CORRECTION_NEIGHBOUR
            else:
                m[j, j - 1] -= L.CORRECTION_NEIGHBOUR
                m[j, j + 1] -= L.CORRECTION_NEIGHBOUR
        m[n, n] = 1.0
        diff = np.zeros((n, n + 1))
        diff[np.arange(n), np.arange(n)] = 1.0
        diff[np.arange(n), np.arange(n) + 1] = -1.0
        inc = np.zeros((n + 1, n))
        inc[np.arange(1, n + 1), np.arange(n)] += 1.0
        inc[np.arange(n), np.arange(n)] -= 1.0
        self.m = m
        self.bdm = inc @ diff @ m

    def capacitance(self, end_volume_m3: float) -> np.ndarray:
        cap = np.full(self.n + 1, self.rt / (self.a * self.dx))
        cap[0] *= 2.0
        cap[self.n] = self.k_cyl * self.rt / (end_volume_m3 + 0.5 * self.a * self.dx * self.k_cyl / self.gamma)
        return cap

    def nodal(self, s: np.ndarray, a_v: float, th: np.ndarray, end_volume_m3: float) -> np.ndarray:
        """The nodal matrices in ``[pi_0 .. pi_{N-1}, P]`` at each ``s`` (leading axis)."""
        lam1, lam2, mu = math.exp(th[0]), math.exp(th[1]), math.exp(th[8])
        x = math.sqrt(a_v)
        g1, g2 = x * (th[2] + th[3] * x), x * (th[4] + th[5] * x)
        kappa = x * (th[6] + th[7] * x)
        z = s * (1.0 + kappa) + 8.0 * a_v + g1 * s / (s + lam1) + g2 * s / (s + lam2)
        k = self.gamma - (self.gamma - 1.0) * mu / (s + mu)
        cap = self.capacitance(end_volume_m3)
        mat = -(cap[None, :, None] * self.bdm[None, :, :]) * ((self.a / self.dx) / z)[:, None, None]
        diag = np.empty((s.size, self.n + 1), dtype=complex)
        diag[:, :self.n] = (s / k)[:, None]
        diag[:, self.n] = s
        idx = np.arange(self.n + 1)
        mat[:, idx, idx] += diag
        return mat

    def response(self, f_Hz: np.ndarray, a_v: float, th: np.ndarray) -> np.ndarray:
        """Blocked end, ``P / p_0`` (driven in flow at the port: the same ratio as driven in pressure)."""
        s = 2j * math.pi * f_Hz
        mat = self.nodal(s, a_v, th, 0.0)
        rhs = np.zeros((s.size, self.n + 1, 1), dtype=complex)
        rhs[:, 0, 0] = self.capacitance(0.0)[0]
        p = np.linalg.solve(mat, rhs)[..., 0] @ self.m.T
        return p[:, self.n] / p[:, 0]

    def pole(self, s0: complex, a_v: float, th: np.ndarray, end_volume_m3: float) -> complex:
        """The pole near ``s0`` with the port's pressure held (Newton on the determinant)."""
        def det(s: complex) -> complex:
            mat = self.nodal(np.array([s]), a_v, th, end_volume_m3)[0]
            mat[0] = self.m[0]
            sign, log = np.linalg.slogdet(mat)
            return complex(sign * np.exp(log - self.n * math.log(abs(s0))))
        s = complex(s0)
        for _ in range(40):
            h = 1e-6 * abs(s)
            step = det(s) / ((det(s + h) - det(s - h)) / (2.0 * h))
            s -= step
            if abs(step) < 1e-10 * abs(s):
                break
        return s


class Problem:
    def __init__(self, points: int) -> None:
        model = load_model()
        gas = L.load_lines(params_dir() / "lines.yaml").gas
        self.f = np.linspace(1.0, 200.0, points)
        self.ladders = {length: Ladder(length, model, gas) for length in LENGTHS_M}
        self.cases = []
        for length in LENGTHS_M:
            line = self.ladders[length].line
            for bar in PRESSURES_BAR:
                tube = E.TubeAir.from_params(line, gas, model.cylinder, bar * 1e5)
                self.cases.append((length, tube.viscous_rate_per_s, tube,
                                   np.abs(E.frequency_response(self.f, tube, "blocked"))))

    def errors(self, th: np.ndarray) -> np.ndarray:
        """Relative amplitude errors, every case and frequency."""
        return np.concatenate([np.abs(self.ladders[length].response(self.f, a_v, th)) / exact - 1.0
                               for length, a_v, _tube, exact in self.cases])

    def mode_errors(self, th: np.ndarray) -> tuple[float, float]:
        """Worst relative error of the first three modes' natural frequency and decay rate, both ends."""
        worst_f = worst_d = 0.0
        for length, a_v, tube, _exact in self.cases:
            for end, volume in (("blocked", 0.0), ("open", 1e3)):
                for mode in E.modes(tube, end, 3):
                    s0 = complex(-mode.decay_rate_per_s, 2.0 * math.pi * mode.damped_frequency_Hz)
                    s = self.ladders[length].pole(s0, a_v, th, volume)
                    worst_f = max(worst_f, abs(abs(s) / (2.0 * math.pi * mode.natural_frequency_Hz) - 1.0))
                    worst_d = max(worst_d, abs(-s.real / mode.decay_rate_per_s - 1.0))
        return worst_f, worst_d


def shipped() -> np.ndarray:
    (u1, v1), (u2, v2) = L.FRICTION_WEIGHTS
    return np.array([math.log(L.FRICTION_RATES_PER_S[0]), math.log(L.FRICTION_RATES_PER_S[1]), u1, v1, u2, v2,
                     *L.INERTANCE_WEIGHT, math.log(L.HEAT_RATE_PER_S)])


def report(problem: Problem, th: np.ndarray) -> None:
    worst_f, worst_d = problem.mode_errors(th)
    print(f"frequency response: worst {100 * np.max(np.abs(problem.errors(th))):.2f} % (1-200 Hz, "
          f"{problem.f.size} points); modes: frequency {100 * worst_f:.2f} %, decay rate {100 * worst_d:.2f} %")


def fit() -> np.ndarray:
    from scipy import optimize

    best = START
    for points, norms in ((100, (8, 32)), (400, (64,))):
        problem = Problem(points)
        best = optimize.least_squares(problem.errors, best, x_scale="jac", max_nfev=400).x
        for p in norms:
            def objective(th: np.ndarray, p: int = p, problem: Problem = problem) -> float:
                return float(np.sum(np.abs(problem.errors(th)) ** p) ** (1.0 / p))
            best = optimize.minimize(objective, best, method="Powell", options={"maxfev": 3000}).x
            print(f"{points} points, p = {p}: worst {100 * np.max(np.abs(problem.errors(best))):.2f} %",
                  file=sys.stderr, flush=True)
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="evaluate lines.py's constants only")
    args = parser.parse_args(argv)
    th = shipped() if args.check else fit()
    if not args.check:
        print(f"FRICTION_RATES_PER_S = ({math.exp(th[0]):.4g}, {math.exp(th[1]):.4g})")
        print(f"FRICTION_WEIGHTS = (({th[2]:.4g}, {th[3]:.4g}), ({th[4]:.4g}, {th[5]:.4g}))")
        print(f"INERTANCE_WEIGHT = ({th[6]:.4g}, {th[7]:.4g})")
        print(f"HEAT_RATE_PER_S = {math.exp(th[8]):.4g}")
    report(Problem(400), th)
    return 0


if __name__ == "__main__":
    sys.exit(main())
