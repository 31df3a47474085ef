"""Servovalve stand-in characteristic and the Eq. (4) fit."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pneu_sim.model.params import load, params_dir
from pneu_sim.model.plant import CylinderParams
from pneu_sim.model.valve import (
    ValveParams,
    ValvePolynomial,
    balance_pressure,
    design_matrix,
    fit_polynomial,
    physical_flow,
)
from pneu_sim.tools.fit_valve import read_table


@pytest.fixture(scope="module")
def physical():
    base = params_dir()
    valve = load(ValveParams, base / "valve.yaml", "valve")
    plant = load(CylinderParams, base / "plant.yaml", "plant")
    return lambda u, p: physical_flow(u, p, valve, plant.supply_pressure_Pa, plant.exhaust_pressure_Pa,
                                      plant.temperature_K), plant


@pytest.mark.parametrize("u", [-10.0, -3.0, 0.0, 2.5, 10.0])
def test_physical_zero_flow_at_balance_and_sign(physical, u: float) -> None:
    flow, plant = physical
    pb = balance_pressure(flow, u, plant.exhaust_pressure_Pa, plant.supply_pressure_Pa)
    assert abs(flow(u, pb)) < 1e-12
    assert plant.exhaust_pressure_Pa < pb <= plant.supply_pressure_Pa
    assert flow(u, pb - 1e3) > 0.0 > flow(u, pb + 1e3)  # fills below, empties above balance


def test_physical_null_is_symmetric_and_flow_grows_with_u(physical) -> None:
    flow, plant = physical
    ps = np.linspace(plant.exhaust_pressure_Pa, plant.supply_pressure_Pa, 9)
    us = np.linspace(-10, 10, 21)
    q = np.array([[flow(u, p) for p in ps] for u in us])
    assert np.all(np.diff(q, axis=0) > 0)  # more input, more flow into the chamber
    assert np.all(np.diff(q, axis=1) < 0)  # higher chamber pressure, less flow
    # choked outlet: the null balance sits above the mid pressure, as for a jet-pipe stage
    pb0 = balance_pressure(flow, 0.0, plant.exhaust_pressure_Pa, plant.supply_pressure_Pa)
    assert pb0 > 0.5 * (plant.exhaust_pressure_Pa + plant.supply_pressure_Pa)


def test_fitted_polynomial_balance_and_signs(model) -> None:
    poly = model.valve
    lo, hi = model.cylinder.exhaust_pressure_Pa, model.cylinder.supply_pressure_Pa
    pb = [balance_pressure(poly, u, 0.5 * lo, 1.5 * hi) for u in (-10.0, 0.0, 10.0)]
    assert pb[0] < pb[1] < pb[2]
    # the cubic fit overshoots the physical range by a few percent (docs/model-and-control.md, limits of the model)
    assert 0.9 * lo < pb[0] and pb[2] < 1.05 * hi
    dq_du, dq_dp = poly.derivatives(0.0, pb[1])
    assert dq_du > 0 and dq_dp < 0


def test_fit_recovers_an_exact_cubic() -> None:
    rng = np.random.default_rng(3)
    coef = rng.normal(size=16) * 1e-4
    truth = ValvePolynomial(3, 3, 10.0, 3e5, 2e5, tuple(coef), 10.0)
    u, p = np.meshgrid(np.linspace(-10, 10, 9), np.linspace(1e5, 5e5, 11))
    rep = fit_polynomial(u, p, truth(u, p))
    assert rep.max_error_kg_per_s < 1e-15
    assert_allclose(rep.polynomial(u, p), truth(u, p), rtol=0, atol=1e-15)


def test_raw_coefficients_evaluate_eq4(model) -> None:
    a = model.valve.raw_coefficients()
    for u, p in [(-7.0, 1.3e5), (0.0, 3.9e5), (4.0, 5.0e5)]:
        raw = sum(a[i, j] * u ** i * p ** j for i in range(4) for j in range(4))
        assert_allclose(raw, model.valve(u, p), rtol=1e-7, atol=1e-12)


def test_fit_needs_enough_points() -> None:
    with pytest.raises(ValueError, match="too small"):
        fit_polynomial([1.0, 2.0], [1e5, 2e5], [0.0, 0.0])


def _run(args: list[str], cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pneu_sim.fit_valve", *args], capture_output=True,
                          text=True, cwd=cwd)


def test_fit_command_reproduces_the_shipped_fit(tmp_path: Path) -> None:
    out, png = tmp_path / "fit.yaml", tmp_path / "map.png"
    res = _run([str(params_dir() / "valve_table.csv"), "--out", str(out), "--map", str(png)])
    assert res.returncode == 0, res.stderr
    assert "RMS error" in res.stdout and "max error" in res.stdout
    shipped = load(ValvePolynomial, params_dir() / "valve_fit.yaml", "valve_fit")
    mine = load(ValvePolynomial, out, "valve_fit")
    # Rounding (another CPU, another BLAS kernel) moves a least-squares solution by about cond(A) eps max|c| per
    # coefficient: the u^2 and u^3 coefficients, zero in exact arithmetic, are pure rounding (1e-16, 0.8 % apart
    # between an Intel and an AMD machine).  Allow 100x that bound, on the coefficients and on the fitted map.
    u, p, q = read_table(params_dir() / "valve_table.csv")
    design = design_matrix(u, p, shipped.degree_u, shipped.degree_p, shipped.u_scale_V, shipped.p_center_Pa,
                           shipped.p_halfwidth_Pa)
    bound = 100 * np.linalg.cond(design) * np.finfo(float).eps
    assert bound < 1e-11  # a well-conditioned fit: the bound is tight
    assert mine.degree_u == shipped.degree_u and mine.degree_p == shipped.degree_p
    assert (mine.u_scale_V, mine.p_center_Pa, mine.p_halfwidth_Pa) == \
        (shipped.u_scale_V, shipped.p_center_Pa, shipped.p_halfwidth_Pa)
    assert_allclose(mine.coefficients, shipped.coefficients, rtol=0, atol=bound * max(map(abs, shipped.coefficients)))
    assert_allclose(mine(u, p), shipped(u, p), rtol=0, atol=bound * np.max(np.abs(q)))   # kg/s
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("content, needle", [
    ("u,P,q\n1,2,3\n", "header must be"),
    ("u_V,P_Pa,q_kg_per_s\n1,2\n", "line 2: expected 3 columns"),
    ("u_V,P_Pa,q_kg_per_s\n1,abc,3\n", "line 2: not a number"),
    ("u_V,P_Pa,q_kg_per_s\n1,nan,3\n", "line 2: non-finite"),
    ("u_V,P_Pa,q_kg_per_s\n1,2e5,3\n", "table too small"),
])
def test_fit_command_bad_table(tmp_path: Path, content: str, needle: str) -> None:
    table, out = tmp_path / "t.csv", tmp_path / "fit.yaml"
    table.write_text(content)
    res = _run([str(table), "--out", str(out)])
    assert res.returncode == 2
    assert needle in res.stderr and str(table) in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_fit_command_refuses_a_table_measured_out_of_the_chamber(tmp_path: Path) -> None:
    table = tmp_path / "flipped.csv"
    lines = (params_dir() / "valve_table.csv").read_text().splitlines()
    flipped = [lines[0]] + [",".join(r.split(",")[:2] + [repr(-float(r.split(",")[2]))]) for r in lines[1:]]
    table.write_text("\n".join(flipped) + "\n")
    res = _run([str(table), "--out", str(tmp_path / "fit.yaml")])
    assert res.returncode == 2 and "into the chamber" in res.stderr
    assert not (tmp_path / "fit.yaml").exists()


def test_fit_command_unwritable_outputs(tmp_path: Path) -> None:
    table = str(params_dir() / "valve_table.csv")
    for args, needle in ((["--out", "/nonexistent/f.yaml"], "--out"),
                         (["--out", str(tmp_path / "f.yaml"), "--map", "/nonexistent/m.png"], "--map"),
                         (["--out", str(tmp_path / "f.yaml"), "--map", str(tmp_path / "m.jpg")], "--map")):
        res = _run([table, *args])
        assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr
    assert not list(tmp_path.iterdir())


def test_model_with_an_unusable_fit_is_refused(params_copy: Path) -> None:
    from pneu_sim.base.errors import ParameterError
    from pneu_sim.config.loader import load_model

    f = params_copy / "valve_fit.yaml"
    text = f.read_text()
    start = text.index("coefficients: [") + len("coefficients: [")
    f.write_text(text[:start] + "0.01, " + text[start:].split(", ", 1)[1])  # c00 = 0.01 kg/s: never zero
    with pytest.raises(ParameterError, match="valve_fit.coefficients: no zero flow"):
        load_model(params_copy)


def test_valve_table_command(tmp_path: Path) -> None:
    out = tmp_path / "t.csv"
    res = subprocess.run([sys.executable, "-m", "pneu_sim.valve_table", "--out", str(out), "--points-u", "5",
                          "--points-p", "6"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    rows = out.read_text().splitlines()
    assert rows[0] == "u_V,P_Pa,q_kg_per_s" and len(rows) == 31
    bad = subprocess.run([sys.executable, "-m", "pneu_sim.valve_table", "--out", str(tmp_path / "x.csv"),
                          "--points-u", "2"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--points-u" in bad.stderr and not (tmp_path / "x.csv").exists()
