"""Fault behaviour (pneu_sim.control.safety): sample checks, watchdog, safe hold, re-enable, the master's fade."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pneu_msgs_py.msg import Header, JointState, Time
from pneu_sim.config.scenario import Scenario
from pneu_sim.control.four_channel import FourChannel
from pneu_sim.control.law import Remote, linear_gains
from pneu_sim.control.safety import (
    REJECT_REASONS,
    SlaveSupervisor,
    check_sample,
    remote_from_joint_state,
    supervisor_for,
)
from pneu_sim.studies.simulate import Simulation

MS = 1_000_000
PERIOD = 2 * MS


@pytest.fixture(scope="module")
def gains(model):
    return linear_gains(model, "4ch", "sim")


def _r(position_m: float, force_N: float) -> Remote:
    """The other side's sample in use: at ``position_m`` (m) with ``force_N`` (N), at rest."""
    return Remote(0, position_m, 0.0, force_N)


def _law(role, gains):
    return FourChannel(role, gains, "4ch", "4ch")


def _sup(model, gains, role="slave", delay_ms=100):
    return supervisor_for(role, _law(role, gains), model.safety, model.cylinder.stroke_m, model.force_gain_N_per_V,
                          delay_ms * MS)


# --- every check, each with the one input that trips it -------------------------------------

GOOD = dict(position_m=0.05, velocity_m_per_s=0.01, force_N=3.0, stamp_ns=1_000 * MS, now_ns=1_100 * MS)


@pytest.mark.parametrize("change, reason", [
    ({}, None),
    ({"position_m": math.nan}, "not_finite"),
    ({"velocity_m_per_s": math.inf}, "not_finite"),
    ({"force_N": -math.inf}, "not_finite"),
    ({"position_m": -0.02}, "out_of_range"),
    ({"position_m": 0.2}, "out_of_range"),
    ({"velocity_m_per_s": 5.0}, "out_of_range"),
    ({"force_N": -1e4}, "out_of_range"),
    ({"stamp_ns": 1_200 * MS}, "future"),           # 100 ms ahead of the local clock
    ({"stamp_ns": 900 * MS}, "stale"),              # 200 ms old, expected 100 ms + 50 ms margin
    ({"stamp_ns": 960 * MS}, None),                 # 140 ms old: within the margin
])
def test_check_sample(model, change, reason):
    args = {**GOOD, **change}
    got = check_sample(args["position_m"], args["velocity_m_per_s"], args["force_N"], args["stamp_ns"],
                       args["now_ns"], model.safety, model.cylinder.stroke_m, 100 * MS)
    assert got == reason


def _js(name="master", n=1, frame="s1", stamp=1_000 * MS, pos=0.05):
    return JointState(Header(Time.from_ns(stamp), frame), [name] * n, [pos] * n, [0.0] * n, [1.0] * n)


@pytest.mark.parametrize("msg, reason", [
    (_js(), None),
    (_js(n=0), "wrong_length"),
    (_js(n=2), "wrong_length"),
    (JointState(Header(Time.from_ns(0), "s1"), ["master"], [0.05], [], [1.0]), "wrong_length"),
    (_js(name="slave"), "wrong_peer"),      # the slave's own stream looped back
    (_js(frame="other"), "wrong_peer"),     # a second master, or another run, on the same domain
])
def test_remote_from_joint_state(msg, reason):
    got = remote_from_joint_state(msg, "master", "s1")
    assert (got if isinstance(got, str) else None) == reason


def test_rejected_samples_never_reach_the_command(model, gains):
    from pneu_sim.drivers.sides import ControlSide, Remote

    side = ControlSide("slave", _sup(model, gains), 0.05)
    assert side.receive(Remote(1_000 * MS, 0.06, 0.0, 2.0), 1_050 * MS)
    good = side.remote  # an immutable tuple: a rejected sample cannot have changed it
    for bad in (Remote(1_010 * MS, math.nan, 0.0, 0.0), Remote(1_010 * MS, 0.06, 0.0, 1e6),
                Remote(5_000 * MS, 0.06, 0.0, 0.0)):
        assert not side.receive(bad, 1_060 * MS)
        assert side.remote == good
    assert not side.receive_joint_state(_js(frame="intruder", stamp=1_050 * MS, pos=0.09), 1_060 * MS, "s1")
    assert side.remote == good
    counts = side.supervisor.state.rejected
    assert counts["not_finite"] == 1 and counts["out_of_range"] == 1 and counts["future"] == 1
    assert counts["wrong_peer"] == 1 and set(counts) == set(REJECT_REASONS)


# --- watchdog and modes ---------------------------------------------------------------------

def test_slave_enters_safe_hold_within_timeout_plus_one_period(model, gains):
    sup = _sup(model, gains, delay_ms=0)
    timeout = int(model.safety.timeout_s * 1e9)
    last = 500 * MS
    assert sup.accept(0.05, 0.0, 0.0, last, last)
    t = last
    while sup.mode == "running":
        t += PERIOD
        sup.command(t, 0.05, 0.0, _r(0.05, 0.0))
    assert timeout < t - last <= timeout + PERIOD
    assert sup.state.reason == "timeout"


def test_start_up_grace_is_one_delay_plus_the_timeout(model, gains):
    sup = _sup(model, gains, delay_ms=100)
    for k in range(int((0.1 + model.safety.timeout_s) * 1e9 / PERIOD)):
        sup.command(k * PERIOD, 0.05, 0.0, _r(0.05, 0.0))
    assert sup.mode == "running"
    sup.command(int(0.21e9), 0.05, 0.0, 0.05, 0.0)
    assert sup.mode == "safe_hold"


def test_stale_samples_do_not_feed_the_watchdog(model, gains):
    sup = _sup(model, gains, delay_ms=0)
    t = 0
    for k in range(200):  # every sample 300 ms old: all stale
        t = k * PERIOD
        sup.accept(0.05, 0.0, 0.0, t - 300 * MS, t)
        sup.command(t, 0.05, 0.0, _r(0.05, 0.0))
    assert sup.mode == "safe_hold" and sup.state.rejected["stale"] == 200


def test_safe_hold_caps_the_actuator_force(model, gains):
    sup = _sup(model, gains, delay_ms=0)
    sup.command(0, 0.05, 0.0, _r(0.05, 0.0))
    sup.command(int(1e9), 0.05, 0.0, 0.05, 0.0)
    assert sup.mode == "safe_hold"
    u = sup.command(int(1e9) + PERIOD, 0.03, 0.0, 0.09, 50.0)  # 20 mm off the hold, remote ignored
    assert u == pytest.approx(model.safety.hold_force_limit_N / model.force_gain_N_per_V)
    assert sup.command(int(1e9) + 2 * PERIOD, 0.05, 0.0, 0.09, 50.0) == pytest.approx(0.0)


def test_re_enable_needs_fresh_samples_and_ramps_without_a_jump(model, gains):
    sup = _sup(model, gains, delay_ms=0)
    sup.command(0, 0.05, 0.0, _r(0.05, 0.0))
    t = int(1e9)
    sup.command(t, 0.05, 0.0, _r(0.05, 0.0))
    assert sup.mode == "safe_hold"
    assert not sup.request_enable(t)  # no fresh sample: refused
    assert sup.state.enable_refused == 1
    # the master comes back 10 mm away; the operator re-enables
    u_prev = None
    y_s, y_m = 0.05, 0.06
    jumps = []
    for k in range(1, 700):
        t += PERIOD
        sup.accept(y_m, 0.0, 1.0, t, t)
        if k == 5:
            assert sup.request_enable(t)
        u = sup.command(t, y_s, 0.5, _r(y_m, 1.0))
        if u_prev is not None:
            jumps.append(abs(u - u_prev))
        u_prev = u
    assert sup.mode == "running"
    # the command moves by at most C_y * (y_m - y_hold) * period / resume_s per tick, plus the force terms
    step = gains.cs * (y_m - y_s) * PERIOD / (model.safety.resume_s * 1e9) \
        + abs(gains.c3 * 1.0 - gains.c5 * 0.5) * PERIOD / (model.safety.resume_s * 1e9)
    assert max(jumps) <= step * 1.001 + 1e-12


def test_master_fades_force_feedback_out_and_back_in(model, gains):
    sup = _sup(model, gains, role="master", delay_ms=0)
    t = 0
    sup.accept(0.05, 0.0, 10.0, t, t)
    full = sup.command(t, 0.05, 0.0, _r(0.05, 1.0))
    assert full == pytest.approx(-gains.c2 * 1.0)
    fade = int(model.safety.fade_s * 1e9)
    timeout = int(model.safety.timeout_s * 1e9)
    us = []
    while t < timeout + fade + 100 * MS:
        t += PERIOD
        us.append(sup.command(t, 0.05, 0.0, _r(0.05, 1.0)))
    assert sup.mode == "remote_lost" and us[-1] == pytest.approx(0.0, abs=1e-9)
    assert max(abs(b - a) for a, b in zip(us, us[1:])) <= abs(full) * PERIOD / fade * 1.001
    for _ in range(int(fade / PERIOD) + 5):  # samples back: fades in again by itself
        t += PERIOD
        sup.accept(0.05, 0.0, 10.0, t, t)
        u = sup.command(t, 0.05, 0.0, _r(0.05, 1.0))
    assert sup.mode == "running" and u == pytest.approx(full)


# --- the whole loop: a cut link in the simulator, from the bag ----------------------------------

@pytest.mark.parametrize("env, cut_s", [("stiff", 2.5), ("stiff", 1.0), ("free", 1.0)])
def test_outage_in_the_simulator_holds_the_slave(model, tmp_path, env, cut_s):
    from pneu_msgs_py.bag import BagReader
    from pneu_sim.analysis.bagdata import mode_timeline
    from pneu_sim.studies.simulate import simulate

    delay = 0.1
    sc = Scenario(env, delay, outage=(cut_s, 2.0), duration_s=6.0)
    simulate(sc, model, tmp_path / "bag")
    reader = BagReader(tmp_path / "bag")
    status = [(t, v) for t, _mode, v in mode_timeline(tmp_path / "bag", "slave")]  # stamps = log times here
    holds = [t for t, v in status if v["mode"] == "safe_hold"]
    received = [t for _topic, t, _m in reader.messages(["/slave/master_state"])]
    last_before = max(t for t in received if t < holds[0])
    timeout = int(model.safety.timeout_s * 1e9)
    assert timeout < holds[0] - last_before <= timeout + model.period_ns
    # and nothing moves afterwards: the slave stays within 0.2 mm of where it stood 0.2 s into the hold
    states = [(t, m.position[0]) for _topic, t, m in reader.messages(["/slave/state"])]
    y = np.array([p for t, p in states if t >= holds[0] + 200 * MS])
    assert np.ptp(y) < 2e-4
    # it stays in safe hold after the link is back (no re-enable)
    assert status[-1][1]["mode"] == "safe_hold"


def test_re_enable_after_an_outage_resumes_without_a_jump(model):
    sc = Scenario("free", 0.1, outage=(1.0, 1.0), enable_at=(3.0,), duration_s=6.0)
    sim = Simulation(sc, model)
    run = sim.run()
    modes = [(t / 1e9, role, m) for t, role, m in sim.mode_log if role == "slave"]
    assert [m for _t, _r, m in modes] == ["safe_hold", "resuming", "running"]
    assert modes[1][0] == pytest.approx(3.0) and modes[2][0] == pytest.approx(3.0 + model.safety.resume_s, abs=0.003)
    u = sim.valve_cmd[1]
    k = int(3.0e9 / model.period_ns)
    assert np.max(np.abs(np.diff(u[k - 5:k + 600]))) < 0.5  # V per period: no step at the re-enable
    assert np.all(np.isfinite(run.slave.position_m))


def test_out_of_order_and_replayed_samples_are_rejected(model, gains):
    sup = _sup(model, gains, delay_ms=100)
    assert sup.accept(0.05, 0.0, 0.0, 1_000 * MS, 1_100 * MS)
    assert not sup.accept(0.06, 0.0, 0.0, 1_000 * MS, 1_102 * MS)  # the same stamp again: a replay
    assert not sup.accept(0.06, 0.0, 0.0, 998 * MS, 1_104 * MS)    # older than the one in use
    assert sup.state.rejected["out_of_order"] == 2


def test_the_sample_in_use_may_not_outlive_the_stale_limit(model, gains):
    """Even if arrival times look fresh (a wrong clock, a race), a sample whose stamp is older than
    delay + stale margin + timeout stops driving the slave."""
    sup = _sup(model, gains, delay_ms=100)
    sup.command(1_000 * MS, 0.05, 0.0, _r(0.05, 0.0))
    sup.accept(0.05, 0.0, 0.0, 1_000 * MS, 1_100 * MS)
    sup._last_fresh_ns = 1_300 * MS  # as if it had just arrived
    sup.command(1_249 * MS, 0.05, 0.0, _r(0.05, 0.0))
    assert sup.mode == "running"     # 249 ms old: within 100 + 50 + 100 ms
    sup.command(1_251 * MS, 0.05, 0.0, _r(0.05, 0.0))
    assert sup.mode == "safe_hold"


def test_enable_is_refused_during_and_right_after_a_driver_fault(model, gains):
    sup = _sup(model, gains, delay_ms=0)
    t = 0
    sup.accept(0.05, 0.0, 0.0, t, t)
    sup.command(t, 0.05, 0.0, _r(0.05, 0.0))
    sup.fault(t, 0.05, "driver: timeout")
    assert sup.mode == "safe_hold"
    t += PERIOD
    sup.accept(0.05, 0.0, 0.0, t, t)
    assert not sup.request_enable(t)  # the driver failed 2 ms ago
    sup.fault(t, 0.05, "driver: timeout")
    t += 200 * MS
    sup.accept(0.05, 0.0, 0.0, t, t)
    assert sup.request_enable(t)      # healthy again for longer than the timeout
    sup.fault(t, 0.05, "driver: garbage")  # fails again before the enable is carried out
    sup.command(t + PERIOD, 0.05, 0.0, _r(0.05, 0.0))
    assert sup.mode == "safe_hold"    # the pending enable was dropped


def test_enable_needs_a_real_sample_not_the_start_up_grace(model, gains):
    sup = _sup(model, gains, delay_ms=100)
    sup.command(0, 0.05, 0.0, _r(0.05, 0.0))
    sup.fault(PERIOD, 0.05, "driver: timeout")
    assert not sup.request_enable(200 * MS)  # within the grace, but no master sample ever came


def test_supervisor_refuses_gains_its_ramp_cannot_handle(model, gains):
    with pytest.raises(ValueError, match="C_1 == C_s"):
        _law("slave", dataclasses.replace(gains, c1=gains.cs * 2))
    law = _law("slave", gains)
    law.gains = dataclasses.replace(gains, c1=gains.cs * 2)
    with pytest.raises(ValueError, match="C_1 == C_s"):
        SlaveSupervisor(law, model.safety, 0.1, 10.0)
    with pytest.raises(ValueError, match="the slave's supervisor needs the slave's law"):
        SlaveSupervisor(_law("master", gains), model.safety, 0.1, 10.0)


def test_one_class_per_role(model, gains) -> None:
    """Each role has its class; an unknown role, or the shared base itself, is refused; the master has no
    re-enable (a request is counted and refused)."""
    from pneu_sim.control.safety import MasterSupervisor, Supervisor

    args = (model.safety, model.cylinder.stroke_m, model.force_gain_N_per_V)
    assert type(supervisor_for("slave", _law("slave", gains), *args)) is SlaveSupervisor
    master = supervisor_for("master", _law("master", gains), *args)
    assert type(master) is MasterSupervisor and master.role == "master"
    with pytest.raises(ValueError, match="role must be master or slave"):
        supervisor_for("operator", _law("master", gains), *args)
    with pytest.raises(TypeError, match="base"):
        Supervisor(_law("master", gains), *args)
    master.fault(0, 0.05, "driver")
    assert master.mode == "safe_hold"
    assert master.request_enable(10**9) is False
    assert master.state.enable_requests == 1 and master.state.enable_refused == 1


def test_an_operators_hold_and_its_release(model, gains) -> None:
    """A managed node deactivated: safe hold with reason 'deactivated', no fault; activate is a re-enable (the
    slave: refused without fresh samples, then resuming) or a fade back in (the master, from zero)."""
    from pneu_sim.control.safety import DEACTIVATED

    slave = _sup(model, gains, delay_ms=0)
    t = 0
    for _ in range(50):  # teleoperating, fresh samples
        t += PERIOD
        slave.accept(0.06, 0.0, 1.0, t, t)
        slave.command(t, 0.05, 0.5, _r(0.06, 1.0))
    assert slave.mode == "running"
    slave.hold(t, 0.05)
    assert (slave.mode, slave.state.reason) == ("safe_hold", DEACTIVATED)
    t += PERIOD
    assert slave.command(t, 0.05, 0.5, _r(0.09, 50.0)) == pytest.approx(0.0)  # held where it was, remote ignored
    assert slave.release(t + 10 * slave._timeout_ns) is False  # no fresh sample for longer than the timeout
    slave.accept(0.06, 0.0, 1.0, t + PERIOD, t + PERIOD)
    assert slave.release(t + PERIOD) is True  # fresh: accepted, as a re-enable (no driver fault to wait out)
    slave.command(t + 2 * PERIOD, 0.05, 0.5, _r(0.06, 1.0))
    assert slave.mode == "resuming"

    master = _sup(model, gains, role="master", delay_ms=0)
    master.command(0, 0.05, 0.0, _r(0.05, 0.0))
    master.hold(PERIOD, 0.05)
    assert master.mode == "safe_hold" and master.command(2 * PERIOD, 0.05, 3.0, _r(0.07, 9.0)) == 0.0  # valve at null
    assert master.release(3 * PERIOD) and master.mode == "resuming"
    t = 3 * PERIOD
    master.accept(0.0505, 0.0, 0.2, t, t)
    u_first = master.command(t + PERIOD, 0.05, 0.1, _r(0.0505, 0.2))
    from pneu_sim.control.four_channel import master_command

    alpha = PERIOD / (model.safety.fade_s * 1e9)  # one period of the fade
    faded = master_command(gains, 0.05, 0.1, 0.05 + alpha * 0.0005, alpha * 0.2)
    assert abs(faded) < gains.saturation_V and u_first == pytest.approx(faded, rel=1e-9)  # from zero coupling
    assert abs(master_command(gains, 0.05, 0.1, 0.0505, 0.2) - u_first) > 0.3  # at once, it would step
    # a hold on the master's own driver fault is not an operator's: activate does not end it
    master.fault(t, 0.05, "driver")
    master.hold(t, 0.05)
    assert master.mode == "safe_hold" and master.state.reason == "driver" and master.release(t) is False
    # nor does it end a fault that came during an operator's hold: the hold becomes the fault's
    other = _sup(model, gains, role="master", delay_ms=0)
    other.command(0, 0.05, 0.0, _r(0.05, 0.0))
    other.hold(PERIOD, 0.05)
    other.fault(2 * PERIOD, 0.05, "driver")
    assert other.state.reason == "driver" and other.release(3 * PERIOD) is False and other.mode == "safe_hold"


@pytest.mark.parametrize("role", ["slave", "master"])
@pytest.mark.parametrize("arch", ["4ch", "tdpa"])
def test_a_gain_change_is_ramped_in_without_a_step(model, role, arch) -> None:
    """set_gains moves the command linearly from the old law to the new over the ramp: per period by
    (u_new - u_old) / N exactly (the inputs held still), never in one step; then it is the new law."""
    from pneu_sim.config.loader import GainSet
    from pneu_sim.control.law import build_law

    def make(cy, cf):
        law = build_law(arch, role, model, GainSet(cy, cf))
        return supervisor_for(role, law, model.safety, model.cylinder.stroke_m, model.force_gain_N_per_V, 0)

    # held inputs: 3 mm of position error, 2 N of force error, no motion (tdpa: no power, no damping)
    y, f, y_r, f_r = 0.050, 10.0, 0.053, 12.0
    ramped, before, after = make(500.0, 0.5), make(500.0, 0.5), make(250.0, 1.0)
    old, new = ramped.gains, ramped.law.gains_for(GainSet(250.0, 1.0))
    assert new == after.gains and old == before.gains
    t = 0
    for _ in range(20):
        t += PERIOD
        for s in (ramped, before, after):
            s.accept(y_r, 0.0, f_r, t, t)
            s.command(t, y, f, _r(y_r, f_r))
    u_old, u_new = before.command(t, y, f, _r(y_r, f_r)), after.command(t, y, f, _r(y_r, f_r))
    assert abs(u_new - u_old) > 0.2  # a step change would move the valve this much in one period
    n = 250  # 0.5 s of 2 ms periods
    ramped.set_gains(new, t, n * PERIOD)
    assert ramped.ramping
    us = []
    for _ in range(n + 5):
        t += PERIOD
        ramped.accept(y_r, 0.0, f_r, t, t)
        us.append(ramped.command(t, y, f, _r(y_r, f_r)))
    steps = np.diff([u_old, *us])
    assert_bound = abs(u_new - u_old) / n * (1 + 1e-9) + 1e-12
    assert np.max(np.abs(steps)) <= assert_bound
    np.testing.assert_allclose(steps[:n], (u_new - u_old) / n, rtol=1e-9, atol=1e-12)
    assert us[-1] == pytest.approx(u_new, rel=1e-12) and not ramped.ramping and ramped.gains == new
    with pytest.raises(ValueError, match="differ in saturation_V"):
        ramped.set_gains(dataclasses.replace(new, saturation_V=new.saturation_V / 2), t, 0)
    assert ramped.gains == new
