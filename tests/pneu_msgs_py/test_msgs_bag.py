"""rosbag2 round trips: our reader, rosbags' reader, the mcap package; determinism; errors."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from pneu_msgs_py import cdr
from pneu_msgs_py import topics as tp
from pneu_msgs_py.bag import BagReader, BagWriter, JointStateArrays, ScalarArrays, read_arrays, rosbags_qos
from pneu_msgs_py.msg import (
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
T0 = 1_700_000_000_000_000_000  # ns
DT = 2_000_000  # ns, 500 Hz


def _hdr(ns: int) -> Header:
    return Header(Time.from_ns(ns), '')


def sample_messages(steps: int = 120) -> list[tuple[str, int, Any]]:
    """Messages on every contract topic, interleaved, some log times equal."""
    out: list[tuple[str, int, Any]] = [
        (tp.SCENARIO, T0, String('name: step\ndelay_ms: 50\nparams: {mass_kg: 0.25, odd: "µ"}\n'))
    ]
    for k in range(steps):
        t = T0 + k * DT
        y, v, f = 0.001 * k, 0.01 * math.sin(k), -0.5 * k
        out += [
            (tp.MASTER_STATE, t, JointState(_hdr(t), ['master'], [y], [v], [f])),
            (tp.SLAVE_STATE, t, JointState(_hdr(t), ['slave'], [-y], [-v], [2 * f])),
            (tp.SLAVE_MASTER_STATE, t + 50_000_000, JointState(_hdr(t), ['master'], [y], [v], [f])),
            (tp.MASTER_SLAVE_STATE, t + 50_000_000, JointState(_hdr(t), ['slave'], [-y], [-v], [2 * f])),
            (tp.MASTER_PRESSURE_P, t + 1, FluidPressure(_hdr(t), 3e5 + k, 0.0)),
            (tp.MASTER_PRESSURE_N, t + 1, FluidPressure(_hdr(t), 2e5 - k, 0.0)),
            (tp.SLAVE_PRESSURE_P, t + 2, FluidPressure(_hdr(t), 4e5 + k, 1.0)),
            (tp.SLAVE_PRESSURE_N, t + 2, FluidPressure(_hdr(t), 1e5 + k, 1.0)),
            (tp.MASTER_VALVE_CMD, t + 3, Float64(0.1 * k)),
            (tp.SLAVE_VALVE_CMD, t + 3, Float64(-0.1 * k)),
            (tp.SLAVE_CONTACT, t + 3, Bool(k % 3 == 0)),
        ]
        if k % 40 == 0:
            for name in (tp.MASTER_STATUS, tp.SLAVE_STATUS, tp.CHANNEL_STATUS):
                out.append(
                    (
                        name,
                        t + 4,
                        DiagnosticArray(
                            _hdr(t),
                            [
                                DiagnosticStatus(DiagnosticStatus.OK, name, 'running', 'sim', [KeyValue('k', str(k))]),
                                DiagnosticStatus(DiagnosticStatus.WARN, 'timing', 'late', '', []),
                            ],
                        ),
                    )
                )
    return out


MESSAGES = sample_messages()
# Expected read order: log time, ties in write order.
ORDERED = sorted(MESSAGES, key=lambda x: x[1])


def write_bag(path: Path, msgs: list[tuple[str, int, Any]] = MESSAGES, as_bytes: bool = True) -> Path:
    with BagWriter(path) as bag:
        for topic, t, m in msgs:
            bag.write(topic, t, cdr.serialize(m) if as_bytes else m)
    return path


@pytest.fixture(scope='module')
def bag_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_bag(tmp_path_factory.mktemp('bags') / 'run')


def test_layout(bag_path: Path) -> None:
    assert sorted(p.name for p in bag_path.iterdir()) == ['metadata.yaml', 'run.mcap']


def test_metadata_yaml(bag_path: Path) -> None:
    info = yaml.safe_load((bag_path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['run.mcap']
    assert info['message_count'] == len(MESSAGES)
    assert info['starting_time']['nanoseconds_since_epoch'] == ORDERED[0][1]
    assert info['duration']['nanoseconds'] == ORDERED[-1][1] - ORDERED[0][1]
    by_name = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert list(by_name) == list(tp.TOPICS)
    for name, spec in tp.TOPICS.items():
        meta = by_name[name]['topic_metadata']
        assert by_name[name]['message_count'] == sum(1 for x in MESSAGES if x[0] == name)
        assert meta['type'] == spec.ros_type
        assert meta['serialization_format'] == 'cdr'
        assert meta['type_description_hash'] == TS.hash_rihs01(spec.ros_type)
        (qos,) = meta['offered_qos_profiles']
        assert (qos['reliability'], qos['durability'], qos['history'], qos['depth']) == (
            spec.qos.reliability,
            spec.qos.durability,
            spec.qos.history,
            spec.qos.depth,
        )
        assert qos['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
        assert qos['liveliness'] == 'automatic'


# ------------------------------------------------------------ (a) our reader


def test_our_reader_topics(bag_path: Path) -> None:
    topics = BagReader(bag_path).topics()
    assert list(topics) == list(tp.TOPICS)
    for name, spec in tp.TOPICS.items():
        assert topics[name] == (spec.ros_type, sum(1 for x in MESSAGES if x[0] == name))
        assert topics[name].ros_type == spec.ros_type


def test_our_reader_messages_in_log_time_order(bag_path: Path) -> None:
    got = list(BagReader(bag_path).messages())
    assert got == ORDERED


def test_our_reader_topic_filter(bag_path: Path) -> None:
    got = list(BagReader(bag_path).messages([tp.SLAVE_CONTACT, tp.SCENARIO]))
    assert got == [x for x in ORDERED if x[0] in (tp.SLAVE_CONTACT, tp.SCENARIO)]
    with pytest.raises(ValueError, match='not in bag'):
        list(BagReader(bag_path).messages(['/nope']))


def test_dataclass_and_bytes_writes_are_identical(tmp_path: Path) -> None:
    a = write_bag(tmp_path / 'x' / 'bag', as_bytes=True)
    b = write_bag(tmp_path / 'y' / 'bag', as_bytes=False)
    assert (a / 'bag.mcap').read_bytes() == (b / 'bag.mcap').read_bytes()


def test_read_arrays(bag_path: Path) -> None:
    arrays = read_arrays(bag_path)
    assert set(arrays) == {n for n, s in tp.TOPICS.items() if s.msg_class in (JointState, FluidPressure, Float64, Bool)}
    js = arrays[tp.SLAVE_MASTER_STATE]
    assert isinstance(js, JointStateArrays)
    rows = [(t, m) for n, t, m in ORDERED if n == tp.SLAVE_MASTER_STATE]
    np.testing.assert_array_equal(js.log_time_ns, [t for t, _ in rows])
    np.testing.assert_array_equal(js.stamp_ns, [m.header.stamp.to_ns() for _, m in rows])
    np.testing.assert_array_equal(js.position, [m.position[0] for _, m in rows])
    np.testing.assert_array_equal(js.velocity, [m.velocity[0] for _, m in rows])
    np.testing.assert_array_equal(js.effort, [m.effort[0] for _, m in rows])
    assert js.log_time_ns.dtype == np.int64 and js.position.dtype == np.float64
    assert (js.log_time_ns - js.stamp_ns == 50_000_000).all()

    fp = arrays[tp.SLAVE_PRESSURE_N]
    assert isinstance(fp, ScalarArrays) and fp.stamp_ns is not None
    np.testing.assert_array_equal(fp.value, [m.fluid_pressure for n, _, m in ORDERED if n == tp.SLAVE_PRESSURE_N])
    u = arrays[tp.MASTER_VALVE_CMD]
    assert u.stamp_ns is None
    np.testing.assert_array_equal(u.value, [m.data for n, _, m in ORDERED if n == tp.MASTER_VALVE_CMD])
    c = arrays[tp.SLAVE_CONTACT]
    assert c.value.dtype == np.bool_
    np.testing.assert_array_equal(c.value, [m.data for n, _, m in ORDERED if n == tp.SLAVE_CONTACT])


def test_read_arrays_selection_and_errors(bag_path: Path, tmp_path: Path) -> None:
    assert list(read_arrays(bag_path, [tp.MASTER_STATE])) == [tp.MASTER_STATE]
    with pytest.raises(ValueError, match='read_arrays handles'):
        read_arrays(bag_path, [tp.SCENARIO])
    p = tmp_path / 'multi'
    with BagWriter(p, [tp.MASTER_STATE]) as bag:
        bag.write(tp.MASTER_STATE, 1, JointState(_hdr(1), ['a', 'b'], [1.0, 2.0], [], []))
    with pytest.raises(ValueError, match='joints'):
        read_arrays(p)


def test_read_arrays_empty_topic_and_empty_sequences(tmp_path: Path) -> None:
    p = tmp_path / 'empty'
    with BagWriter(p, [tp.MASTER_STATE, tp.SLAVE_STATE]) as bag:
        bag.write(tp.MASTER_STATE, 5, JointState(_hdr(4), ['master'], [1.0], [], []))
    arrays = read_arrays(p)
    assert len(arrays[tp.SLAVE_STATE].log_time_ns) == 0
    m = arrays[tp.MASTER_STATE]
    assert m.position[0] == 1.0 and math.isnan(m.velocity[0]) and math.isnan(m.effort[0])


# ------------------------------------------------------------ (b) rosbags reader


def test_rosbags_reader(bag_path: Path) -> None:
    with Reader(bag_path) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert list(conns) == list(tp.TOPICS)
        for name, spec in tp.TOPICS.items():
            c = conns[name]
            assert c.msgtype == spec.ros_type
            assert c.ext.offered_qos_profiles == [rosbags_qos(spec.qos)]
            assert c.msgdef.data == TS.generate_msgdef(spec.ros_type, ros_version=2)[0]
        got = []
        for c, t, raw in reader.messages():
            obj = TS.deserialize_cdr(raw, c.msgtype)
            got.append((c.topic, t, bytes(TS.serialize_cdr(obj, c.msgtype))))
            if c.msgtype == JointState.ROS_TYPE:
                assert obj.position.dtype == np.float64
    assert got == [(n, t, cdr.serialize(m)) for n, t, m in ORDERED]


# ------------------------------------------------------------ (c) mcap + mcap_ros2


def _same(ours: Any, theirs: Any) -> bool:
    """Compare our dataclass with an independently decoded message, field by field."""
    for name, kind in ours.FIELDS:
        a, b = getattr(ours, name), getattr(theirs, name)
        if kind.endswith('[]') and '/' in kind:
            if len(a) != len(b) or not all(_same(x, y) for x, y in zip(a, b)):
                return False
        elif '/' in kind:
            if not _same(a, b):
                return False
        elif kind.endswith('[]'):
            if list(a) != list(b):
                return False
        elif kind == 'uint8' and isinstance(b, (bytes, bytearray)):
            if bytes([a]) != b:
                return False
        elif a != b:
            return False
    return True


def test_mcap_ros2_decoder(bag_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with (bag_path / 'run.mcap').open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == 'ros2'
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == len(MESSAGES)
        got = []
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
            assert schema.name == tp.TOPICS[channel.topic].ros_type
            got.append((channel.topic, message.log_time, message.publish_time, decoded))
    assert [(n, t) for n, t, _, _ in got] == [(n, t) for n, t, _ in ORDERED]
    for (_, t, pub, decoded), (_, _, m) in zip(got, ORDERED):
        assert pub == t
        assert _same(m, decoded), (m, decoded)


def test_mcap_ros2_decoder_sees_differences() -> None:
    """The comparator used above is not vacuous."""
    m = JointState(_hdr(1), ['a'], [1.0], [2.0], [3.0])
    other = JointState(_hdr(1), ['a'], [1.0], [2.0], [3.5])
    assert _same(m, m) and not _same(m, other)


# ------------------------------------------------------------ (d) determinism


def test_determinism(tmp_path: Path) -> None:
    a = write_bag(tmp_path / 'first' / 'run')
    time.sleep(0.01)
    b = write_bag(tmp_path / 'second' / 'run')
    for name in ('run.mcap', 'metadata.yaml'):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_bag_name_is_the_only_difference(tmp_path: Path) -> None:
    a = write_bag(tmp_path / 'run_a', MESSAGES[:50])
    b = write_bag(tmp_path / 'run_b', MESSAGES[:50])
    assert (a / 'run_a.mcap').read_bytes().replace(b'run_a', b'run_b') == (b / 'run_b.mcap').read_bytes()
    assert (a / 'metadata.yaml').read_text().replace('run_a', 'run_b') == (b / 'metadata.yaml').read_text()


# ------------------------------------------------------------ writer errors


def test_refuses_existing_directory(tmp_path: Path) -> None:
    p = tmp_path / 'exists'
    p.mkdir()
    (p / 'keep.txt').write_text('x')
    with pytest.raises(FileExistsError) as err:
        BagWriter(p)
    assert err.value.filename == str(p) and str(p) in str(err.value)
    assert [q.name for q in p.iterdir()] == ['keep.txt']


def test_refuses_existing_file_and_race(tmp_path: Path) -> None:
    f = tmp_path / 'file'
    f.write_text('x')
    with pytest.raises(FileExistsError):
        BagWriter(f)
    late = tmp_path / 'late'
    writer = BagWriter(late)
    late.mkdir()
    with pytest.raises(FileExistsError, match='late'):
        writer.open()


def test_write_errors(tmp_path: Path) -> None:
    with BagWriter(tmp_path / 'b', [tp.MASTER_STATE]) as bag:
        with pytest.raises(ValueError, match='not registered'):
            bag.write(tp.SLAVE_STATE, 1, b'\x00\x01\x00\x00')
        with pytest.raises(TypeError):
            bag.write(tp.MASTER_STATE, 1, Float64(1.0))
        with pytest.raises(ValueError, match='>= 0'):
            bag.write(tp.MASTER_STATE, -1, JointState())
        bag.write(tp.MASTER_STATE, np.int64(7), JointState())
        assert [s.name for s in bag.topics] == [tp.MASTER_STATE]
    with pytest.raises(RuntimeError):
        bag.write(tp.MASTER_STATE, 1, JointState())
    assert [(n, t) for n, t, _ in BagReader(tmp_path / 'b').messages()] == [(tp.MASTER_STATE, 7)]


def test_topic_validation(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match='unknown topic'):
        BagWriter(tmp_path / 'x', ['/not/a/topic'])
    with pytest.raises(ValueError, match='twice'):
        BagWriter(tmp_path / 'x', [tp.MASTER_STATE, tp.TOPICS[tp.MASTER_STATE]])
    assert not (tmp_path / 'x').exists()


def test_bag_is_finalized_when_the_block_raises(tmp_path: Path) -> None:
    p = tmp_path / 'crash'
    with pytest.raises(ZeroDivisionError), BagWriter(p, [tp.SLAVE_CONTACT]) as bag:
        bag.write(tp.SLAVE_CONTACT, 10, Bool(True))
        1 / 0  # noqa: B018
    assert list(BagReader(p).messages()) == [(tp.SLAVE_CONTACT, 10, Bool(True))]


def test_custom_data(tmp_path: Path) -> None:
    with BagWriter(tmp_path / 'c', [tp.SCENARIO], custom_data={'scenario': 'step'}):
        pass
    info = yaml.safe_load((tmp_path / 'c' / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['custom_data'] == {'scenario': 'step'}
    assert info['message_count'] == 0


def _write_time_s(bag_dir: Path, n: int, data: bytes, ours: bool) -> float:
    """Seconds to write ``n`` messages through :class:`BagWriter` (``ours``) or straight to ``rosbags``."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from pneu_msgs_py.bag import jazzy_typestore

    if ours:
        with BagWriter(bag_dir, [tp.MASTER_SLAVE_STATE]) as bag:
            write, topic = bag.write, tp.MASTER_SLAVE_STATE
            t = time.perf_counter()
            for k in range(n):
                write(topic, T0 + k * DT, data)
            return time.perf_counter() - t
    writer = Writer(bag_dir, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    try:
        conn = writer.add_connection(tp.MASTER_SLAVE_STATE, 'sensor_msgs/msg/JointState', typestore=jazzy_typestore())
        write = writer.write
        t = time.perf_counter()
        for k in range(n):
            write(conn, T0 + k * DT, data)
        return time.perf_counter() - t
    finally:
        writer.close()


def test_write_cost(tmp_path: Path) -> None:
    """BagWriter.write costs at most 1.5x rosbags' own ``Writer.write`` of the same bytes, measured in the same
    run (the floor; best of 3 alternating trials of 20,000 messages each): the checks it adds are cheap.
    Measured here: 1.09x (4.4 against 4.1 us a message)."""
    n = 20_000
    data = cdr.serialize_joint_state(T0, 'master', 0.1, 0.2, 0.3)
    ours, floor = [], []
    for trial in range(3):
        floor.append(_write_time_s(tmp_path / f'floor{trial}', n, data, ours=False))
        ours.append(_write_time_s(tmp_path / f'ours{trial}', n, data, ours=True))
    ratio = min(ours) / min(floor)
    print(f'BagWriter.write: {min(ours) / n * 1e6:.2f} us/message, rosbags Writer.write {min(floor) / n * 1e6:.2f}: '
          f'{ratio:.2f}x')
    assert ratio < 1.5
    assert BagReader(tmp_path / 'ours0').topics()[tp.MASTER_SLAVE_STATE].count == n


# ------------------------------------------------------------ flushing: a writer killed at any moment


def test_flush_puts_every_message_so_far_in_complete_chunks(tmp_path: Path) -> None:
    """After each flush, a copy of the file (what a SIGKILL would leave) recovers to every message written
    before it; the finished bag is whole and reads the same with rosbags and mcap."""
    import shutil

    from mcap.reader import make_reader

    from pneu_msgs_py.recover import recover

    path = tmp_path / 'live'
    snapshots = []
    with BagWriter(path) as bag:
        assert (path / 'live.mcap').stat().st_size > 0  # the header is in the file at once
        for i, (topic, t, msg) in enumerate(MESSAGES):
            bag.write(topic, t, msg)
            if i % 300 == 299:
                bag.flush()
                bag.flush()  # a second flush with nothing new writes no empty chunk
                snap = tmp_path / f'killed_{i}'
                snap.mkdir()
                shutil.copy(path / 'live.mcap', snap / f'killed_{i}.mcap')
                snapshots.append((snap, i + 1))
    for snap, written in snapshots:
        r = recover(snap)
        assert r.needed and sum(r.messages.values()) == written
        got = [(n, t) for n, t, _ in BagReader(snap).messages()]
        assert sorted(got) == sorted((n, t) for n, t, _ in MESSAGES[:written])
    with Reader(path) as r:
        assert r.message_count == len(MESSAGES)
    with open(path / 'live.mcap', 'rb') as fh:
        reader = make_reader(fh)
        assert sum(1 for _ in reader.iter_messages()) == len(MESSAGES)
        chunks = reader.get_summary().chunk_indexes
        assert len(chunks) == len(MESSAGES) // 300 + 1 and all(c.message_start_time <= c.message_end_time
                                                              for c in chunks)


def test_flush_needs_an_open_bag(tmp_path: Path) -> None:
    bag = BagWriter(tmp_path / 'closed')
    with pytest.raises(RuntimeError, match='not open'):
        bag.flush()
