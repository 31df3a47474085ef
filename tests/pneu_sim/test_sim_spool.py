"""The servovalve's spool lag and the board's I/O delay (pneu_sim.model.spool), against independent references.

* The lag's closed form against a stiff ODE solver of its own equation (asymmetric rates, null crossings).
* The kernel with the lag (a cylinder driven by steps) against an ODE solver (DOP853) on Eq. (1)-(2) plus the lag.
* The I/O delay: the same run as without it, every command one period later (bit for bit, one machine).
* The linearization: one more state, its pole at -1/tau_open; the static valve gives the old model.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from pneu_sim.drivers.sim_plant import SimulatedCylinder
from pneu_sim.model import kernel
from pneu_sim.model.params import InvalidField, ParameterError, build
from pneu_sim.model.plant import cylinder_rhs
from pneu_sim.model.spool import ValveDynamics, spool_position, spool_rate

TAU_OPEN, TAU_CLOSE = 1.3e-3, 0.2e-3
SPOOL = ValveDynamics("first-order", TAU_OPEN, TAU_CLOSE, 0)


def _ode(s0: float, c: float, t: float) -> float:
    sol = solve_ivp(lambda _t, s: [spool_rate(s[0], c, TAU_OPEN, TAU_CLOSE)], (0.0, t), [s0], method="DOP853",
                    rtol=1e-12, atol=1e-14, max_step=TAU_CLOSE / 20)
    return float(sol.y[0, -1])


@pytest.mark.parametrize("s0, c", [(0.0, 4.0), (1.0, 4.0), (4.0, 1.0), (4.0, 0.0), (4.0, -3.0), (-2.0, 5.0),
                                   (-5.0, -1.0), (0.5, -0.5)])
def test_lag_closed_form_matches_its_ode(s0: float, c: float) -> None:
    # The ODE's right side switches tau where s crosses null; its solution there has a kink, which an
    # explicit solver steps through at tau_close / 20 (LSODA stalls on it). Tolerance 1e-9 V at 10 V full scale.
    for t in (0.05e-3, 0.2e-3, 0.5e-3, 2e-3, 10e-3):
        assert spool_position(s0, c, t, TAU_OPEN, TAU_CLOSE) == pytest.approx(_ode(s0, c, t), abs=1e-9), (s0, c, t)


def test_lag_is_slower_to_open_than_to_close() -> None:
    # Half-way times: ln 2 tau. Opening 0 -> 4 V reaches 2 V at 0.90 ms; closing 4 -> 0 V at 0.139 ms.
    assert spool_position(0.0, 4.0, math.log(2) * TAU_OPEN, TAU_OPEN, TAU_CLOSE) == pytest.approx(2.0, rel=1e-12)
    assert spool_position(4.0, 0.0, math.log(2) * TAU_CLOSE, TAU_OPEN, TAU_CLOSE) == pytest.approx(2.0, rel=1e-12)
    # A reversal closes to null first (at tau_close ln 2 for 4 -> -4 V), then opens.
    t0 = TAU_CLOSE * math.log(2)
    assert spool_position(4.0, -4.0, t0, TAU_OPEN, TAU_CLOSE) == pytest.approx(0.0, abs=1e-12)
    assert spool_position(4.0, -4.0, t0 + TAU_OPEN, TAU_OPEN, TAU_CLOSE) == pytest.approx(-4.0 * (1 - math.exp(-1)),
                                                                                           rel=1e-12)


def test_parameters_are_checked() -> None:
    with pytest.raises(InvalidField, match="model"):
        ValveDynamics("second-order", 1e-3, 1e-3, 0)
    with pytest.raises(InvalidField, match="closing_time_s"):
        ValveDynamics("first-order", 1e-3, 0.0, 0)
    with pytest.raises(InvalidField, match="io_delay_periods"):
        ValveDynamics("static", 0.0, 0.0, 2)
    with pytest.raises(ParameterError, match="valve_dynamics.opening_time_s"):
        build(ValveDynamics, {"model": "first-order", "opening_time_s": -1.0, "closing_time_s": 1e-4,
                              "io_delay_periods": 0}, "rig.yaml", "valve_dynamics")
    assert ValveDynamics.static().packed().tolist() == [0.0, 0.0, 0.0]


def test_a_bad_valve_key_in_rig_yaml_is_one_line(params_copy, capsys) -> None:
    from pneu_sim.studies.simulate import main

    f = params_copy / "rig.yaml"
    f.write_text(f.read_text().replace("closing_time_s: 0.2e-3", "closing_time_s: 0.0"))
    with pytest.raises(SystemExit) as exc:
        main(["stiff", "0", "--plant", "rig", "--params-dir", str(params_copy), "--no-bag", "--duration", "0.01"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "valve_dynamics.closing_time_s" in err


COMMANDS_V = [(0.00, 2.0), (0.012, -3.0), (0.020, 0.5), (0.031, 0.0), (0.045, -1.0)]
"""(start time s, command V): steps that open, close towards the same side, reverse across null and stop."""


def _command(t: float) -> float:
    u = 0.0
    for t0, v in COMMANDS_V:
        if t >= t0 - 1e-12:
            u = v
    return u


def _driven(model, dynamics: ValveDynamics | None, periods: int, shift: int = 0,
            substeps: int | None = None) -> np.ndarray:
    period_ns = model.period_ns
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.05, substeps=substeps or model.substeps,
                            period_s=period_ns / 1e9, valve_dynamics=dynamics)
    out = []
    for k in range(periods):
        cyl.write(_command((k - shift) * period_ns / 1e9) if k >= shift else 0.0)
        cyl.advance(k * period_ns, (k + 1) * period_ns)
        out.append(cyl.state[:4])
    return np.array(out)


def test_kernel_with_the_lag_matches_an_ode_solver(model) -> None:
    """A free piston driven by steps: the kernel (RK4, 4 substeps, the lag exact at each stage) against
    DOP853 on Eq. (1)-(2) with the lag as a fifth state (rtol 1e-10, steps <= 50 us: the lag's rate
    jumps where the opening crosses null; Radau's error control misses that kink, off by 700 Pa)."""
    period = model.period_ns / 1e9
    periods = 30  # 60 ms: the piston stays within 20 mm of mid-stroke
    got = _driven(model, SPOOL, periods)
    flow = model.valve
    c = model.cylinder

    def rhs(t, x, u):
        d = cylinder_rhs(t, x[:4], x[4], 0.0, c, lambda uu, p: float(flow(uu, p)))
        return np.append(d, spool_rate(x[4], u, TAU_OPEN, TAU_CLOSE))

    p0 = got[0, 0]  # the balance pressure the driver started from is the kernel's; the reference starts there too
    start = SimulatedCylinder(c, model.valve, 0.05, period_s=period).state
    x = np.array([start[0], start[1], 0.0, 0.05, 0.0])
    ref = []
    for k in range(periods):  # period by period: the command switches at the edges
        sol = solve_ivp(rhs, (k * period, (k + 1) * period), x, args=(_command(k * period),), method="DOP853",
                        rtol=1e-10, atol=[1e-4, 1e-4, 1e-10, 1e-12, 1e-10], max_step=5e-5)
        x = sol.y[:, -1]
        ref.append(x[:4].copy())
    ref = np.array(ref)
    assert p0 > 0
    # Tolerances: RK4's quadrature of the flow over a closing transient (h / tau_close = 2.5: its
    # Simpson-like rule is ~1 % off a substep's flow there; measured 27 Pa, 0.1 mm/s, 2.4 um): 60 Pa
    # of 4 bar chambers, 0.2 mm/s, 5 um.  With 64 substeps the kernel converges on the reference.
    assert_allclose(got[:, 0], ref[:, 0], atol=60.0)
    assert_allclose(got[:, 1], ref[:, 1], atol=60.0)
    assert_allclose(got[:, 2], ref[:, 2], atol=2e-4)
    assert_allclose(got[:, 3], ref[:, 3], atol=5e-6)
    fine = _driven(model, SPOOL, periods, substeps=64)
    assert_allclose(fine[:, :2], ref[:, :2], atol=1.0)
    static = _driven(model, None, periods)
    # ... and the lag is visible against the static valve (otherwise the check above would not test it).
    assert np.max(np.abs(static[:, 0] - got[:, 0])) > 10 * 60.0


def test_io_delay_is_the_commands_one_period_later(model) -> None:
    delayed = _driven(model, dataclasses.replace(SPOOL, io_delay_periods=1), 40)
    shifted = _driven(model, SPOOL, 40, shift=1)
    assert np.array_equal(delayed, shifted)  # one machine, the same operations: bit for bit


def test_static_valve_is_the_paper_model_bit_for_bit(model) -> None:
    assert np.array_equal(_driven(model, ValveDynamics.static(), 20), _driven(model, None, 20))


def test_linearization_adds_the_lag(model) -> None:
    from pneu_sim.analysis.linearize import linearize_kernel

    period = model.period_ns / 1e9
    plain = linearize_kernel(SimulatedCylinder(model.cylinder, model.valve, 0.05, period_s=period), 0.05)
    lagged = linearize_kernel(SimulatedCylinder(model.cylinder, model.valve, 0.05, period_s=period,
                                                valve_dynamics=SPOOL), 0.05)
    n = plain.A.shape[0]
    assert lagged.A.shape == (n + 1, n + 1)
    assert_allclose(lagged.A[:n, :n], plain.A, rtol=1e-12)
    assert_allclose(lagged.A[:n, n], plain.B, rtol=1e-12)
    assert_allclose(np.sort(np.linalg.eigvals(lagged.A).real)[0], -1.0 / TAU_OPEN, rtol=1e-6)
    # The frequency response u -> y is the static one times the lag 1 / (1 + tau s).
    for f_Hz in (1.0, 30.0, 200.0):
        s = 2j * math.pi * f_Hz

        def g(lin, s=s):
            return lin.position_row @ np.linalg.solve(s * np.eye(lin.A.shape[0]) - lin.A, lin.B)

        assert_allclose(g(lagged), g(plain) / (1 + TAU_OPEN * s), rtol=1e-9)


def test_kernel_state_has_the_spool_last(model) -> None:
    cyl = SimulatedCylinder(model.cylinder, model.valve, 0.05, period_s=model.period_ns / 1e9,
                            friction=model.rig.friction, valve_dynamics=SPOOL)
    assert kernel.spool_offset(cyl._rig) == cyl.state.size - 1
    cyl.write(3.0)
    cyl.advance(0, model.period_ns)
    assert cyl.state[-1] == pytest.approx(3.0 * -math.expm1(-model.period_ns / 1e9 / TAU_OPEN), rel=1e-12)
