"""Time-domain passivity (``--arch tdpa``): the observer's bookkeeping, the bag, stability, the task, the layout.

References: the passivity inequality of the two-port (what leaves is never
more than what entered, Ryu, Artigas and Preusche 2010), the observer rebuilt
from the bag's samples, the 4ch law it adds to, and the generic CDR decoder.
"""
from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pneu_msgs_py import cdr
from pneu_msgs_py import topics as T
from pneu_msgs_py.msg import Header, JointState, Time
from pneu_sim.analysis.bagdata import energy_arrays, passivity_observer, run_data_from_bag
from pneu_sim.config.scenario import Scenario
from pneu_sim.control.law import build_law
from pneu_sim.control.safety import remote_from_joint_state, supervisor_for
from pneu_sim.control.tdpa import PassivityParams, PassivityPort, Tdpa, passivity_params
from pneu_sim.drivers.sides import ControlSide, Remote
from pneu_sim.studies.rig_study import FAILURE_HOSE_M, FINGERTIP_FAILURE_DELAY_S, contact, scenario_run, with_grip
from pneu_sim.studies.simulate import simulate

T_S = 0.002
PARAMS = PassivityParams(2e-3, 10.0, 0.1, 0.01)


def test_no_action_while_the_other_side_covers_the_output() -> None:
    port = PassivityPort(PARAMS, T_S, 100.0)
    for _ in range(100):
        assert port.step(1.0, 0.05, remote_energy_J=10.0) == 0.0
    assert port.energy_out_J == pytest.approx(0.2) and port.dissipated_J == 0.0 and port.observer_J > 0.0


def test_a_deficit_is_dissipated_and_booked() -> None:
    port = PassivityPort(PARAMS, T_S, 100.0)
    alphas = [port.step(1.0, 0.05, remote_energy_J=0.0) for _ in range(200)]  # output with no credit at all
    assert alphas[0] > 0.0 and all(a >= 0.0 for a in alphas)
    assert np.all(np.diff(alphas[:4]) > 0.0)  # the damper rises with tau_a ...
    assert alphas[-1] == pytest.approx(1.0 / 0.05 ** 2, rel=0.05)  # ... to the one that absorbs P: alpha v^2 = P
    # booked: what left minus what the controller dissipated is what the observer still misses
    assert port.energy_out_J == pytest.approx(200 * 1.0 * T_S - port.dissipated_J, rel=1e-12)
    assert port.observer_J == pytest.approx(-port.energy_out_J, rel=1e-12)
    assert port.dissipated_J > 0.9 * 200 * T_S  # once risen, it keeps W near 0


def test_below_the_speed_threshold_the_deficit_waits() -> None:
    port = PassivityPort(PARAMS, T_S, 100.0)
    for _ in range(10):
        assert port.step(0.01, 1e-3, remote_energy_J=0.0) == 0.0
    assert port.observer_J < 0.0 and port.limited_periods == 10


def _ringing_power() -> np.ndarray:
    """A lossy local loop ringing at 25 Hz through a port: each half-cycle out gives back 70 % of the
    half-cycle in before it, W."""
    t = np.arange(2000) * T_S
    wave = -np.sin(2 * math.pi * 25.0 * t)
    return np.where(wave > 0.0, 0.7, 1.0) * 2.0 * wave


def test_with_energy_reflection_own_input_covers_output_at_the_same_port() -> None:
    """tdpa-er: the port's own input covers the ringing, nothing to damp, no credit from the other side needed."""
    port = PassivityPort(PARAMS, T_S, 100.0, energy_reflection=True)
    alphas = [port.step(p, 0.05, remote_energy_J=0.0) for p in _ringing_power()]
    assert max(alphas) == 0.0 and port.observer_J >= 0.0
    assert port.energy_reflected_J == pytest.approx(port.energy_out_J, rel=1e-12)
    assert port.energy_sent_J + port.energy_reflected_J <= port.energy_in_J


def test_textbook_tdpa_sends_every_input_and_damps_the_same_ringing() -> None:
    """tdpa (the time delay power network as published): what enters is the other side's at once, so the
    same ringing, with no credit from the other side, is damped; nothing is reflected."""
    port = PassivityPort(PARAMS, T_S, 100.0)
    alphas = [port.step(p, 0.05, remote_energy_J=0.0) for p in _ringing_power()]
    assert port.energy_reflected_J == 0.0 and port.energy_sent_J == pytest.approx(port.energy_in_J, rel=1e-12)
    assert max(alphas) > 0.0 and port.dissipated_J > 0.5 * port.energy_in_J * 0.7


@pytest.mark.parametrize("reflection", [False, True], ids=["tdpa", "tdpa-er"])
@pytest.mark.parametrize("seed", range(5))
def test_the_network_never_gives_more_than_it_got(seed: int, reflection: bool) -> None:
    """Two ports exchanging their released energies with a delay, random powers and velocities. Summed here
    from the powers and the dampers the ports returned (not from their own books): what left the network,
    net of what the dampers dissipated, never exceeds what entered plus the deficits the observers still
    show (the damper may lag); and a port never sends or reflects more than came in (tdpa: it sends
    exactly that, reflecting nothing)."""
    rng = np.random.default_rng(seed)
    m, s = (PassivityPort(PARAMS, T_S, 100.0, energy_reflection=reflection) for _ in range(2))
    delay = int(rng.integers(0, 60))
    sent_m, sent_s = [0.0] * (delay + 1), [0.0] * (delay + 1)
    e_in = e_out = 0.0
    for _k in range(3000):
        pm, ps = rng.normal(0.0, 1.0, 2)
        vm, vs = rng.normal(0.0, 0.03, 2)
        am = m.step(pm, vm, sent_s[-delay - 1])
        as_ = s.step(ps, vs, sent_m[-delay - 1])
        assert am >= 0.0 and as_ >= 0.0
        e_in += (max(-pm, 0.0) + max(-ps, 0.0)) * T_S
        e_out += (max(pm, 0.0) + max(ps, 0.0) - am * vm * vm - as_ * vs * vs) * T_S
        deficit = max(0.0, -m.observer_J) + max(0.0, -s.observer_J)
        assert e_out <= e_in + deficit + 1e-9, (e_out, e_in, deficit)
        sent_m.append(m.energy_sent_J)
        sent_s.append(s.energy_sent_J)
        for p in (m, s):
            assert p.energy_sent_J + p.energy_reflected_J <= p.energy_in_J * (1 + 1e-12) + 1e-15
            if not reflection:
                assert p.energy_reflected_J == 0.0 and p.energy_sent_J == p.energy_in_J
    assert m.dissipated_J + s.dissipated_J > 0.0  # the controllers had work to do


@pytest.fixture(scope="module", params=["tdpa", "tdpa-er"])
def tdpa_bag(model, request):
    """The rig failure's scenario with tdpa (and tdpa-er, whose sent energy is not its input), jitter and
    loss, recorded (stiff, 0.1 s, exp gains, rig, 5 m hoses)."""
    tmp = Path(tempfile.mkdtemp(prefix="tdpa_bag_"))
    sc = Scenario("stiff", 0.1, gains="exp", architecture=request.param, plant="rig", hose_m=FAILURE_HOSE_M,
                  jitter_s=0.005, loss=0.05, seed=2)
    result = simulate(sc, model, tmp / "bag")
    yield tmp / "bag", result
    import shutil

    shutil.rmtree(tmp, ignore_errors=True)


@pytest.mark.parametrize("role", ["master", "slave"])
def test_the_observer_never_stays_negative_after_the_controller_acts(model, tdpa_bag, role: str) -> None:
    """W rebuilt from the bag: each negative stretch ends after at most 5 tau_a of periods in which the
    controller can act (|v| >= v_min; below it no damper can dissipate), and the run ends with W >= 0."""
    bag, _ = tdpa_bag
    stamps, w = passivity_observer(bag, role)
    a = energy_arrays(bag, T.MASTER_STATE if role == "master" else T.SLAVE_STATE)
    order = np.argsort(a.device.stamp_ns, kind="stable")
    v = a.device.velocity[order][:-1]
    from pneu_sim.drivers.plants import plant_for

    p = passivity_params(model)
    noise = plant_for(model, Scenario("stiff", 0.0, plant="rig")).velocity_noise_m_per_s(T_S)
    v_min = max(p.min_speed_m_per_s, p.velocity_noise_multiple * noise)
    assert v_min == pytest.approx(10 * 0.675e-3, rel=0.01)  # the rig's velocity noise, params/rig.yaml
    can_act = np.abs(v) >= v_min
    limit = 5 * passivity_params(model).damping_time_constant_s / T_S
    negative = w < -1e-12
    assert negative.any()  # the controller had work to do
    acting, worst = 0, 0
    for neg, act in zip(negative, can_act):
        acting = acting + int(act) if neg else 0
        worst = max(worst, acting)
    assert worst <= limit, worst
    assert w[-1] >= 0.0


def test_the_bag_holds_the_energy_joint_and_the_status(tdpa_bag) -> None:
    from pneu_msgs_py.bag import BagReader

    bag, result = tdpa_bag
    msgs = list(BagReader(bag).messages([T.MASTER_STATE, T.SLAVE_MASTER_STATE]))
    for _topic, _t, msg in msgs[:50]:
        assert len(msg.name) == 2 and msg.name[1].endswith("_energy") and msg.velocity[1] == 0.0
    status = [m for _t, _l, m in BagReader(bag).messages([T.SLAVE_STATUS])]
    values = {kv.key: kv.value for kv in status[-1].status[0].values}
    assert float(values["tdpa_dissipated_J"]) >= 0.0 and "tdpa_observer_J" in values
    again = run_data_from_bag(bag)  # the two-joint bag reads back to the same metrics
    from pneu_sim.analysis import metrics as M

    m = M.compute(again)
    assert m["contact_force_mean_N"] == result["contact_force_mean_N"]
    assert m["free_tracking_rms_mm"] == result["free_tracking_rms_mm"]


@pytest.mark.parametrize("env", ["stiff", "soft"])
@pytest.mark.parametrize("delay,hose", [(0.1, 5.0), (0.5, 10.0)])
def test_tdpa_is_stable_and_does_the_task(model, env: str, delay: float, hose: float) -> None:
    """Rig model, exp gains: stable held in contact; contact reached, mean force within 50 % of 4ch's at
    0 s, released. Free motion as 4ch's (the slave port books nothing there, so the controller cannot act):
    the same verdict, and the same oscillation where 4ch has one (at 0.5 s with 10 m hoses both carry a
    2.1 Hz, 0.03 mm oscillation of the master, sustained with the valve's lag: frequency within 2 %,
    amplitude within 10 %). In the scenario's contact the passivity controller's action, as the operator
    releases, shows as broadband force on both sides (its chatter: irregular, under 3 N). At 0.5 s with
    10 m hoses against the stiff obstacle the end carries a slow valve ripple (2.1 Hz, 0.07 V): under 0.1 V."""
    ok = ("stable", "settling")
    ref = scenario_run(model, env, 0.0)["contact_force_mean_N"]
    run = scenario_run(model, env, delay, architecture="tdpa", hose_m=hose)
    ph = run["phases"]
    free_4ch = scenario_run(model, env, delay, hose_m=hose)["phases"]["free"]
    assert ph["free"]["verdict"] == free_4ch["verdict"], (run, free_4ch)
    if ph["free"]["verdict"] not in ok:
        assert ph["free"]["frequency_Hz"] == pytest.approx(free_4ch["frequency_Hz"], rel=0.02), (run, free_4ch)
        assert ph["free"]["amplitude"] == pytest.approx(free_4ch["amplitude"], rel=0.1), (run, free_4ch)
    c = ph["contact"]
    assert c["verdict"] in ok or (c["kind"] == "irregular" and c["signal"].endswith(".force")
                                  and c["amplitude"] < 3.0), run
    e = ph["end"]
    assert e["verdict"] in ok or (delay == 0.5 and e["signal"].endswith(".valve") and e["amplitude"] < 0.1), run
    assert run["first_contact_s"] is not None and run["released"]
    assert abs(run["contact_force_mean_N"] - ref) <= 0.5 * ref
    assert contact(model, env, "exp", delay, architecture="tdpa", hose_m=hose, jitter_s=0.01,
                   loss=0.1)["observed"] == "stable"


def test_tdpa_holds_what_4ch_cannot(model) -> None:
    """The rig touched with a fingertip grip, soft obstacle, 5 m hoses: 4ch oscillates at 0.13 s, past its margin
    (stable at 0 s); tdpa and tdpa-er hold it."""
    grip = with_grip(model)
    d = FINGERTIP_FAILURE_DELAY_S
    assert contact(grip, "soft", "exp", 0.0, hose_m=FAILURE_HOSE_M)["observed"] == "stable"
    held = contact(grip, "soft", "exp", d, hose_m=FAILURE_HOSE_M)
    assert held["observed"] == "unstable" and held["verdict"] == "oscillating"
    for arch in ("tdpa", "tdpa-er"):
        assert contact(grip, "soft", "exp", d, architecture=arch, hose_m=FAILURE_HOSE_M)["observed"] == "stable"


def _side(model, role: str, architecture: str) -> ControlSide:
    assert model.period_ns == T_S * 1e9
    law = build_law(architecture, role, model, "exp")
    sup = supervisor_for(role, law, model.safety, model.cylinder.stroke_m, model.force_gain_N_per_V)
    return ControlSide(role, sup, 0.04)


def test_the_receiving_checks_accept_each_layout_only_in_its_mode(model) -> None:
    session = "s1"
    one = cdr.joint_state_serializer("master", session)(1_000_000, 0.04, 0.0, 1.0)
    two = cdr.joint_states_serializer(("master", "master_energy"), session)(1_000_000, (0.04, 0.25), (0.0, 0.0),
                                                                            (1.0, 0.125))
    assert two == cdr.serialize(JointState(Header(Time.from_ns(1_000_000), session), ["master", "master_energy"],
                                           [0.04, 0.25], [0.0, 0.0], [1.0, 0.125]))
    s4, st = _side(model, "slave", "4ch"), _side(model, "slave", "tdpa")
    assert s4.receive_bytes(one, 2_000_000, session) and not s4.receive_bytes(two, 3_000_000, session)
    assert s4.supervisor.state.rejected["wrong_length"] == 1
    assert st.receive_bytes(two, 2_000_000, session) and st.remote.extras == (0.25, 0.125)
    assert not st.receive_bytes(one, 3_000_000, session) and st.supervisor.state.rejected["wrong_length"] == 1
    msg = JointState(Header(Time.from_ns(5), session), ["master", "slave_energy"], [0.0, 0.0], [0.0, 0.0],
                     [0.0, 0.0])
    assert remote_from_joint_state(msg, "master", session, Tdpa.layout) == "wrong_peer"
    msg = JointState(Header(Time.from_ns(5), session), ["master", "master_energy"], [0.04, 0.5], [0.0, 0.0],
                     [1.0, 0.25])
    assert remote_from_joint_state(msg, "master", session, Tdpa.layout) == (5, 0.04, 0.0, 1.0, (0.5, 0.25))
    assert remote_from_joint_state(msg, "master", session) == "wrong_length"


def test_status_values_carry_the_energies_only_with_tdpa(model) -> None:
    assert not any(k.startswith("tdpa_") for k in _side(model, "master", "4ch").status_values())
    keys = _side(model, "master", "tdpa").status_values()
    assert {"tdpa_energy_in_J", "tdpa_energy_sent_J", "tdpa_energy_out_J", "tdpa_observer_J",
            "tdpa_dissipated_J", "tdpa_damping_Ns_per_m"} <= set(keys)


def test_without_action_tdpa_is_the_4ch_law(model) -> None:
    """Remote credit plenty: the tdpa command equals 4ch's (to rounding) in running mode, both sides."""
    for role in ("master", "slave"):
        s4, st = _side(model, role, "4ch"), _side(model, role, "tdpa")
        for k, (y, f, yr, fr, v) in enumerate([(0.05, 2.0, 0.051, 1.5, 0.01), (0.07, -1.0, 0.06, 3.0, -0.02)]):
            now = (k + 1) * 2_000_000
            for side in (s4, st):
                side.receive(Remote(now - 1_000_000, yr, 0.0, fr, (1e9, 0.0) if side is st else ()), now)
            u4 = s4.supervisor.command(now, y, f, s4.remote)
            ut = st.supervisor.command(now, y, f, st.remote, v)
            assert ut == pytest.approx(u4, abs=1e-12)


@pytest.mark.parametrize("arch", ["tdpa", "tdpa-er"])
@pytest.mark.parametrize("env", ["stiff", "soft"])
def test_tdpa_costs_nothing_without_delay(model, env: str, arch: str) -> None:
    """Rig, experimental gains, no hose, 0 s: contact force error at most 1.2x 4ch's and free-motion
    tracking at most 2x (measured: 1.00x and 1.00x). The ports are the physical interactions, so free
    motion books nothing at the slave, and v_min = 10 x the velocity estimate's noise keeps the damper off
    the noise."""
    a = scenario_run(model, env, 0.0)
    b = scenario_run(model, env, 0.0, architecture=arch)
    assert b["contact_force_rms_N"] <= 1.2 * a["contact_force_rms_N"], (a, b)
    assert b["free_tracking_rms_mm"] <= 2.0 * a["free_tracking_rms_mm"], (a, b)


def _record_observer(port) -> list[tuple[float, bool]]:
    """Wrap ``port.step`` to keep, each period, W after the step and whether the controller could act
    (|v| >= v_min and its force alpha |v| below the cap F_max)."""
    rec: list[tuple[float, bool]] = []
    step = port.step

    def recorded(power_W: float, velocity_m_per_s: float, remote_energy_J: float) -> float:
        alpha = step(power_W, velocity_m_per_s, remote_energy_J)
        v = abs(velocity_m_per_s)
        free = v >= port.min_speed_m_per_s and alpha * v < 0.99 * port.max_force_N
        rec.append((port.observer_J, free))
        return alpha

    port.step = recorded
    return rec


@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(env=st.sampled_from(["stiff", "soft"]), delay_s=st.sampled_from([0.0, 0.01, 0.05, 0.1, 0.2, 0.5]),
       hose_m=st.sampled_from([0.0, 2.0, 5.0, 10.0]), jitter_s=st.sampled_from([0.0, 0.002, 0.01]),
       loss=st.sampled_from([0.0, 0.05, 0.1]), fingertip=st.booleans(), seed=st.integers(0, 1000),
       arch=st.sampled_from(["tdpa", "tdpa-er"]))
def test_passivity_property_the_observer_never_stays_negative_once_the_controller_can_act(
        model, env, delay_s, hose_m, jitter_s, loss, fingertip, seed, arch) -> None:
    """Randomized scenarios (rig, exp gains, tdpa and tdpa-er; environment, delay, hoses, jitter, loss, the operator's
    grip, seed): on each side, every stretch of negative W ends within 5 tau_a of periods in which the
    controller can act (|v| >= v_min, its force under the cap: below v_min no damper dissipates anything,
    at the cap it dissipates all it can), and the run ends with W >= 0 or the controller unable to act."""
    from pneu_sim.studies.simulate import Simulation

    m = with_grip(model) if fingertip else model
    sc = Scenario(env, delay_s, gains="exp", architecture=arch, plant="rig", hose_m=hose_m, jitter_s=jitter_s,
                  loss=loss, seed=seed, duration_s=6.0)
    sim = Simulation(sc, m)
    recs = {role: _record_observer(side.supervisor.law.port)
            for role, side in (("master", sim.master_side), ("slave", sim.slave_side))}
    sim.run()
    limit = 5 * passivity_params(m).damping_time_constant_s / T_S
    for role, rec in recs.items():
        acting = worst = 0
        for w, free in rec:
            acting = acting + int(free) if w < -1e-12 else 0
            worst = max(worst, acting)
        assert worst <= limit, (role, worst)
        w_end, free_end = rec[-1]
        assert w_end >= -1e-12 or not free_end, (role, w_end)
