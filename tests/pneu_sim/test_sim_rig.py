"""The rig model in the simulator: the paper plant unchanged without it, hoses, friction, leakage, sensors, options.

References: the runs of the code before the rig was wired in
(``data/paper_fingerprint.json`` and ``data/paper_reference.npz``, see
:mod:`paper_fingerprint`), the travel time ``L / c``
of :mod:`pneu_sim.model.lines`, the closed-chamber drain of
:func:`leakage_reference.drain_exact_Pa` (exact Riccati solution),
the static balance of Karnopp's stick model, and ``scipy.optimize.brentq``.
"""
from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import leakage_reference as LK
import line_reference as LR
import numpy as np
import pytest
from paper_fingerprint import (
    CASES,
    Record,
    comparable_metrics,
    record,
    reference_digests,
    reference_fields,
    reference_metrics,
)

from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.scenario import Scenario
from pneu_sim.drivers.plants import plant_for
from pneu_sim.drivers.sides import build_side, run_record
from pneu_sim.drivers.sim_plant import SimulatedCylinder
from pneu_sim.model import kernel, leakage, lines
from pneu_sim.model.friction import FrictionParams

PERIOD_NS = 2_000_000


# Across machines the paper plant's run is compared field by field within these tolerances (absolute, in
# each field's unit).  Each is about 1000x the largest difference that a change of one parameter by one ulp
# (mass, piston area, damping) leaves anywhere in the runs of CASES, measured here on
# 2026-12-17: position 4.1e-12 m, velocity 2.1e-10 m/s, force 8.8e-9 N, pressure 5.6e-5 Pa, valve 5.6e-8 V.
# A machine whose floats differ in their last bits (FMA, SIMD width, BLAS kernels, numba's target) moves the
# run by that much, not more; a change of the model or the controller moves it by far more (a gain changed
# by 1e-6 relative moves positions by ~1e-7 m).  The position tolerance stays 100x below the integrator's own
# error (test_sim_kernel: <= 1e-6 m against a tight LSODA reference), so nothing it lets through is physics.
FIELD_TOLERANCE = {"position": 1e-8, "velocity": 1e-6, "effort": 1e-5, "fluid_pressure": 0.1, "variance": 0.0,
                   "data": 1e-4}
"""m, m/s, N, Pa, Pa^2, V (``data``: the valve input)."""
METRIC_RTOL = 1e-9
"""Relative tolerance of the metrics' floats (a one-ulp parameter change moves them by < 1e-12)."""
INTEGRATOR_ERROR_M = 1e-6
"""The kernel's bound against a tight reference over 10 s (test_sim_kernel.test_integrator_against_a_tight_reference)."""


@functools.cache
def _record(name: str, explicit: bool) -> Record:
    kwargs = dict(CASES[name])
    if explicit:
        kwargs.update(plant="paper", hose_m=0.0)
    return record(kwargs)


def _field_tolerance(column: str) -> float:
    return FIELD_TOLERANCE[column.split(":", 1)[1].split(".")[0]]


def _assert_fields_match(fresh: dict, reference: dict, where: str) -> None:
    """Same topics, columns, message counts and order; integers, strings and booleans identical; floats
    within :data:`FIELD_TOLERANCE`."""
    assert sorted(fresh) == sorted(reference), where
    for topic, ref_cols in reference.items():
        cols = fresh[topic]
        assert sorted(cols) == sorted(ref_cols), f"{where} {topic}"
        for col, ref in ref_cols.items():
            got = cols[col]
            assert got.shape == ref.shape, f"{where} {topic} {col}: {got.shape} messages, reference {ref.shape}"
            if col.startswith("f:"):
                np.testing.assert_allclose(got, ref, rtol=0, atol=_field_tolerance(col), err_msg=f"{where} {topic} {col}")
            else:
                assert np.array_equal(got, ref), f"{where} {topic} {col} differs"


def _assert_metrics_match(fresh: object, reference: object, path: str = "metrics") -> None:
    """Same keys, same non-float values; floats within :data:`METRIC_RTOL`."""
    if isinstance(reference, dict):
        assert isinstance(fresh, dict) and sorted(fresh) == sorted(reference), path
        for key in reference:
            _assert_metrics_match(fresh[key], reference[key], f"{path}.{key}")
    elif isinstance(reference, float) and not isinstance(fresh, bool) and isinstance(fresh, (int, float)):
        np.testing.assert_allclose(fresh, reference, rtol=METRIC_RTOL, atol=0, err_msg=path)
    else:
        assert fresh == reference and type(fresh) is type(reference), f"{path}: {fresh!r} != {reference!r}"


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("explicit", [False, True])
def test_paper_plant_and_zero_hoses_reproduce_the_old_code(name: str, explicit: bool) -> None:
    """Every field of every message (all topics but /scenario, which lists the new options) and the metrics,
    against the code before the rig model, within the tolerances of rounding (any machine)."""
    rec = _record(name, explicit)
    _assert_fields_match(rec.fields, reference_fields(name), name)
    reference = reference_metrics(name)
    _assert_metrics_match(comparable_metrics(rec.metrics, reference), reference)
    assert {t: d["count"] for t, d in rec.digests.items()} == {t: d["count"] for t, d in reference_digests(name).items()}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_paper_plant_named_explicitly_is_bit_for_bit_the_default(name: str) -> None:
    """On one machine: ``plant=paper, hose_m=0`` writes the same bytes and the same metrics as the default,
    and a second run of the default the same bytes again."""
    default, explicit = _record(name, False), _record(name, True)
    assert explicit.digests == default.digests
    assert json.dumps(explicit.metrics, sort_keys=True) == json.dumps(default.metrics, sort_keys=True)
    assert record(CASES[name]).digests == default.digests


def test_field_tolerances_lie_between_rounding_and_the_integrators_error(model) -> None:
    """The tolerances above, checked: >= 100x what a one-ulp change of a parameter leaves after the run,
    and the position's <= 1/100 of the integrator's error."""
    name = "stiff_0.1"
    base = _record(name, False)
    spread: dict[str, float] = {}
    for field in ("mass_kg", "piston_area_m2"):
        v = getattr(model.cylinder, field)
        nudged = dataclasses.replace(model, cylinder=dataclasses.replace(model.cylinder,
                                                                         **{field: float(np.nextafter(v, 2 * v))}))
        rec = record(CASES[name], nudged)
        assert rec.digests != base.digests  # the nudge reached the run
        for topic, cols in base.fields.items():
            for col, ref in cols.items():
                if col.startswith("f:"):
                    key = col.split(":", 1)[1].split(".")[0]
                    spread[key] = max(spread.get(key, 0.0), float(np.max(np.abs(rec.fields[topic][col] - ref))))
    for key, tol in FIELD_TOLERANCE.items():
        assert spread[key] == 0.0 if tol == 0.0 else spread[key] * 100 <= tol, (key, spread[key], tol)
    assert spread["position"] > 0.0 and FIELD_TOLERANCE["position"] * 100 <= INTEGRATOR_ERROR_M


def test_pure_python_kernel_matches_numba_with_the_rig() -> None:
    code = ("import json; from pneu_sim.config.scenario import Scenario; from pneu_sim.config.loader import load_model; "
            "from pneu_sim.studies.simulate import Simulation; import pneu_sim.model.kernel as k; "
            "s = Simulation(Scenario('stiff', 0.02, gains='exp', plant='rig', hose_m=1.0, duration_s=0.6, seed=4), "
            "load_model()); r = s.run(); "
            "print(json.dumps([k.JIT, r.slave.position_m.tolist(), r.master.force_N.tolist(), "
            "s.slave.state.tolist()]))")
    runs = {}
    for flag in ("0", "1"):
        out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PNEU_NO_JIT=flag),
                             capture_output=True, text=True, check=True)
        runs[flag] = json.loads(out.stdout)
    assert runs["0"][0] is True and runs["1"][0] is False
    np.testing.assert_allclose(runs["1"][1], runs["0"][1], rtol=0, atol=1e-12)   # m
    np.testing.assert_allclose(runs["1"][2], runs["0"][2], rtol=0, atol=1e-9)    # N
    np.testing.assert_allclose(runs["1"][3], runs["0"][3], rtol=1e-12, atol=1e-15)  # full state, hoses included


@pytest.mark.parametrize("length_m", [2.0, 5.0])
def test_the_kernels_hose_is_the_validated_line_model(model, length_m: float) -> None:
    """Valve step, rod held by stiction: chamber P follows :func:`line_reference.simulate_line` (checked against the
    method of characteristics in test_sim_lines) to rounding, and stays put for the travel time L / c."""
    opts = plant_for(model, Scenario("stiff", 0.0, hose_m=length_m)).cylinder_options("slave")
    held = FrictionParams(1e6, 1e6, 5e-3, 2.0, 0.0, 1.0)  # breakaway far above any gas force: the rod never moves
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.05, substeps=model.substeps, friction=held, **opts)
    x0 = cyl.state
    assert x0.size == kernel.STATE_SIZE + (5 if opts["lines"].gas.frequency_dependent else 2) * sum(cyl.line_segments)
    h = model.period_ns / 1e9 / model.substeps
    assert cyl.line_segments[0] == lines.auto_segments(opts["lines"].p, opts["lines"].gas, model.cylinder, h)
    travel = LR.travel_time_s(opts["lines"].p, opts["lines"].gas, model.cylinder)
    periods = int(round(4 * travel / (PERIOD_NS / 1e9)))
    cyl.write(10.0)
    p_kernel = [x0[kernel.PP]]
    for k in range(periods):
        cyl.advance(k * PERIOD_NS, (k + 1) * PERIOD_NS)
        p_kernel.append(cyl.state[kernel.PP])
        assert cyl.state[kernel.Y] == 0.05
    packed = lines.pack_line(opts["lines"].p, opts["lines"].gas, model.cylinder, h)
    poly = model.valve.packed()
    ref = LR.simulate_line(packed, model.cylinder, model.cylinder.volumes(0.05)[0], x0[kernel.PP],
                              periods * PERIOD_NS / 1e9, h, inlet_flow=lambda t, p: kernel.poly_flow(poly, 10.0, p))
    np.testing.assert_allclose(p_kernel, ref.chamber_pressure_Pa[::model.substeps], rtol=1e-12)
    t = np.arange(periods + 1) * PERIOD_NS / 1e9
    before = t < 0.8 * travel
    assert np.max(np.abs(np.array(p_kernel)[before] - x0[kernel.PP])) < 1e-3 * (p_kernel[-1] - x0[kernel.PP])
    bare = SimulatedCylinder(model.cylinder, model.valve, 0.05, substeps=model.substeps)
    bare.write(10.0)
    bare.advance(0, PERIOD_NS)
    assert bare.state[kernel.PP] - x0[kernel.PP] > 1e-2 * (p_kernel[-1] - x0[kernel.PP])  # no hose: at once


def _held_force_run(model, input_V: float, fr: FrictionParams) -> tuple[float, float]:
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.05, substeps=model.substeps, friction=fr)
    y0 = cyl.state[kernel.Y]
    cyl.write(input_V)
    for k in range(1000):  # 2 s: the pressures settle at the balance of u
        cyl.advance(k * PERIOD_NS, (k + 1) * PERIOD_NS)
    x = cyl.state
    return x[kernel.Y] - y0, model.cylinder.piston_area_m2 * (x[kernel.PP] - x[kernel.PN])


@pytest.mark.parametrize("input_V,moves", [(0.3, False), (0.7, True)])
def test_friction_holds_the_rod_in_the_kernel_below_breakaway(model, input_V: float, moves: bool) -> None:
    """A held valve input builds a gas force of about K_F u; below F_S = 5 N the rod never moves, above it slides."""
    fr = FrictionParams(4.0, 5.0, 5e-3, 2.0, 0.0, 0.02)  # dv >= (F_S + F_C) h / M = 9 mm/s (rig.yaml's rule)
    dy, gas = _held_force_run(model, input_V, fr)
    if moves:
        assert gas > fr.breakaway_N or dy > 0.01
        assert dy > 0.01
    else:
        assert abs(gas) < fr.breakaway_N
        assert dy == 0.0  # not a nanometre


def test_leakage_in_the_kernel_drains_closed_chambers_at_the_expected_rate(model) -> None:
    """Valve closed (q = 0), equal pressures both sides, rod bushings leaking: the exact Riccati decay."""
    closed = dataclasses.replace(model.valve, coefficients=tuple(0.0 for _ in model.valve.coefficients))
    leak = dataclasses.replace(model.rig.leakage, piston_radial_clearance_m=0.0)
    cyl = SimulatedCylinder(model.cylinder, closed, 0.05, substeps=model.substeps, leakage=leak)
    p0 = 3.0e5
    cyl._x[kernel.PP] = cyl._x[kernel.PN] = p0
    g = leakage.pack_leakage(leak, model.cylinder)[leakage.K_ROD_P]
    volume = model.cylinder.volumes(0.05)[0]
    tau = LK.drain_time_constant_s(g, model.cylinder, volume)
    steps = int(round(0.5 * tau / (PERIOD_NS / 1e9)))
    for k in range(steps):
        cyl.advance(k * PERIOD_NS, (k + 1) * PERIOD_NS)
    t = steps * PERIOD_NS / 1e9
    expected = float(LK.drain_exact_Pa(np.array(t), g, model.cylinder, volume, p0))
    x = cyl.state
    assert x[kernel.Y] == 0.05 and x[kernel.V] == 0.0  # balanced: the piston does not move
    np.testing.assert_allclose([x[kernel.PP], x[kernel.PN]], expected, rtol=1e-6)  # RK4 at 0.5 ms vs exact


def test_rig_sensors_on_the_read_side(model) -> None:
    opts = plant_for(model, Scenario("stiff", 0.0, plant="rig", seed=7)).cylinder_options("slave")
    a = SimulatedCylinder(model.cylinder, model.valve, 0.04, substeps=model.substeps, **opts)
    b = SimulatedCylinder(model.cylinder, model.valve, 0.04, substeps=model.substeps, **opts)
    other = SimulatedCylinder(model.cylinder, model.valve, 0.04, substeps=model.substeps,
                              **plant_for(model, Scenario("stiff", 0.0, plant="rig", seed=7)).cylinder_options("master"))
    sp = model.rig.sensors
    ra = [a.read(k * PERIOD_NS) for k in range(50)]
    assert a.read(49 * PERIOD_NS) is ra[-1]  # the same instant is one sample
    assert [r.position_m for r in ra] == [b.read(k * PERIOD_NS).position_m for k in range(50)]  # same seed
    assert [r.position_m for r in ra] != [other.read(k * PERIOD_NS).position_m for k in range(50)]  # other stream
    codes = (np.array([r.position_m for r in ra]) - sp.position_center_m) / sp.position_step_m
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-6)  # 16-bit codes
    assert np.std([r.position_m for r in ra]) > 0.0
    assert abs(np.mean([r.force_N for r in ra]) - sp.force_offset_N) < 5 * sp.force_noise_N  # at rest: the offset
    assert ra[0].velocity_m_per_s == 0.0 and a.state[kernel.V] == 0.0


def _at_rest(model, scale: float, role: str = "slave", n: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and force (N) readings of a rig cylinder at rest, the sensors' noise times ``scale``."""
    opts = plant_for(model, Scenario("stiff", 0.0, plant="rig", seed=11, sensor_noise=scale)).cylinder_options(role)
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.04, substeps=model.substeps, **opts)
    readings = [cyl.read(k * PERIOD_NS) for k in range(n)]
    return np.array([r.position_m for r in readings]), np.array([r.force_N for r in readings])


def test_sensor_noise_scales_the_rig_sensors_on_both_sides(model) -> None:
    """``--sensor-noise``: the readings' spread at rest is the scaled Gaussian noise with the ADC's quantization
    (sqrt((k sigma)^2 + q^2 / 12), the position reading's; sampling error of a standard deviation from 2000
    samples about 1.6 %: 6 % allowed), 0 is exact but for the code the rest position falls in; tdpa's v_min
    follows the scaled velocity noise; both nodes receive it and read it back."""
    from pneu_sim.config.node_params import declarations, node_parameters, side_scenario
    from pneu_sim.model.rig_sensors import velocity_noise_m_per_s

    sp = model.rig.sensors
    q = sp.position_step_m
    for scale in (1.0, 3.0):
        y, f = _at_rest(model, scale)
        expected = math.sqrt((scale * sp.position_noise_m) ** 2 + q ** 2 / 12)
        assert np.std(y) == pytest.approx(expected, rel=0.06)
        assert np.std(f) == pytest.approx(scale * sp.force_noise_N, rel=0.06)
    y0, f0 = _at_rest(model, 0.0)
    assert np.ptp(y0) == 0.0 and np.ptp(f0) == 0.0  # no noise: one code each
    sc = Scenario("stiff", 0.1, plant="rig", architecture="tdpa", sensor_noise=3.0)
    scaled = dataclasses.replace(sp, position_noise_m=3.0 * sp.position_noise_m, force_noise_N=3.0 * sp.force_noise_N)
    period_s = model.period_ns / 1e9
    _drv, side = build_side(model, "slave", sc)
    p = side.supervisor.law.port.params
    assert side.supervisor.law.port.min_speed_m_per_s == pytest.approx(
        max(p.min_speed_m_per_s, p.velocity_noise_multiple * velocity_noise_m_per_s(scaled, period_s)), rel=1e-12)
    assert "sensor noise x3" in sc.describe()
    assert yaml_load(run_record(sc, model))["model"]["rig"]["sensors"]["force_noise_N"] == 3.0 * sp.force_noise_N
    params = node_parameters(sc, params_dir="/p")
    for role in ("master", "slave"):
        node = f"pneu_{role}"
        assert params[node]["sensor_noise"] == 3.0
        values = {spec.name: spec.default for spec in declarations(node)} | params[node]
        assert side_scenario(values, role).sensor_noise == 3.0
    with pytest.raises(ScenarioError, match="argument --sensor-noise: the paper plant's sensors are exact"):
        Scenario("stiff", 0.1, sensor_noise=2.0)


def yaml_load(text: str):
    import yaml

    return yaml.safe_load(text)


def test_build_side_takes_the_plant_and_the_hose(model) -> None:
    drv, side = build_side(model, "slave", Scenario("stiff", 0.0, gains="exp", plant="rig", hose_m=5.0, seed=3))
    assert drv.line_segments[0] > 0 and drv._sensors is not None and drv._rig[kernel.R_FRICTION] == 1.0
    drv, side = build_side(model, "master", Scenario("stiff", 0.0, gains="exp", architecture="tdpa"))
    assert drv.line_segments == (0, 0) and drv._sensors is None and side.layout.joints
    with pytest.raises(ScenarioError, match="argument --gains"):
        build_side(model, "slave", Scenario("stiff", 0.0, gains="lab"))


def test_scenario_names_and_records_the_plant(model) -> None:
    sc = Scenario("stiff", 0.1, gains="exp", plant="rig", hose_m=5.0)
    assert "plant rig, hose 5 m" in sc.describe()
    doc = run_record(sc, model)
    assert "friction:" in doc and "length_m: 5.0" in doc
    assert "friction:" not in run_record(Scenario("stiff", 0.1), model)
    with pytest.raises(ScenarioError, match="--plant"):
        Scenario("stiff", 0.1, plant="lab")
    with pytest.raises(ScenarioError, match="--hose"):
        Scenario("stiff", 0.1, hose_m=float("nan"))


@pytest.mark.parametrize("args,needle", [
    (["--plant", "lab"], "argument --plant"),
    (["--hose", "-2"], "argument --hose"),
    (["--hose", "five"], "argument --hose: not a number"),
    (["--hose", "80"], "argument --hose"),
    (["--hose-slave", "-1"], "argument --hose-slave"),
    (["--hose-master", "x"], "argument --hose-master: not a number"),
    (["--supply", "2e6"], "argument --supply"),
    (["--supply", "three"], "argument --supply: not a number"),
])
def test_cli_bad_plant_or_hose(tmp_path: Path, args: list[str], needle: str) -> None:
    r = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "stiff", "0.1", "--no-bag", *args],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2
    lines_ = r.stderr.strip().splitlines()
    assert len(lines_) == 1 and needle in lines_[0]


def test_cli_runs_the_rig_with_hoses(tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "stiff", "0.1", "--gains", "exp", "--plant",
                        "rig", "--hose", "5", "--duration", "2", "--json", "--no-bag"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["scenario"]["plant"] == "rig" and out["scenario"]["hose_m"] == 5.0


def test_cli_runs_the_mri_installation_hoses_on_the_slave_only(tmp_path: Path) -> None:
    """``--hose-slave 5``: the slave's valves outside the MRI room, the master's line at 0 m; a finite run."""
    r = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "stiff", "0.1", "--plant", "rig",
                        "--hose-slave", "5", "--duration", "2", "--json", "--no-bag"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["scenario"]["hose_slave_m"] == 5.0 and out["scenario"]["hose_master_m"] is None
    assert out["stability"]["verdict"] != "diverged"


def test_hoses_per_side_reach_each_side_only(model) -> None:
    """Each side's cylinder gets its own hoses; the scenario's record and summary say which."""
    from pneu_sim.model.rig import HoseLengths
    from pneu_sim.studies.simulate import Simulation
    from pneu_sim.tools.orchestrate import node_commands

    sc = Scenario("stiff", 0.1, plant="rig", hose_slave_m=5.0, duration_s=0.1)
    assert sc.hoses == HoseLengths(master_m=None, slave_m=5.0)
    assert "master hose lines.yaml's, slave hose 5 m" in sc.describe()
    sim = Simulation(sc, model)
    five = lines.auto_segments(dataclasses.replace(model.lines.p, length_m=5.0), model.lines.gas, model.cylinder,
                               model.period_ns / 1e9 / model.substeps)
    assert sim.master.line_segments == (0, 0) and sim.slave.line_segments == (five, five) and five > 0
    both = Simulation(Scenario("stiff", 0.1, hose_m=2.0, hose_master_m=5.0, duration_s=0.1), model)
    assert both.master.line_segments == (five, five) and 0 < both.slave.line_segments[0] < five
    doc = run_record(sc, model)
    import yaml

    recorded = yaml.safe_load(doc)["model"]["lines"]
    assert recorded["master"]["p"]["length_m"] == 0.0 and recorded["slave"]["n"]["length_m"] == 5.0
    cmds = {c.name: c.cmd for c in node_commands(sc, "params", Path("bag"), Path("scenario.yaml"))}
    assert "hose_m:=-1.0" in cmds["pneu_master"] and "hose_m:=5.0" in cmds["pneu_slave"]
    with pytest.raises(ScenarioError, match="--hose-slave"):
        Scenario("stiff", 0.1, hose_slave_m=-1.0)


@pytest.mark.parametrize("u", [-10.0, -3.0, 0.0, 2.5, 10.0])
def test_balance_pressure_is_scipys_to_the_bit(model, u: float) -> None:
    from scipy.optimize import brentq as scipy_brentq

    from pneu_sim.base.roots import brentq

    f = lambda p: model.valve(u, p)  # noqa: E731
    lo, hi = 0.5 * model.cylinder.exhaust_pressure_Pa, 1.5 * model.cylinder.supply_pressure_Pa
    assert brentq(f, lo, hi, xtol=1e-9, rtol=1e-14) == scipy_brentq(f, lo, hi, xtol=1e-9, rtol=1e-14)


def test_model_loads_without_scipy_optimize(tmp_path: Path) -> None:
    """Speed: loading the model and K_F no longer imports scipy.optimize (226 ms here on its own).

    How long loading takes is measured in ``bench/bench_simulate.py`` (19 ms, BENCHMARKS.md), not asserted:
    a unit test holds no timing threshold."""
    code = ("import sys, pneu_sim.studies.simulate, pneu_sim.config.loader as s; "
            "m = s.load_model(); m.force_gain_N_per_V; print('scipy.optimize' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path)
    assert out.stdout.split() == ["False"]


def test_roots_brentq_refuses_a_bad_bracket() -> None:
    from pneu_sim.base.roots import RootError, brentq

    with pytest.raises(RootError, match="opposite signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    assert brentq(lambda x: x - 0.25, 0.0, 1.0) == pytest.approx(0.25, abs=1e-12)
    assert math.isclose(brentq(math.cos, 0.0, 3.0, xtol=1e-15), math.pi / 2, rel_tol=1e-14)


def test_friction_scale_keeps_the_band_rule(model) -> None:
    """rig_study scales friction with Karnopp's band (dv >= (F_S + F_C) h / M, rig.yaml's rule)."""
    from pneu_sim.studies.rig_study import rig_variant

    h = model.period_ns / 1e9 / model.substeps
    for k in (1.0, 10.0, 100.0):
        fr = rig_variant(model, friction=k).rig.friction
        assert fr.min_mass_kg(h) <= model.cylinder.mass_kg


def test_loading_checks_the_new_parameter_files(params_copy: Path) -> None:
    (params_copy / "rig.yaml").write_text((params_copy / "rig.yaml").read_text().replace(
        "coulomb_N: 0.3", "coulomb_N: 0.5"))
    r = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "stiff", "0.1", "--no-bag", "--params-dir",
                        str(params_copy)], capture_output=True, text=True)
    assert r.returncode == 2 and "rig.yaml: friction.breakaway_N: must be >= coulomb_N" in r.stderr


def test_another_supply_refits_the_valve_as_the_files_were(model) -> None:
    """``--supply``: the cylinder at that P_s and valve.yaml's characteristic refitted at it on the same grid
    as valve_fit.yaml was at 5.2 bar (which the refit reproduces); at 3 bar the valve's full-open balance
    pressure is the supply's within the fit's error, and the run is recorded and passed to the nodes."""
    from pneu_sim.model.rig import valve_at
    from pneu_sim.model.valve import balance_pressure
    from pneu_sim.tools.orchestrate import node_commands

    again = valve_at(model.source, model.cylinder.supply_pressure_Pa)
    # the file was fitted to the CSV's rounded samples (10 digits): the refit agrees to that, and the
    # coefficients the valve's odd symmetry makes zero are zero to rounding in both (1e-15 of 4e-4)
    np.testing.assert_allclose(again.coefficients, model.valve.coefficients, rtol=1e-6, atol=1e-12)
    assert model.plant_parts(None) == (model.cylinder, model.valve)
    cyl, valve = model.plant_parts(3e5)
    assert cyl.supply_pressure_Pa == 3e5 and valve.p_center_Pa == pytest.approx(2e5)
    top = balance_pressure(valve, valve.rated_input_V, 0.5 * cyl.exhaust_pressure_Pa, 1.5 * cyl.supply_pressure_Pa)
    assert top == pytest.approx(3e5, rel=0.03)   # the 3x3 fit's balance at full input, as at 5.2 bar (2.5 %)
    sc = Scenario("stiff", 0.1, gains="exp", plant="rig", supply_Pa=3e5, duration_s=0.2)
    assert "supply 300000 Pa" in sc.describe()
    import yaml

    record = yaml.safe_load(run_record(sc, model))
    assert record["model"]["plant"]["supply_pressure_Pa"] == 3e5
    cmds = {c.name: c.cmd for c in node_commands(sc, "params", Path("bag"), Path("scenario.yaml"))}
    assert "supply_Pa:=300000.0" in cmds["pneu_master"] and "supply_Pa:=300000.0" in cmds["pneu_slave"]
    from pneu_sim.studies.simulate import Simulation

    sim = Simulation(sc, model)
    assert sim.master._poly.tolist() == valve.packed().tolist()
