"""Property-based: whatever arrives on the wire, the sides' input handling never raises, counts what it
rejects, and lets only checked samples reach the valve command (hypothesis)."""
from __future__ import annotations

import math
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pneu_msgs_py import cdr
from pneu_msgs_py.msg import Header, JointState, Time
from pneu_sim.config.scenario import Scenario
from pneu_sim.control.safety import check_sample
from pneu_sim.drivers.driver import Sensors
from pneu_sim.drivers.sides import build_side

NOW = 1_700_000_000 * 1_000_000_000  # a wall-clock time, ns
SESSION = "a1b2c3d4e5f60718"
# derandomize: CI runs the same 500 examples every time (a failure reproduces); to explore more,
# run with HYPOTHESIS_EXPLORE=1 (random examples, 20x as many)
_EXPLORE = bool(os.environ.get("HYPOTHESIS_EXPLORE"))
SETTINGS = settings(max_examples=10_000 if _EXPLORE else 500, deadline=None, derandomize=not _EXPLORE,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])

floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                   st.floats(-0.02, 0.12), st.floats(-3.0, 3.0), st.floats(-600.0, 600.0))
stamps = st.one_of(st.integers(0, 2 ** 31 - 1).map(lambda s: s * 1_000_000_000),
                   st.integers(-400, 100).map(lambda ms: NOW + ms * 1_000_000))
text = st.characters(exclude_characters="\x00", exclude_categories=("Cs",))  # a ROS string: UTF-8, no NUL
names = st.one_of(st.just("master"), st.just("slave"), st.text(text, max_size=8))
frames = st.one_of(st.just(SESSION), st.text(text, max_size=20))


@st.composite
def joint_states(draw):
    n = draw(st.sampled_from([1, 1, 1, 0, 2, 3]))
    lengths = [n if draw(st.booleans()) else draw(st.integers(0, 3)) for _ in range(3)]
    return JointState(Header(Time.from_ns(draw(stamps)), draw(frames)), [draw(names) for _ in range(n)],
                      [draw(floats) for _ in range(lengths[0])], [draw(floats) for _ in range(lengths[1])],
                      [draw(floats) for _ in range(lengths[2])])


@pytest.fixture
def slave_side(model):
    _driver, side = build_side(model, "slave", Scenario("stiff", 0.1))
    return side


LOCAL = Sensors(NOW, 0.05, 0.0, 1.0, 3e5, 3e5, False)


def _command_ok(side) -> None:
    u = side.command(LOCAL, NOW)
    assert math.isfinite(u) and abs(u) <= side.gains.saturation_V


@SETTINGS
@given(data=st.binary(max_size=300))
def test_random_bytes(slave_side, data):
    before = slave_side.remote
    total = sum(slave_side.supervisor.state.rejected.values())
    accepted = slave_side.receive_bytes(data, NOW, SESSION)
    if not accepted:
        assert slave_side.remote == before
        assert sum(slave_side.supervisor.state.rejected.values()) == total + 1
    _command_ok(slave_side)


@SETTINGS
@given(msg=joint_states())
def test_random_joint_states(model, slave_side, msg):
    data = cdr.serialize(msg)
    before = slave_side.remote
    total = sum(slave_side.supervisor.state.rejected.values())
    accepted = slave_side.receive_bytes(data, NOW, SESSION)
    well_formed = (len(msg.name) == len(msg.position) == len(msg.velocity) == len(msg.effort) == 1
                   and msg.name[0] == "master" and msg.header.frame_id == SESSION)
    if accepted:
        r = slave_side.remote
        assert well_formed
        assert check_sample(r.position_m, r.velocity_m_per_s, r.force_N, r.stamp_ns, NOW, model.safety,
                            model.cylinder.stroke_m, 100_000_000) is None
        assert (r.position_m, r.velocity_m_per_s, r.force_N) == (msg.position[0], msg.velocity[0], msg.effort[0])
    else:
        assert slave_side.remote == before  # a rejected sample never replaces the one the valve uses
        assert sum(slave_side.supervisor.state.rejected.values()) == total + 1
        if well_formed:  # then it was the values, the stamp, or not newer than the sample in use
            p, v, f = msg.position[0], msg.velocity[0], msg.effort[0]
            stamp = msg.header.stamp.to_ns()
            assert check_sample(p, v, f, stamp, NOW, model.safety, model.cylinder.stroke_m,
                                100_000_000) is not None or (before.stamp_ns and stamp <= before.stamp_ns)
    _command_ok(slave_side)


@SETTINGS
@given(y=floats, f=floats)
def test_non_finite_or_wild_local_readings_never_give_a_wild_valve_command(slave_side, y, f):
    u = slave_side.command(Sensors(NOW, y, 0.0, f, 3e5, 3e5, False), NOW)
    assert math.isfinite(u) and abs(u) <= slave_side.gains.saturation_V
    if not (math.isfinite(y) and math.isfinite(f)):
        assert u == 0.0  # a NaN or an infinity never reaches the valve as a saturated command: null


@pytest.mark.parametrize("y, f", [(0.0, math.inf), (0.0, -math.inf), (math.nan, 1.0), (math.inf, 0.0)])
def test_non_finite_local_readings_examples(slave_side, y, f):
    assert slave_side.command(Sensors(NOW, y, 0.0, f, 3e5, 3e5, False), NOW) == 0.0


def test_truncated_and_padded_messages_are_malformed(slave_side):
    good = cdr.serialize(JointState(Header(Time.from_ns(NOW), SESSION), ["master"], [0.05], [0.0], [1.0]))
    assert slave_side.receive_bytes(good, NOW, SESSION)
    for bad in (good[:-3], good[:10], b"", b"\x00\x01\x00\x00", b"\x00\x02\x00\x00" + good[4:]):
        assert not slave_side.receive_bytes(bad, NOW, SESSION)  # the last: an encapsulation we do not speak
    assert slave_side.supervisor.state.rejected["malformed"] == 5
