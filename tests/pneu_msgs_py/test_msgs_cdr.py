"""CDR serialization: byte equality with rosbags (ROS 2 Jazzy) and rclpy's serialize_message, fast paths, errors."""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from pneu_msgs_py import cdr
from pneu_msgs_py.msg import (
    MSG_TYPES,
    Bool,
    DiagnosticArray,
    DiagnosticStatus,
    Float64,
    FluidPressure,
    Header,
    JointState,
    KeyValue,
    String,
    Time,
)

TS = get_typestore(Stores.ROS2_JAZZY)


def to_rosbags(m: Any) -> Any:
    """Build the equivalent rosbags Jazzy message, field by field from FIELDS."""
    cls = TS.types[m.ROS_TYPE]
    kwargs = {}
    for name, kind in m.FIELDS:
        v = getattr(m, name)
        if kind == 'float64[]':
            v = np.array(v, dtype=np.float64)
        elif kind.endswith('[]') and '/' in kind:
            v = [to_rosbags(x) for x in v]
        elif '/' in kind:
            v = to_rosbags(v)
        elif kind == 'string[]':
            v = list(v)
        kwargs[name] = v
    return cls(**kwargs)


def rosbags_bytes(m: Any) -> bytes:
    return bytes(TS.serialize_cdr(to_rosbags(m), m.ROS_TYPE))


def _t(ns: int) -> Header:
    return Header(Time.from_ns(ns), '')


CASES: dict[str, Any] = {
    'time-zero': Time(),
    'time-neg-sec': Time(-5, 999_999_999),
    'time-max': Time(2**31 - 1, 2**32 - 1),
    'time-min': Time(-(2**31), 0),
    'header-empty': Header(),
    'header-odd1': Header(Time(1, 2), 'a'),
    'header-odd3': Header(Time(1, 2), 'abc'),
    'header-even4': Header(Time(1, 2), 'abcd'),
    'header-utf8': Header(Time(1, 2), 'µ-frame'),
    'js-empty': JointState(),
    'js-one': JointState(_t(1_700_000_000_123_456_789), ['master'], [0.01], [-0.2], [3.5]),
    'js-names-only': JointState(_t(7), ['a', 'bb', 'ccc'], [], [], []),
    'js-several': JointState(
        Header(Time(3, 4), 'odd'), ['j1', 'joint_two', 'x'], [1.0, 2.0, 3.0], [-1.0, 0.0, 1e-300], [1e300, -0.0, 5.0]
    ),
    'js-position-only': JointState(_t(9), ['slave'], [0.5], [], []),
    'js-velocity-only-no-name': JointState(_t(9), [], [], [2.0], []),
    'js-empty-name-string': JointState(_t(9), [''], [1.0], [2.0], [3.0]),
    'js-inf': JointState(_t(9), ['m'], [math.inf], [-math.inf], [0.0]),
    'fp-zero': FluidPressure(),
    'fp-atm': FluidPressure(_t(1_000_000_001), 101325.0, 0.0),
    'fp-frame-odd': FluidPressure(Header(Time(1, 1), 'sensor_p'), 6.0e5, 25.0),
    'fp-frame-7': FluidPressure(Header(Time(1, 1), 'abcdefg'), 6.0e5, 25.0),
    'f64-zero': Float64(0.0),
    'f64-neg': Float64(-10.0),
    'f64-inf': Float64(math.inf),
    'bool-true': Bool(True),
    'bool-false': Bool(False),
    'string-empty': String(''),
    'string-1': String('a'),
    'string-yaml': String('scenario: free\nparams:\n  delay_ms: 50\n  mass_kg: 0.25\n'),
    'string-utf8': String('Δt = 2 ms, µ'),
    'kv-empty': KeyValue(),
    'kv': KeyValue('loop_period_ms', '2.000'),
    'status-empty': DiagnosticStatus(),
    'status-levels': DiagnosticStatus(DiagnosticStatus.STALE, 'n', 'm', 'h', []),
    'status-values': DiagnosticStatus(
        DiagnosticStatus.WARN, 'master', 'safe-hold', 'sim0', [KeyValue('a', ''), KeyValue('', 'bcd'), KeyValue('ee', 'f')]
    ),
    'array-empty': DiagnosticArray(),
    'array-multi': DiagnosticArray(
        Header(Time(12, 345), 'x'),
        [
            DiagnosticStatus(DiagnosticStatus.OK, 'channel', 'running', '', [KeyValue('drops', '0')]),
            DiagnosticStatus(DiagnosticStatus.ERROR, 'slave', '', 'hw', []),
            DiagnosticStatus(
                DiagnosticStatus.WARN, 'm', 'late', 'odd_id', [KeyValue('k1', 'v1'), KeyValue('key_2', 'value_22')]
            ),
        ],
    ),
}

PARAMS = [pytest.param(m, id=k) for k, m in CASES.items()]


def test_every_type_is_covered() -> None:
    assert {type(m) for m in CASES.values()} == set(MSG_TYPES.values())


@pytest.mark.parametrize('msg', PARAMS)
def test_serialize_equals_rosbags(msg: Any) -> None:
    assert cdr.serialize(msg) == rosbags_bytes(msg)


@pytest.mark.parametrize('msg', PARAMS)
def test_round_trip(msg: Any) -> None:
    data = cdr.serialize(msg)
    back = cdr.deserialize(data, msg.ROS_TYPE)
    assert type(back) is type(msg)
    assert back == msg


@pytest.mark.parametrize('msg', PARAMS)
def test_deserialize_rosbags_bytes(msg: Any) -> None:
    assert cdr.deserialize(rosbags_bytes(msg), msg.ROS_TYPE) == msg


@pytest.mark.parametrize('msg', PARAMS)
def test_rosbags_reads_our_bytes(msg: Any) -> None:
    theirs = TS.deserialize_cdr(cdr.serialize(msg), msg.ROS_TYPE)
    assert bytes(TS.serialize_cdr(theirs, msg.ROS_TYPE)) == cdr.serialize(msg)


@pytest.mark.parametrize('msg', PARAMS)
def test_every_truncation_raises_value_error(msg: Any) -> None:
    data = cdr.serialize(msg)
    for n in range(len(data)):
        with pytest.raises(ValueError):
            cdr.deserialize(data[:n], msg.ROS_TYPE)


def test_nan_bytes_round_trip() -> None:
    data = cdr.serialize(JointState(_t(1), ['m'], [math.nan], [0.0], [math.nan]))
    assert data == rosbags_bytes(JointState(_t(1), ['m'], [math.nan], [0.0], [math.nan]))
    assert cdr.serialize(cdr.deserialize(data, JointState.ROS_TYPE)) == data


def test_known_layout_single_joint() -> None:
    """Hand-checked offsets (relative to the byte after the header)."""
    data = cdr.serialize(JointState(Header(Time(1, 2), ''), ['master'], [1.0], [2.0], [3.0]))
    assert data[:4] == b'\x00\x01\x00\x00'
    body = data[4:]
    assert struct.unpack_from('<iII', body, 0) == (1, 2, 1)  # sec, nanosec, len('') + 1
    assert body[12:16] == b'\x00\x00\x00\x00'  # NUL + 3 pad
    assert struct.unpack_from('<II', body, 16) == (1, 7)  # one name of 6 chars + NUL
    assert body[24:31] == b'master\x00'
    assert struct.unpack_from('<I4xd', body, 32) == (1, 1.0)  # pad 31->32, count, pad to 40
    assert struct.unpack_from('<I4xdI4xd', body, 48) == (1, 2.0, 1, 3.0)
    assert len(body) == 80


# ---------------------------------------------------------------- fast paths

NAMES = ['', 'a', 'ab', 'abc', 'abcd', 'abcde', 'master', 'slave', 'abcdefgh', 'µ']
STAMPS = [0, 1, 999_999_999, 1_000_000_000, 1_700_000_000_123_456_789, -1, -(2**31) * 10**9]


@pytest.mark.parametrize('name', NAMES)
@pytest.mark.parametrize('stamp', STAMPS)
def test_fast_joint_state_equals_generic(name: str, stamp: int) -> None:
    generic = cdr.serialize(JointState(_t(stamp), [name], [0.125], [-2.5], [1e3]))
    assert cdr.serialize_joint_state(stamp, name, 0.125, -2.5, 1e3) == generic
    assert cdr.joint_state_serializer(name)(stamp, 0.125, -2.5, 1e3) == generic


@pytest.mark.parametrize('frame', ['', 'f', 'frame', 'abcd'])
def test_fast_joint_state_frame_id(frame: str) -> None:
    generic = cdr.serialize(JointState(Header(Time(5, 6), frame), ['slave'], [1.0], [2.0], [3.0]))
    assert cdr.joint_state_serializer('slave', frame)(5_000_000_006, 1.0, 2.0, 3.0) == generic


@pytest.mark.parametrize('stamp', STAMPS)
@pytest.mark.parametrize('pascal,variance', [(0.0, 0.0), (101325.0, 0.0), (6e5, 12.5), (-1.0, math.inf)])
def test_fast_fluid_pressure_equals_generic(stamp: int, pascal: float, variance: float) -> None:
    generic = cdr.serialize(FluidPressure(_t(stamp), pascal, variance))
    assert cdr.serialize_fluid_pressure(stamp, pascal, variance) == generic
    if variance == 0.0:
        assert cdr.serialize_fluid_pressure(stamp, pascal) == generic


@pytest.mark.parametrize('frame', ['', 'p', 'abcdefg', 'abcdefgh'])
def test_fast_fluid_pressure_frame_id(frame: str) -> None:
    generic = cdr.serialize(FluidPressure(Header(Time(5, 6), frame), 2e5, 1.0))
    assert cdr.fluid_pressure_serializer(frame)(5_000_000_006, 2e5, 1.0) == generic


@pytest.mark.parametrize('x', [0.0, -0.0, 1.5, -10.0, math.inf, 1e-310])
def test_fast_float64_equals_generic(x: float) -> None:
    assert cdr.serialize_float64(x) == cdr.serialize(Float64(x)) == rosbags_bytes(Float64(x))


@pytest.mark.parametrize('b', [True, False])
def test_fast_bool_equals_generic(b: bool) -> None:
    assert cdr.serialize_bool(b) == cdr.serialize(Bool(b)) == rosbags_bytes(Bool(b))


@pytest.mark.parametrize('s', ['', 'a', 'abcd', 'x: 1\ny: [1, 2]\n', 'µ'])
def test_fast_string_equals_generic(s: str) -> None:
    assert cdr.serialize_string(s) == cdr.serialize(String(s))


@pytest.mark.parametrize('stamp', [2**31 * 10**9, -(2**31) * 10**9 - 1])
def test_fast_paths_reject_out_of_range_stamp(stamp: int) -> None:
    with pytest.raises(ValueError):
        cdr.serialize_joint_state(stamp, 'm', 0.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        cdr.serialize_fluid_pressure(stamp, 1e5)
    with pytest.raises(ValueError):
        cdr.serialize(Time.from_ns(stamp))


def test_fast_path_is_fast() -> None:
    """Loose bound (CI machines vary); the target is < 2 us per call."""
    import timeit

    n = 20_000
    t = min(timeit.repeat(lambda: cdr.serialize_joint_state(123_456_789, 'master', 0.1, 0.2, 0.3), number=n, repeat=3))
    assert t / n < 10e-6


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize(
    'data,ros_type,match',
    [
        (b'', 'std_msgs/msg/Bool', 'too short'),
        (b'\x00\x01\x00', 'std_msgs/msg/Bool', 'too short'),
        (b'\x00\x00\x00\x00\x01', 'std_msgs/msg/Bool', 'big-endian'),
        (b'\x00\x07\x00\x00\x01', 'std_msgs/msg/Bool', 'unsupported encapsulation'),
        (b'\x01\x01\x00\x00\x01', 'std_msgs/msg/Bool', 'unsupported encapsulation'),
        (b'\x00\x01\x00\x00' + struct.pack('<I', 0xFFFFFFFF) + b'abc\x00', 'std_msgs/msg/String', 'truncated'),
        (b'\x00\x01\x00\x00' + struct.pack('<I', 4) + b'abcd', 'std_msgs/msg/String', 'NUL'),
        (b'\x00\x01\x00\x00' + struct.pack('<I', 3) + b'\xff\xfe\x00', 'std_msgs/msg/String', 'UTF-8'),
        (b'\x00\x01\x00\x00' + b'\x00' * 25, 'std_msgs/msg/Float64', 'trailing'),
        (b'\x00\x01\x00\x00' + b'\x00' * 8, 'std_msgs/msg/NotAType', 'unknown message type'),
        (
            b'\x00\x01\x00\x00' + struct.pack('<iII', 0, 0, 1) + b'\x00\x00\x00\x00' + struct.pack('<I', 10**9),
            'sensor_msgs/msg/JointState',
            'sequence length',
        ),
        (
            b'\x00\x01\x00\x00' + struct.pack('<iII', 0, 0, 1) + b'\x00\x00\x00\x00' + struct.pack('<I', 2**32 - 1),
            'diagnostic_msgs/msg/DiagnosticArray',
            'sequence length',
        ),
    ],
)
def test_malformed_raises_value_error(data: bytes, ros_type: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        cdr.deserialize(data, ros_type)


def test_error_is_cdr_error_and_names_field() -> None:
    data = cdr.serialize(JointState(_t(1), ['master'], [1.0], [2.0], [3.0]))
    with pytest.raises(cdr.CdrError, match=r'JointState\.effort'):
        cdr.deserialize(data[:-4], JointState.ROS_TYPE)


def test_cyclone_padding_is_accepted() -> None:
    """Cyclone DDS may pad to a multiple of 4 and count the padding in the options."""
    data = b'\x00\x01\x00\x03\x01\x00\x00\x00'
    assert cdr.deserialize(data, Bool.ROS_TYPE) == Bool(True)


def test_memoryview_and_bytearray_accepted() -> None:
    data = cdr.serialize(String('abc'))
    assert cdr.deserialize(memoryview(data), String.ROS_TYPE) == String('abc')
    assert cdr.deserialize(bytearray(data), String.ROS_TYPE) == String('abc')


@pytest.mark.parametrize(
    'msg',
    [
        Time(2**31, 0),
        Time(0, -1),
        Time(0, 2**32),
        DiagnosticStatus(level=256),
        DiagnosticStatus(level=-1),
        String('a\x00b'),
        JointState(position=['x']),  # type: ignore[list-item]
    ],
)
def test_serialize_rejects_out_of_range(msg: Any) -> None:
    with pytest.raises(ValueError):
        cdr.serialize(msg)


def test_serialize_rejects_foreign_objects() -> None:
    with pytest.raises(TypeError):
        cdr.serialize(object())  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        cdr.serialize(to_rosbags(Bool(True)))


# ---------------------------------------------------------------- rclpy (the real ROS 2 serializer)


def _to_rclpy(m: Any) -> Any:
    """The ROS 2 Python message (rosidl) with the same fields, built field by field from FIELDS."""
    import importlib

    pkg, _, name = m.ROS_TYPE.split('/')
    cls = getattr(importlib.import_module(f'{pkg}.msg'), name)
    out = cls()
    for fname, kind in m.FIELDS:
        v = getattr(m, fname)
        if kind.endswith('[]') and '/' in kind:
            v = [_to_rclpy(x) for x in v]
        elif '/' in kind:
            v = _to_rclpy(v)
        elif kind == 'float64[]':
            v = [float(x) for x in v]
        elif kind.endswith('[]'):
            v = list(v)
        elif kind == 'uint8' and isinstance(getattr(out, fname), bytes):  # ROS 'byte' (DiagnosticStatus.level)
            v = bytes([v])
        setattr(out, fname, v)
    return out


def _from_rclpy(r: Any, ros_type: str) -> Any:
    cls = MSG_TYPES[ros_type]
    kwargs = {}
    for fname, kind in cls.FIELDS:
        v = getattr(r, fname)
        if kind.endswith('[]') and '/' in kind:
            v = [_from_rclpy(x, kind[:-2]) for x in v]
        elif '/' in kind:
            v = _from_rclpy(v, kind)
        elif kind.endswith('[]'):
            v = [float(x) for x in v] if kind == 'float64[]' else list(v)
        elif isinstance(v, bytes):
            v = v[0]
        kwargs[fname] = v
    return cls(**kwargs)


@pytest.fixture(scope='module')
def wire():
    """``wire(rclpy_message) -> bytes``: what rclpy puts on the wire for it (published, taken raw)."""
    import time

    import rclpy

    from pneu_sim.tools.orchestrate import free_domain

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=free_domain())
    node = rclpy.create_node('wire_check', context=ctx)
    pairs: dict[type, tuple[Any, Any]] = {}

    def send(msg: Any) -> bytes:
        cls = type(msg)
        if cls not in pairs:
            topic = f'/wire_{cls.__name__.lower()}'
            pairs[cls] = (node.create_publisher(cls, topic, 10),
                          node.create_subscription(cls, topic, lambda _m: None, 10, raw=True))
            end = time.monotonic() + 10
            while pairs[cls][0].get_subscription_count() < 1 and time.monotonic() < end:
                time.sleep(0.01)
        pub, sub = pairs[cls]
        pub.publish(msg)
        end = time.monotonic() + 10
        while time.monotonic() < end:
            got = sub.handle.take_message(cls, True)
            if got is not None:
                return got[0]
            time.sleep(0.002)
        raise AssertionError(f'{cls.__name__} did not come back')

    try:
        yield send
    finally:
        node.destroy_node()
        ctx.try_shutdown()


@pytest.mark.parametrize('msg', PARAMS)
def test_wire_bytes_equal_rclpy(msg: Any, wire, monkeypatch: pytest.MonkeyPatch) -> None:
    """What rclpy (rmw_fastrtps) publishes for the same message: the same length and the same bytes but for
    the alignment padding, which Fast DDS does not clear (a reused buffer keeps an earlier message's bytes
    there; ours are zeros), and it reads back."""
    theirs = wire(_to_rclpy(msg))
    ours = cdr.serialize(msg)
    assert len(ours) == len(theirs)
    assert same_but_padding(ours, theirs, _padding_mask(msg, monkeypatch)), (ours.hex(), theirs.hex())
    assert cdr.deserialize(theirs, msg.ROS_TYPE) == msg


def _padding_mask(msg: Any, monkeypatch: pytest.MonkeyPatch) -> list[bool]:
    """Which bytes of ``cdr.serialize(msg)`` are alignment padding (serialized again with 0xFF padding)."""
    zeros = cdr.serialize(msg)
    with monkeypatch.context() as m:
        m.setattr(cdr, '_ZEROS', tuple(b'\xff' * i for i in range(8)))
        ones = cdr.serialize(msg)
    assert len(ones) == len(zeros)
    return [a != b for a, b in zip(zeros, ones)]


def same_but_padding(ours: bytes, theirs: bytes, mask: list[bool]) -> bool:
    """Equal byte for byte, except where ``mask`` marks alignment padding and in the bytes after the payload.

    ``serialize_message`` (rmw_fastrtps, Fast CDR) leaves the padding bytes
    uninitialized and returns its size estimate's buffer, which can be up to
    ``cdr.MAX_TRAILING_BYTES`` longer (see there); the values and the layout
    are what must agree.  What rclpy puts on the wire is compared byte for
    byte in ``test_wire_bytes_equal_rclpy``.
    """
    if not 0 <= len(theirs) - len(ours) <= cdr.MAX_TRAILING_BYTES:
        return False
    return all(p or a == b for a, b, p in zip(ours, theirs, mask))


@pytest.mark.parametrize('msg', PARAMS)
def test_matches_rclpy_serialize_message(msg: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    """The bytes of rclpy's serialize_message (rmw_fastrtps' typesupport) but for its uninitialized
    padding, and each side reads the other's."""
    from rclpy.serialization import deserialize_message, serialize_message

    theirs = serialize_message(_to_rclpy(msg))
    ours = cdr.serialize(msg)
    assert same_but_padding(ours, theirs, _padding_mask(msg, monkeypatch)), (ours.hex(), theirs.hex())
    assert cdr.deserialize(theirs, msg.ROS_TYPE) == msg
    back = deserialize_message(ours, type(_to_rclpy(msg)))
    assert _from_rclpy(back, msg.ROS_TYPE) == msg


@pytest.mark.parametrize('stamp_ns, name, session, values', [
    (0, 'master', '', (0.0, 0.0, 0.0)),
    (1_797_440_685_669_786_703, 'slave', '0123456789abcdef', (0.075, -0.3, 21.5)),
    (-5, 'master', 'x', (float('inf'), float('nan'), -1e300)),
])
def test_fast_paths_match_rclpy(stamp_ns: int, name: str, session: str, values: tuple[float, float, float],
                                monkeypatch: pytest.MonkeyPatch) -> None:
    """The 500 Hz serializers and the fast JointState reader against rclpy, for every stream type (the fast
    paths equal the generic serializer, tested above, so the same padding mask applies)."""
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import FluidPressure as RFluidPressure
    from sensor_msgs.msg import JointState as RJointState
    from std_msgs.msg import Bool as RBool
    from std_msgs.msg import Float64 as RFloat64

    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    r = RJointState(name=[name], position=[values[0]], velocity=[values[1]], effort=[values[2]])
    r.header.stamp.sec, r.header.stamp.nanosec, r.header.frame_id = sec, nsec, session
    ours = cdr.joint_state_serializer(name, session)(stamp_ns, *values)
    generic = JointState(Header(Time.from_ns(stamp_ns), session), [name], [values[0]], [values[1]], [values[2]])
    assert ours == cdr.serialize(generic)
    assert same_but_padding(ours, serialize_message(r), _padding_mask(generic, monkeypatch))
    got = cdr.joint_state_reader(name, session)(ours)
    assert got[0] == stamp_ns and np.array_equal(np.array(got[1:]), np.array(values), equal_nan=True)
    back = deserialize_message(ours, RJointState)
    assert list(back.name) == [name] and back.header.frame_id == session
    fp = RFluidPressure(fluid_pressure=values[0] if math.isfinite(values[0]) else 3e5)
    fp.header.stamp.sec, fp.header.stamp.nanosec = sec, nsec
    gfp = FluidPressure(Header(Time.from_ns(stamp_ns), ''), fp.fluid_pressure, 0.0)
    assert same_but_padding(cdr.fluid_pressure_serializer()(stamp_ns, fp.fluid_pressure), serialize_message(fp),
                            _padding_mask(gfp, monkeypatch))
    assert cdr.serialize_float64(values[2]) == serialize_message(RFloat64(data=values[2]))
    for b in (True, False):
        assert same_but_padding(cdr.serialize_bool(b), serialize_message(RBool(data=b)),
                                _padding_mask(Bool(b), monkeypatch))
    from std_msgs.msg import String as RString

    assert cdr.serialize_string('a: 1\nb: [2]') == serialize_message(RString(data='a: 1\nb: [2]'))


def test_fast_reader_refuses_other_layouts() -> None:
    read = cdr.joint_state_reader('master', 'abc')
    assert read(cdr.joint_state_serializer('slave', 'abc')(1, 0.0, 0.0, 0.0)) is None
    assert read(cdr.joint_state_serializer('master', 'abd')(1, 0.0, 0.0, 0.0)) is None
    assert read(cdr.serialize(JointState(_t(1), ['master', 'x'], [1.0, 2.0], [0.0, 0.0], [0.0, 0.0]))) is None
    assert read(b'') is None
