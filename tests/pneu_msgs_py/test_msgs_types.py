"""Message dataclasses mirror ROS 2 Jazzy; the topic contract and ROS 2 name mangling."""

from __future__ import annotations

import dataclasses

import pytest
from rosbags.typesys import Stores, get_typestore

import pneu_msgs_py
from pneu_msgs_py import topics as tp
from pneu_msgs_py.msg import MSG_TYPES, DiagnosticStatus, Header, JointState, Time

TS = get_typestore(Stores.ROS2_JAZZY)

# rosbags' typestore field descriptions: (kind, detail)
_PRIM_OF_ROSBAGS = {
    'int32': 'int32',
    'uint32': 'uint32',
    'uint8': 'uint8',
    'byte': 'uint8',  # same wire format (octet)
    'bool': 'bool',
    'float64': 'float64',
    'string': 'string',
}


def _rosbags_kind(desc: tuple) -> str:
    """Translate a rosbags field description to our FIELDS notation."""
    node, detail = desc
    if node == 1:  # BASE
        assert detail[1] == 0, 'bounded strings are not mirrored'
        return _PRIM_OF_ROSBAGS[detail[0]]
    if node == 2:  # NAME (nested message)
        return detail
    if node == 4:  # SEQUENCE
        assert detail[1] == 0, 'bounded sequences are not mirrored'
        return _rosbags_kind(detail[0]) + '[]'
    raise AssertionError(f'unexpected field description {desc!r}')


@pytest.mark.parametrize('ros_type', sorted(MSG_TYPES))
def test_fields_match_ros_jazzy(ros_type: str) -> None:
    """Field names, order and wire types equal the ROS 2 Jazzy definition."""
    cls = MSG_TYPES[ros_type]
    assert cls.ROS_TYPE == ros_type
    _, fields = TS.fielddefs[ros_type]
    assert cls.FIELDS == tuple((name, _rosbags_kind(desc)) for name, desc in fields)
    assert [f.name for f in dataclasses.fields(cls)] == [name for name, _ in cls.FIELDS]


def test_diagnostic_constants_match_ros() -> None:
    consts = {name: value for name, _, value in TS.fielddefs['diagnostic_msgs/msg/DiagnosticStatus'][0]}
    assert consts == {'OK': 0, 'WARN': 1, 'ERROR': 2, 'STALE': 3}
    assert (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR, DiagnosticStatus.STALE) == (0, 1, 2, 3)


@pytest.mark.parametrize(
    'ns,sec,nanosec',
    [
        (0, 0, 0),
        (1, 0, 1),
        (999_999_999, 0, 999_999_999),
        (1_000_000_000, 1, 0),
        (1_700_000_000_123_456_789, 1_700_000_000, 123_456_789),
        (-1, -1, 999_999_999),
        (-1_000_000_000, -1, 0),
    ],
)
def test_time_ns(ns: int, sec: int, nanosec: int) -> None:
    t = Time.from_ns(ns)
    assert (t.sec, t.nanosec) == (sec, nanosec)
    assert t.to_ns() == ns


def test_defaults_are_independent() -> None:
    a, b = JointState(), JointState()
    a.name.append('x')
    a.header.stamp.sec = 5
    assert b.name == [] and b.header == Header()


def test_package_exports_lazy_bag() -> None:
    assert pneu_msgs_py.BagWriter.__module__ == 'pneu_msgs_py.bag'
    with pytest.raises(AttributeError):
        pneu_msgs_py.nope  # noqa: B018


# ---------------------------------------------------------------- topics

EXPECTED = {
    '/master/state': ('sensor_msgs/msg/JointState', tp.QOS_STREAM),
    '/slave/state': ('sensor_msgs/msg/JointState', tp.QOS_STREAM),
    '/slave/master_state': ('sensor_msgs/msg/JointState', tp.QOS_STREAM),
    '/master/slave_state': ('sensor_msgs/msg/JointState', tp.QOS_STREAM),
    '/master/pressure_p': ('sensor_msgs/msg/FluidPressure', tp.QOS_STREAM),
    '/master/pressure_n': ('sensor_msgs/msg/FluidPressure', tp.QOS_STREAM),
    '/slave/pressure_p': ('sensor_msgs/msg/FluidPressure', tp.QOS_STREAM),
    '/slave/pressure_n': ('sensor_msgs/msg/FluidPressure', tp.QOS_STREAM),
    '/master/valve_cmd': ('std_msgs/msg/Float64', tp.QOS_STREAM),
    '/slave/valve_cmd': ('std_msgs/msg/Float64', tp.QOS_STREAM),
    '/slave/contact': ('std_msgs/msg/Bool', tp.QOS_STREAM),
    '/slave/enable': ('std_msgs/msg/String', tp.QOS_EVENTS),  # leave safe hold (the session id)
    '/master/status': ('diagnostic_msgs/msg/DiagnosticArray', tp.QOS_EVENTS),
    '/slave/status': ('diagnostic_msgs/msg/DiagnosticArray', tp.QOS_EVENTS),
    '/channel/status': ('diagnostic_msgs/msg/DiagnosticArray', tp.QOS_EVENTS),
    '/recorder/status': ('diagnostic_msgs/msg/DiagnosticArray', tp.QOS_EVENTS),
    '/scenario': ('std_msgs/msg/String', tp.QOS_LATCHED),
}


def test_contract_matches_design() -> None:
    assert {n: (s.ros_type, s.qos) for n, s in tp.TOPICS.items()} == EXPECTED
    assert tp.QOS_STREAM == tp.QosSpec('best_effort', 'volatile', 'keep_last', 10)
    assert tp.QOS_EVENTS == tp.QosSpec('reliable', 'volatile', 'keep_last', 10)
    assert tp.QOS_LATCHED == tp.QosSpec('reliable', 'transient_local', 'keep_last', 1)
    constants = {v for k, v in vars(tp).items() if k.isupper() and isinstance(v, str)}
    # besides the recorded contract: ROS 2's /diagnostics (it repeats the statuses), the enable service and
    # the pre-flight's probes
    assert constants == set(EXPECTED) | {tp.DIAGNOSTICS, tp.SLAVE_ENABLE_SERVICE, tp.PREFLIGHT_PING,
                                         tp.PREFLIGHT_PONG}
    assert tp.DIAGNOSTICS == '/diagnostics' and tp.DIAGNOSTICS not in tp.TOPICS
    assert (tp.DIAGNOSTICS_TOPIC.ros_type, tp.DIAGNOSTICS_TOPIC.qos) == (
        'diagnostic_msgs/msg/DiagnosticArray', tp.QOS_EVENTS)
    for name, spec in tp.TOPICS.items():
        assert spec.name == name and spec.description
        assert spec.msg_class is MSG_TYPES[spec.ros_type]


@pytest.mark.parametrize('name', ['/master/stat', '/unknown', 'master/state', '/master/state/', ''])
def test_unknown_topics_rejected(name: str) -> None:
    with pytest.raises(ValueError):
        tp.get_topic(name)


@pytest.mark.parametrize('name', ['', 'rel', '/a//b', '/a/', '/1a', '/a b', '/a/__b', '/ä'])
def test_invalid_names_rejected(name: str) -> None:
    with pytest.raises(ValueError):
        tp.validate_topic_name(name)


def test_get_topic_accepts_spec_but_not_a_modified_one() -> None:
    spec = tp.TOPICS[tp.SCENARIO]
    assert tp.get_topic(spec) is spec
    with pytest.raises(ValueError):
        tp.get_topic(dataclasses.replace(spec, qos=tp.QOS_STREAM))


@pytest.mark.parametrize(
    'kwargs',
    [{'reliability': 'sometimes'}, {'durability': 'persistent'}, {'history': 'keep_all'}, {'depth': 0}, {'depth': True}],
)
def test_qos_validation(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        tp.QosSpec(**kwargs)


def test_specs_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        tp.TOPICS[tp.MASTER_STATE].name = '/x'  # type: ignore[misc]
