"""The n-joint JointState fast paths (a law's samples: the device's joint and the law's own), against the generic
serializer and rosbags.

``joint_states_serializer`` / ``joint_states_reader`` carry one value per joint in each of position, velocity and
effort (``tdpa``: ``[role, role + '_energy']``, the second joint's position the energy released, its effort the
energy debit, its velocity 0); with one joint the bytes are the one-joint fast path's.
"""
from __future__ import annotations

import math

import pytest

from pneu_msgs_py import cdr
from pneu_msgs_py.bag import jazzy_typestore
from pneu_msgs_py.msg import Header, JointState, Time

NAMES = ['', 'a', 'abc', 'abcd', 'master', 'slave', 'µ']
FRAMES = ['', 'f', 'abcd', 'session-12345']
STAMPS = [0, 1, 999_999_999, 1_700_000_000_123_456_789, -1]


def _msg(stamp: int, frame: str, names: list[str], p: list[float], v: list[float], e: list[float]) -> JointState:
    sec, nsec = divmod(stamp, 1_000_000_000)
    return JointState(Header(Time(sec, nsec), frame), names, p, v, e)


@pytest.mark.parametrize('name', NAMES)
@pytest.mark.parametrize('frame', FRAMES)
@pytest.mark.parametrize('stamp', STAMPS)
@pytest.mark.parametrize('joints', [1, 2, 3])
def test_equals_generic_and_reads_back(name: str, frame: str, stamp: int, joints: int) -> None:
    names = [name] + [f'{name}_{k}' for k in range(1, joints)]
    p = [0.0625 * (k + 1) for k in range(joints)]
    v = [-0.5 + k for k in range(joints)]
    e = [12.25 - 3 * k for k in range(joints)]
    data = cdr.joint_states_serializer(names, frame)(stamp, p, v, e)
    assert data == cdr.serialize(_msg(stamp, frame, names, p, v, e))
    assert cdr.joint_states_reader(names, frame)(data) == (stamp, tuple(p), tuple(v), tuple(e))
    if joints == 1:  # the one-joint fast path's bytes
        assert data == cdr.joint_state_serializer(name, frame)(stamp, p[0], v[0], e[0])


def test_rosbags_reads_the_bytes() -> None:
    data = cdr.joint_states_serializer(['slave', 'slave_energy'], 's')(5, (0.1, 0.4), (0.2, 0.0), (0.3, 0.5))
    msg = jazzy_typestore().deserialize_cdr(data, 'sensor_msgs/msg/JointState')
    assert list(msg.name) == ['slave', 'slave_energy']
    assert list(msg.position) == [0.1, 0.4] and list(msg.velocity) == [0.2, 0.0] and list(msg.effort) == [0.3, 0.5]


def test_reader_refuses_other_layouts() -> None:
    read = cdr.joint_states_reader(['master', 'master_energy'], 'abc')
    two = cdr.joint_states_serializer
    assert read(cdr.joint_state_serializer('master', 'abc')(1, 0.0, 0.0, 0.0)) is None  # one joint
    assert read(two(['slave', 'slave_energy'], 'abc')(1, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))) is None
    assert read(two(['master', 'master_energy'], 'abd')(1, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))) is None
    assert read(two(['master', 'master_other'], 'abc')(1, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))) is None
    assert read(b'') is None


def test_wrong_lengths_and_out_of_range_stamps_raise_cdr_error() -> None:
    ser = cdr.joint_states_serializer(['m', 'm_energy'])
    with pytest.raises(cdr.CdrError, match='2 joints'):
        ser(0, (0.0,), (0.0, 0.0), (0.0, 0.0))
    with pytest.raises(cdr.CdrError):
        ser(2**31 * 10**9, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    with pytest.raises(cdr.CdrError, match='at least one joint'):
        cdr.joint_states_serializer([])


def test_nan_survives() -> None:
    names = ['m', 'm_energy']
    got = cdr.joint_states_reader(names)(cdr.joint_states_serializer(names)(0, (math.nan, math.nan), (0.0, 0.0),
                                                                            (0.0, 0.0)))
    assert math.isnan(got[1][0]) and math.isnan(got[1][1])
