"""CDR (XCDR1, little endian) serialization of the messages in :mod:`pneu_msgs_py.msg`.

The byte layout is the one ROS 2 puts on the wire (``rmw_fastrtps_cpp``, the
project's middleware, and any other RMW of Jazzy) and that ``rosbag2``
records, and is checked in the tests against
``rosbags``' ``Typestore.serialize_cdr`` for ROS 2 Jazzy:

* a 4-byte encapsulation header ``00 01 00 00`` (``CDR_LE``, options 0);
* every primitive is aligned to its own size (1, 4 or 8 bytes), **relative to
  the first byte after the header**;
* a string is a uint32 length that counts the terminating NUL, the UTF-8
  bytes, and the NUL;
* a sequence is a uint32 element count followed by the elements; for a
  non-empty ``float64[]`` the first element is aligned to 8 bytes (an empty
  sequence adds no padding).

:func:`serialize` / :func:`deserialize` work on the dataclasses of
:mod:`pneu_msgs_py.msg`. The ``serialize_*`` fast paths take primitives, build no
dataclass and use one precompiled :class:`struct.Struct` each; they are meant
for the 500 Hz control loops.

Deserialization raises :class:`CdrError` (a :class:`ValueError`) on truncated
or malformed input, never :class:`IndexError` or :class:`struct.error`.
Only the standard library is used.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from .msg import MSG_TYPES, Message

__all__ = [
    'CdrError',
    'ENCAPSULATION_CDR_LE',
    'deserialize',
    'fluid_pressure_serializer',
    'header_stamp_ns',
    'joint_state_reader',
    'joint_state_serializer',
    'joint_states_reader',
    'joint_states_serializer',
    'serialize',
    'serialize_bool',
    'serialize_float64',
    'serialize_fluid_pressure',
    'serialize_joint_state',
    'serialize_string',
]

ENCAPSULATION_CDR_LE = b'\x00\x01\x00\x00'
"""Encapsulation header written by :func:`serialize`: CDR little endian, options 0."""

_NS_PER_S = 1_000_000_000
_ZEROS = (b'', b'\x00', b'\x00\x00', b'\x00\x00\x00', b'\x00' * 4, b'\x00' * 5, b'\x00' * 6, b'\x00' * 7)


MAX_TRAILING_BYTES = 16
"""Bytes after the payload that :func:`deserialize` ignores.  Cyclone DDS pads
to 4 bytes; ``rclpy.serialization.serialize_message`` (rmw_fastrtps) returns
the buffer of Fast CDR's size estimate, which reserves 8-byte alignment even
for an empty ``float64[]`` (4 bytes each: up to 8 for a JointState seen, 12
possible), with the padding left uninitialized.  What goes on the wire has
neither."""


class CdrError(ValueError):
    """Data cannot be (de)serialized: truncated, malformed or out of range."""


# --------------------------------------------------------------------------
# Generic serializer
# --------------------------------------------------------------------------
# A message is serialized by a closure compiled once per ROS type from the
# class' FIELDS table. All offsets are relative to the first byte after the
# 4-byte encapsulation header, i.e. ``len(buf) - 4``.

_Encoder = Callable[[bytearray, Any], None]
_Decoder = Callable[[bytes, int], tuple[Any, int]]

_PRIM_FMT: dict[str, tuple[struct.Struct, int]] = {
    'int32': (struct.Struct('<i'), 4),
    'uint32': (struct.Struct('<I'), 4),
    'uint8': (struct.Struct('<B'), 1),
    'float64': (struct.Struct('<d'), 8),
}
_U32 = struct.Struct('<I')


def _pad(buf: bytearray, size: int) -> None:
    """Append zero bytes so that ``len(buf) - 4`` is a multiple of `size`."""
    pad = (4 - len(buf)) % size
    if pad:
        buf += _ZEROS[pad]


def _encode_str(buf: bytearray, value: str, where: str) -> None:
    raw = value.encode('utf-8')
    if b'\x00' in raw:
        raise CdrError(f'{where}: string contains NUL, not representable in a ROS string')
    _pad(buf, 4)
    buf += _U32.pack(len(raw) + 1)
    buf += raw
    buf += b'\x00'


def _prim_encoder(kind: str, where: str) -> _Encoder:
    if kind == 'string':

        def enc_str(buf: bytearray, value: Any) -> None:
            _encode_str(buf, value, where)

        return enc_str
    if kind == 'bool':

        def enc_bool(buf: bytearray, value: Any) -> None:
            buf += b'\x01' if value else b'\x00'

        return enc_bool
    st, size = _PRIM_FMT[kind]
    pack = st.pack

    def enc_prim(buf: bytearray, value: Any) -> None:
        _pad(buf, size)
        try:
            buf += pack(value)
        except struct.error as exc:
            raise CdrError(f'{where}: {value!r} does not fit {kind}: {exc}') from None

    return enc_prim


def _seq_encoder(kind: str, where: str) -> _Encoder:
    if kind == 'float64':

        def enc_f64_seq(buf: bytearray, values: Any) -> None:
            n = len(values)
            _pad(buf, 4)
            buf += _U32.pack(n)
            if n:
                _pad(buf, 8)
                try:
                    buf += struct.pack(f'<{n}d', *values)
                except struct.error as exc:
                    raise CdrError(f'{where}: not a sequence of float64: {exc}') from None

        return enc_f64_seq
    elem = _field_encoder(kind, f'{where}[]')

    def enc_seq(buf: bytearray, values: Any) -> None:
        _pad(buf, 4)
        buf += _U32.pack(len(values))
        for v in values:
            elem(buf, v)

    return enc_seq


def _struct_encoder(ros_type: str, where: str) -> _Encoder:
    cls = MSG_TYPES[ros_type]
    parts = [(name, _field_encoder(kind, f'{where}.{name}')) for name, kind in cls.FIELDS]

    def enc_struct(buf: bytearray, msg: Any) -> None:
        for name, enc in parts:
            enc(buf, getattr(msg, name))

    return enc_struct


def _field_encoder(kind: str, where: str) -> _Encoder:
    if kind.endswith('[]'):
        return _seq_encoder(kind[:-2], where)
    if '/' in kind:
        return _struct_encoder(kind, where)
    return _prim_encoder(kind, where)


_ENCODERS: dict[str, _Encoder] = {}


def serialize(msg: Message) -> bytes:
    """Serialize a message dataclass to CDR bytes.

    Parameters
    ----------
    msg : Message
        An instance of one of the classes in :mod:`pneu_msgs_py.msg`.

    Returns
    -------
    bytes
        Encapsulation header ``00 01 00 00`` followed by the XCDR1 little
        endian payload, byte-identical to ROS 2 / ``rosbags``.

    Raises
    ------
    CdrError
        A value is out of range for its field (e.g. ``sec`` beyond int32) or a
        string contains NUL.
    TypeError
        `msg` is not one of the known message classes.
    """
    ros_type = getattr(msg, 'ROS_TYPE', None)
    if ros_type not in MSG_TYPES or not isinstance(msg, MSG_TYPES[ros_type]):
        raise TypeError(f'not a pneu_msgs_py message: {type(msg).__name__}')
    enc = _ENCODERS.get(ros_type)
    if enc is None:
        enc = _ENCODERS[ros_type] = _struct_encoder(ros_type, ros_type)
    buf = bytearray(ENCAPSULATION_CDR_LE)
    enc(buf, msg)
    return bytes(buf)


# --------------------------------------------------------------------------
# Generic deserializer
# --------------------------------------------------------------------------
# Decoders take (data, pos) with pos an absolute index into data (the header
# is 4 bytes, so the CDR offset is pos - 4) and return (value, new_pos).


def _need(data: bytes, pos: int, size: int, where: str) -> None:
    if pos + size > len(data):
        raise CdrError(
            f'{where}: truncated, need {size} byte(s) at offset {pos - 4} '
            f'but only {max(0, len(data) - pos)} left ({len(data)} bytes in total)'
        )


def _aligned(pos: int, size: int) -> int:
    return pos + (4 - pos) % size


def _decode_str(data: bytes, pos: int, where: str) -> tuple[str, int]:
    pos = _aligned(pos, 4)
    _need(data, pos, 4, where)
    (n,) = _U32.unpack_from(data, pos)
    pos += 4
    if n == 0:  # not ROS 2's encoding, but tolerated by every CDR reader
        return '', pos
    _need(data, pos, n, f'{where} (string length {n})')
    end = pos + n - 1
    if data[end] != 0:
        raise CdrError(f'{where}: string at offset {pos - 4} is not NUL-terminated')
    try:
        return data[pos:end].decode('utf-8'), end + 1
    except UnicodeDecodeError as exc:
        raise CdrError(f'{where}: string is not valid UTF-8: {exc}') from None


def _prim_decoder(kind: str, where: str) -> _Decoder:
    if kind == 'string':

        def dec_str(data: bytes, pos: int) -> tuple[Any, int]:
            return _decode_str(data, pos, where)

        return dec_str
    if kind == 'bool':

        def dec_bool(data: bytes, pos: int) -> tuple[Any, int]:
            _need(data, pos, 1, where)
            return data[pos] != 0, pos + 1

        return dec_bool
    st, size = _PRIM_FMT[kind]
    unpack_from = st.unpack_from

    def dec_prim(data: bytes, pos: int) -> tuple[Any, int]:
        pos = _aligned(pos, size)
        _need(data, pos, size, where)
        return unpack_from(data, pos)[0], pos + size

    return dec_prim


def _seq_count(data: bytes, pos: int, min_elem: int, where: str) -> tuple[int, int]:
    pos = _aligned(pos, 4)
    _need(data, pos, 4, where)
    (n,) = _U32.unpack_from(data, pos)
    pos += 4
    if n * min_elem > len(data) - pos:
        raise CdrError(
            f'{where}: sequence length {n} at offset {pos - 8} exceeds the '
            f'{len(data) - pos} byte(s) left'
        )
    return n, pos


def _seq_decoder(kind: str, where: str) -> _Decoder:
    if kind == 'float64':

        def dec_f64_seq(data: bytes, pos: int) -> tuple[Any, int]:
            n, pos = _seq_count(data, pos, 8, where)
            if not n:
                return [], pos
            pos = _aligned(pos, 8)
            _need(data, pos, 8 * n, where)
            return list(struct.unpack_from(f'<{n}d', data, pos)), pos + 8 * n

        return dec_f64_seq
    # Minimum wire size of one element, to reject absurd counts before looping.
    min_elem = 1 if kind == 'bool' or kind == 'uint8' else 4
    elem = _field_decoder(kind, f'{where}[]')

    def dec_seq(data: bytes, pos: int) -> tuple[Any, int]:
        n, pos = _seq_count(data, pos, min_elem, where)
        out = []
        for _ in range(n):
            v, pos = elem(data, pos)
            out.append(v)
        return out, pos

    return dec_seq


def _struct_decoder(ros_type: str, where: str) -> _Decoder:
    cls = MSG_TYPES[ros_type]
    decs = [_field_decoder(kind, f'{where}.{name}') for name, kind in cls.FIELDS]

    def dec_struct(data: bytes, pos: int) -> tuple[Any, int]:
        args = []
        for dec in decs:
            v, pos = dec(data, pos)
            args.append(v)
        return cls(*args), pos

    return dec_struct


def _field_decoder(kind: str, where: str) -> _Decoder:
    if kind.endswith('[]'):
        return _seq_decoder(kind[:-2], where)
    if '/' in kind:
        return _struct_decoder(kind, where)
    return _prim_decoder(kind, where)


_DECODERS: dict[str, _Decoder] = {}


def _check_header(data: bytes, ros_type: str) -> None:
    if len(data) < 4:
        raise CdrError(f'{ros_type}: {len(data)} byte(s), too short for the CDR encapsulation header')
    kind = data[0:2]
    if kind != b'\x00\x01':
        if kind == b'\x00\x00':
            raise CdrError(f'{ros_type}: big-endian CDR (encapsulation 00 00) is not supported')
        raise CdrError(
            f'{ros_type}: unsupported encapsulation {data[0:4].hex(" ")}, expected 00 01 (CDR_LE, XCDR1)'
        )
    # Bytes 2-3 are options (some RMWs put the number of trailing padding
    # bytes in the low 2 bits); their content does not matter here.


def deserialize(data: bytes | bytearray | memoryview, ros_type: str) -> Message:
    """Deserialize CDR bytes to a message dataclass.

    Parameters
    ----------
    data : bytes-like
        Encapsulation header plus XCDR1 little endian payload. Up to
        :data:`MAX_TRAILING_BYTES` trailing bytes are accepted (see there).
    ros_type : str
        ROS 2 type name, e.g. ``'sensor_msgs/msg/JointState'``.

    Returns
    -------
    Message
        Instance of ``MSG_TYPES[ros_type]``.

    Raises
    ------
    CdrError
        (a ``ValueError``) Unknown type, wrong encapsulation, truncated data,
        lengths beyond the buffer, invalid strings or trailing garbage.
    """
    if ros_type not in MSG_TYPES:
        raise CdrError(f'unknown message type {ros_type!r}; known: {sorted(MSG_TYPES)}')
    data = bytes(data)
    _check_header(data, ros_type)
    dec = _DECODERS.get(ros_type)
    if dec is None:
        dec = _DECODERS[ros_type] = _struct_decoder(ros_type, ros_type)
    msg, pos = dec(data, 4)
    if len(data) - pos > MAX_TRAILING_BYTES:
        raise CdrError(f'{ros_type}: {len(data) - pos} unexpected trailing byte(s) after offset {pos - 4}')
    return msg


# --------------------------------------------------------------------------
# Fast paths (no dataclasses, one precompiled Struct each)
# --------------------------------------------------------------------------


def _rel_pad(off: int, size: int) -> int:
    return (-off) % size


def _string_block(off: int, text: str) -> tuple[bytes, int]:
    """CDR bytes of a string starting at relative offset `off` (padding included)."""
    raw = text.encode('utf-8')
    if b'\x00' in raw:
        raise CdrError(f'string {text!r} contains NUL')
    pad = _rel_pad(off, 4)
    block = _ZEROS[pad] + _U32.pack(len(raw) + 1) + raw + b'\x00'
    return block, off + len(block)


def _header_block(frame_id: str) -> tuple[bytes, int]:
    """Bytes of ``header.frame_id`` after the stamp (relative offset 8)."""
    return _string_block(8, frame_id)


def _joint_state_prefix(frame_id: str, names: tuple[str, ...]) -> bytes:
    """Bytes of a JointState of ``len(names)`` joints after the stamp and before ``position[0]``: the frame_id,
    the names, the position array's length and the padding to 8 (what the fast paths hold fixed)."""
    mid, off = _header_block(frame_id)
    pad = _rel_pad(off, 4)  # name: string[len(names)]
    mid += _ZEROS[pad] + _U32.pack(len(names))
    off += pad + 4
    for text in names:
        blk, off = _string_block(off, text)
        mid += blk
    pad = _rel_pad(off, 4)  # position: float64[len(names)], its first element 8-aligned
    mid += _ZEROS[pad] + _U32.pack(len(names))
    off += pad + 4
    return mid + _ZEROS[_rel_pad(off, 8)]


def joint_state_serializer(name: str, frame_id: str = '') -> Callable[[int, float, float, float], bytes]:
    """Compile a serializer for single-joint ``sensor_msgs/msg/JointState``.

    Parameters
    ----------
    name : str
        The joint name (``name == [name]``).
    frame_id : str, optional
        ``header.frame_id``, default empty.

    Returns
    -------
    callable
        ``f(stamp_ns, position, velocity, effort) -> bytes`` with `stamp_ns`
        in ns, `position` in m, `velocity` in m/s and `effort` in N; the bytes
        equal ``serialize(JointState(...))`` of the same one-joint message.
        Raises :class:`CdrError` if the stamp is outside the int32 seconds
        range.
    """
    mid = _joint_state_prefix(frame_id, (name,))
    # then (8-aligned): d | I 4x d | I 4x d
    st = struct.Struct(f'<4siI{len(mid)}sdI4xdI4xd')
    pack = st.pack
    hdr = ENCAPSULATION_CDR_LE

    def serialize_one_joint(stamp_ns: int, position: float, velocity: float, effort: float) -> bytes:
        sec, nanosec = divmod(stamp_ns, _NS_PER_S)
        try:
            return pack(hdr, sec, nanosec, mid, position, 1, velocity, 1, effort)
        except struct.error as exc:
            raise CdrError(f'JointState fast path: {exc} (stamp_ns={stamp_ns!r})') from None

    return serialize_one_joint


def joint_state_reader(name: str, frame_id: str = '') -> Callable[[bytes], tuple[int, float, float, float] | None]:
    """Compile a reader for the bytes :func:`joint_state_serializer` makes (same name and frame_id).

    Returns
    -------
    callable
        ``f(data) -> (stamp_ns, position, velocity, effort)`` when `data` is
        exactly a one-joint JointState with this `name` and `frame_id` (any
        stamp and values, either CDR little-endian options), else None: the
        caller then decodes with :func:`deserialize`, which says what is wrong.
        The fast path of the nodes' input (one ``struct.unpack``).
    """
    ser = joint_state_serializer(name, frame_id)
    mid = ser(0, 0.0, 0.0, 0.0)[12:-40]  # after the stamp, before position[0] (d I 4x d I 4x d: 40 bytes)
    st = struct.Struct(f'<2s2siI{len(mid)}sdI4xdI4xd')
    unpack, size = st.unpack, st.size

    def read_one_joint(data: bytes) -> tuple[int, float, float, float] | None:
        if len(data) != size:
            return None
        enc, _opt, sec, nanosec, m, position, n1, velocity, n2, effort = unpack(data)
        if enc != b'\x00\x01' or m != mid or n1 != 1 or n2 != 1:
            return None
        return sec * _NS_PER_S + nanosec, position, velocity, effort

    return read_one_joint


def joint_states_serializer(
    names: Sequence[str], frame_id: str = ''
) -> Callable[[int, Sequence[float], Sequence[float], Sequence[float]], bytes]:
    """Compile a serializer for a ``sensor_msgs/msg/JointState`` of the joints ``names`` (one or more).

    The sides' samples: the device's joint first, then the joints a control law adds to carry its own values
    with the same delay (``tdpa``: ``[role, role + '_energy']``, the passivity observer's energies).

    Returns
    -------
    callable
        ``f(stamp_ns, positions, velocities, efforts) -> bytes``, one value per joint in each (ns; m, m/s, N for
        the device's joint); the bytes equal ``serialize(JointState(...))`` of the same message.  Raises
        :class:`CdrError` if the stamp is outside the int32 seconds range or an array has another length.
    """
    n = len(names)
    if n < 1:
        raise CdrError('a JointState serializer needs at least one joint')
    mid = _joint_state_prefix(frame_id, tuple(names))
    # then (8-aligned): n d | I 4x n d | I 4x n d
    st = struct.Struct(f'<4siI{len(mid)}s{n}dI4x{n}dI4x{n}d')
    pack = st.pack
    hdr = ENCAPSULATION_CDR_LE

    def serialize_joints(stamp_ns: int, positions: Sequence[float], velocities: Sequence[float],
                         efforts: Sequence[float]) -> bytes:
        sec, nanosec = divmod(stamp_ns, _NS_PER_S)
        if not len(positions) == len(velocities) == len(efforts) == n:
            raise CdrError(f'JointState fast path: {n} joints, got arrays of {len(positions)}, {len(velocities)}, '
                           f'{len(efforts)}')
        try:
            return pack(hdr, sec, nanosec, mid, *positions, n, *velocities, n, *efforts)
        except struct.error as exc:
            raise CdrError(f'JointState fast path: {exc} (stamp_ns={stamp_ns!r})') from None

    return serialize_joints


def joint_states_reader(
    names: Sequence[str], frame_id: str = ''
) -> Callable[[bytes], tuple[int, tuple[float, ...], tuple[float, ...], tuple[float, ...]] | None]:
    """Compile a reader for the bytes :func:`joint_states_serializer` makes (same names and frame_id).

    Returns
    -------
    callable
        ``f(data) -> (stamp_ns, positions, velocities, efforts)`` when `data` is exactly such a JointState (any
        stamp and values, either CDR little-endian options), else None: the caller then decodes with
        :func:`deserialize`, which says what is wrong.  One ``struct.unpack``.
    """
    n = len(names)
    ser = joint_states_serializer(names, frame_id)
    tail = 24 * n + 16  # n d | I 4x n d | I 4x n d after the prefix
    mid = ser(0, (0.0,) * n, (0.0,) * n, (0.0,) * n)[12:-tail]
    st = struct.Struct(f'<2s2siI{len(mid)}s{n}dI4x{n}dI4x{n}d')
    unpack, size = st.unpack, st.size

    def read_joints(data: bytes) -> tuple[int, tuple[float, ...], tuple[float, ...], tuple[float, ...]] | None:
        if len(data) != size:
            return None
        fields = unpack(data)
        enc, _opt, sec, nanosec, m = fields[:5]
        positions, n1 = fields[5:5 + n], fields[5 + n]
        velocities, n2 = fields[6 + n:6 + 2 * n], fields[6 + 2 * n]
        efforts = fields[7 + 2 * n:]
        if enc != b'\x00\x01' or m != mid or n1 != n or n2 != n:
            return None
        return sec * _NS_PER_S + nanosec, positions, velocities, efforts

    return read_joints


_HEADER_STAMP = struct.Struct('<iI')


def header_stamp_ns(data: bytes) -> int | None:
    """``header.stamp`` (ns) of the CDR bytes of a stamped message (``std_msgs/Header`` first, right after the
    4-byte encapsulation header), read without decoding the rest; None for bytes too short to hold one."""
    try:
        sec, nanosec = _HEADER_STAMP.unpack_from(data, 4)
    except struct.error:
        return None
    return sec * _NS_PER_S + nanosec


_JS_FAST: dict[str, Callable[[int, float, float, float], bytes]] = {}


def serialize_joint_state(stamp_ns: int, name: str, position: float, velocity: float, effort: float) -> bytes:
    """Serialize a single-joint ``sensor_msgs/msg/JointState`` (empty frame_id).

    Parameters
    ----------
    stamp_ns : int
        ``header.stamp``, ns.
    name : str
        Joint name.
    position : float
        Position, m.
    velocity : float
        Velocity, m/s.
    effort : float
        Force, N.

    Returns
    -------
    bytes
        Same bytes as the generic :func:`serialize`.
    """
    try:
        f = _JS_FAST[name]
    except KeyError:
        f = _JS_FAST[name] = joint_state_serializer(name)
    return f(stamp_ns, position, velocity, effort)


class FluidPressureSerializer(Protocol):
    """``f(stamp_ns, pascal, variance=0.0) -> bytes`` (:func:`fluid_pressure_serializer`)."""

    def __call__(self, stamp_ns: int, pascal: float, variance: float = 0.0) -> bytes: ...


def fluid_pressure_serializer(frame_id: str = '') -> FluidPressureSerializer:
    """Compile a serializer for ``sensor_msgs/msg/FluidPressure``.

    Parameters
    ----------
    frame_id : str, optional
        ``header.frame_id``, default empty.

    Returns
    -------
    callable
        ``f(stamp_ns, pascal, variance) -> bytes``; stamp in ns, pressure in
        Pa, variance in Pa^2.
    """
    mid, off = _header_block(frame_id)
    pad = _rel_pad(off, 8)
    mid += _ZEROS[pad]
    st = struct.Struct(f'<4siI{len(mid)}sdd')
    pack = st.pack
    hdr = ENCAPSULATION_CDR_LE

    def serialize_fp(stamp_ns: int, pascal: float, variance: float = 0.0) -> bytes:
        sec, nanosec = divmod(stamp_ns, _NS_PER_S)
        try:
            return pack(hdr, sec, nanosec, mid, pascal, variance)
        except struct.error as exc:
            raise CdrError(f'FluidPressure fast path: {exc} (stamp_ns={stamp_ns!r})') from None

    return serialize_fp


_serialize_fp_noframe = fluid_pressure_serializer('')


def serialize_fluid_pressure(stamp_ns: int, pascal: float, variance: float = 0.0) -> bytes:
    """Serialize a ``sensor_msgs/msg/FluidPressure`` (empty frame_id).

    Parameters
    ----------
    stamp_ns : int
        ``header.stamp``, ns.
    pascal : float
        ``fluid_pressure``, Pa absolute.
    variance : float, optional
        Pa^2, default 0 (unknown).

    Returns
    -------
    bytes
        Same bytes as the generic :func:`serialize`.
    """
    return _serialize_fp_noframe(stamp_ns, pascal, variance)


_F64_PACK = struct.Struct('<4sd').pack


def serialize_float64(x: float) -> bytes:
    """Serialize a ``std_msgs/msg/Float64``.

    Parameters
    ----------
    x : float
        ``data`` (valve command, V, in this project).

    Returns
    -------
    bytes
        12 bytes: header and the little endian double.
    """
    try:
        return _F64_PACK(ENCAPSULATION_CDR_LE, x)
    except struct.error as exc:
        raise CdrError(f'Float64: {exc}') from None


_BOOL_TRUE = ENCAPSULATION_CDR_LE + b'\x01'
_BOOL_FALSE = ENCAPSULATION_CDR_LE + b'\x00'


def serialize_bool(b: bool) -> bytes:
    """Serialize a ``std_msgs/msg/Bool``.

    Parameters
    ----------
    b : bool
        ``data``.

    Returns
    -------
    bytes
        5 bytes: header and 0x00 or 0x01.
    """
    return _BOOL_TRUE if b else _BOOL_FALSE


def serialize_string(text: str) -> bytes:
    """Serialize a ``std_msgs/msg/String``.

    Parameters
    ----------
    text : str
        ``data``.

    Returns
    -------
    bytes
        Same bytes as the generic :func:`serialize`.
    """
    blk, _ = _string_block(0, text)
    return ENCAPSULATION_CDR_LE + blk
