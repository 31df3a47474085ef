"""Fit Eq. (4) to a servovalve characterization table and write the parameter file.

``python -m pneu_sim.fit_valve TABLE.csv [--out FILE.yaml] [--map FILE.png] [--degree-u N] [--degree-p M]``

TABLE.csv has the header ``u_V,P_Pa,q_kg_per_s`` (input voltage, absolute
chamber pressure, mass flow rate into the chamber) and one sample a row; the
table that ships in ``params/valve_table.csv`` comes from the physical stand-in
(:mod:`pneu_sim.tools.valve_table`).  The fit is least squares with N = M = 3 by
default (the paper's choice).  Writes the coefficients as a ROS 2 parameter
file (default ``params/valve_fit.yaml``, which the simulator reads), prints
RMS and maximum error, and draws the error map of the paper's Fig. 3.
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

from pneu_sim.base.cli import check_writable, run_command, write_atomic
from pneu_sim.base.errors import ParameterError, ScenarioError
from pneu_sim.model.params import params_dir
from pneu_sim.model.valve import FitReport, ValvePolynomial, fit_polynomial

COLUMNS = ("u_V", "P_Pa", "q_kg_per_s")


def read_table(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a characterization CSV; raise :class:`ParameterError` naming file and line."""
    src = str(path)
    try:
        fh = open(path, newline="")
    except OSError as exc:
        raise ParameterError(src, "", f"cannot read file ({exc.strerror})") from None
    with fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None or tuple(h.strip() for h in header) != COLUMNS:
            raise ParameterError(src, "line 1", f"header must be {','.join(COLUMNS)}")
        rows = []
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != 3:
                raise ParameterError(src, f"line {lineno}", f"expected 3 columns, got {len(row)}")
            try:
                vals = [float(c) for c in row]
            except ValueError:
                raise ParameterError(src, f"line {lineno}", "not a number") from None
            if not all(math.isfinite(v) for v in vals):
                raise ParameterError(src, f"line {lineno}", "non-finite value")
            if vals[1] <= 0:
                raise ParameterError(src, f"line {lineno}", "pressure must be absolute, > 0 Pa")
            rows.append(vals)
    if not rows:
        raise ParameterError(src, "", "no samples")
    arr = np.array(rows)
    return arr[:, 0], arr[:, 1], arr[:, 2]


def parameter_file_text(report: FitReport, source: str) -> str:
    """The ROS 2 parameter file holding a fit."""
    p = report.polynomial
    coeffs = ", ".join(_yaml_float(c) for c in p.coefficients)
    return (
        "# Eq. (4) servovalve flow polynomial, written by `python -m pneu_sim.fit_valve`.\n"
        f"# Fitted to {source} ({report.n_samples} samples).\n"
        "# q(u, P) = sum_ij c_ij (u/u_scale)^i ((P - p_center)/p_halfwidth)^j, kg/s,\n"
        "# c_ij row-major, i = power of u (0..degree_u), j = power of P (0..degree_p).\n"
        f"# Fit error: RMS {report.rms_error_kg_per_s:.4g} kg/s, max {report.max_error_kg_per_s:.4g} kg/s "
        f"(max |q| in table {report.max_flow_kg_per_s:.4g} kg/s).\n"
        "/**:\n"
        "  ros__parameters:\n"
        "    valve_fit:\n"
        f"      degree_u: {p.degree_u}\n"
        f"      degree_p: {p.degree_p}\n"
        f"      u_scale_V: {_yaml_float(p.u_scale_V)}\n"
        f"      p_center_Pa: {_yaml_float(p.p_center_Pa)}\n"
        f"      p_halfwidth_Pa: {_yaml_float(p.p_halfwidth_Pa)}\n"
        f"      rated_input_V: {_yaml_float(p.rated_input_V)}\n"
        f"      coefficients: [{coeffs}]\n"
    )


def _yaml_float(x: float) -> str:
    """Shortest round-trip text of ``x`` that YAML 1.1 (PyYAML, ROS 2) reads as a float."""
    text = repr(float(x))
    if "e" in text and "." not in text.split("e")[0]:
        mant, exp = text.split("e")
        text = f"{mant}.0e{exp}"
    if "e" in text and text.split("e")[1][0] not in "+-":
        mant, exp = text.split("e")
        text = f"{mant}e+{exp}"
    return text


def draw_error_map(report: FitReport, u: np.ndarray, pressure: np.ndarray, q: np.ndarray,
                   path: Path) -> None:
    """PNG in the style of Fig. 3: fit error over the (u, P) plane, beside the characteristic."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    err = report.polynomial(u, pressure) - q
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for level in np.unique(np.round(np.linspace(u.min(), u.max(), 9), 6)):
        sel = np.isclose(u, level)
        if sel.any():
            order = np.argsort(pressure[sel])
            ax0.plot(pressure[sel][order] / 1e5, q[sel][order] * 1e3, "k.", ms=2)
            ax0.plot(pressure[sel][order] / 1e5,
                     report.polynomial(u[sel][order], pressure[sel][order]) * 1e3, "-",
                     label=f"u = {level:g} V")
    ax0.axhline(0.0, color="0.6", lw=0.8)
    ax0.set_xlabel("chamber pressure P (bar abs)")
    ax0.set_ylabel("mass flow rate q (g/s)")
    ax0.set_title("characteristic: table (dots), Eq. (4) fit (lines)")
    ax0.legend(fontsize=7, ncol=2)
    sc = ax1.tricontourf(u, pressure / 1e5, err * 1e3, levels=21, cmap="RdBu_r")
    fig.colorbar(sc, ax=ax1, label="fit error q_fit - q (g/s)")
    ax1.set_xlabel("input voltage u (V)")
    ax1.set_ylabel("chamber pressure P (bar abs)")
    ax1.set_title(f"Eq. (4) fit error, N = {report.polynomial.degree_u}, M = "
                  f"{report.polynomial.degree_p}: RMS {report.rms_error_kg_per_s * 1e3:.3g} g/s, "
                  f"max {report.max_error_kg_per_s * 1e3:.3g} g/s")
    ax1.title.set_fontsize(9)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name("." + path.name + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)


def _fit_problem(poly: ValvePolynomial, pressure: np.ndarray) -> str | None:
    from pneu_sim.config.loader import valve_problem
    from pneu_sim.model.plant import CylinderParams

    lo, hi = float(pressure.min()), float(pressure.max())
    # only the supply/exhaust range of the table matters here
    cyl = CylinderParams(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, hi, lo)
    return valve_problem(poly, cyl)


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.fit_valve",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("table", type=Path, help="CSV with columns u_V,P_Pa,q_kg_per_s")
    parser.add_argument("--out", type=Path, default=None, help="parameter file to write "
                        "(default params/valve_fit.yaml)")
    parser.add_argument("--map", type=Path, default=None, help="error map PNG to draw")
    parser.add_argument("--degree-u", type=int, default=3)
    parser.add_argument("--degree-p", type=int, default=3)
    args = parser.parse_args(argv)
    if not 0 <= args.degree_u <= 8:
        raise ScenarioError("--degree-u", "must be in 0..8")
    if not 0 <= args.degree_p <= 8:
        raise ScenarioError("--degree-p", "must be in 0..8")
    out = args.out if args.out is not None else params_dir() / "valve_fit.yaml"
    check_writable("--out", out)
    if args.map is not None:
        check_writable("--map", args.map, ".png")
    u, pressure, q = read_table(args.table)
    try:
        report = fit_polynomial(u, pressure, q, degree_u=args.degree_u, degree_p=args.degree_p)
    except ValueError as exc:
        raise ParameterError(str(args.table), "", str(exc)) from None
    problem = _fit_problem(report.polynomial, pressure)
    if problem:
        raise ParameterError(str(args.table), "", f"the fitted characteristic is unusable: {problem}")
    text = parameter_file_text(report, args.table.name)
    if args.map is not None:
        draw_error_map(report, u, pressure, q, args.map)
    write_atomic(out, text)
    print(f"fitted Eq. (4) with N = {args.degree_u}, M = {args.degree_p} to {report.n_samples} samples")
    print(f"RMS error {report.rms_error_kg_per_s:.4g} kg/s, max error {report.max_error_kg_per_s:.4g} kg/s "
          f"({100 * report.rms_error_kg_per_s / report.max_flow_kg_per_s:.2f} % and "
          f"{100 * report.max_error_kg_per_s / report.max_flow_kg_per_s:.2f} % of max |q|)")
    print(f"wrote {out}" + (f" and {args.map}" if args.map is not None else ""))
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
