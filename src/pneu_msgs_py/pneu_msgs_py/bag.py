"""rosbag2 recording and reading.

:class:`BagWriter` writes a rosbag2 directory (``metadata.yaml`` + one
``.mcap`` file, metadata version 9 as ROS 2 Jazzy writes) with
:class:`rosbags.rosbag2.Writer`. Schemas, type hashes and message definitions
come from ``rosbags``' ROS 2 Jazzy typestore, so ``ros2 bag info``,
``rosbags``, ``mcap`` + ``mcap-ros2-support`` and Foxglove read the bags
without this project's code. Offered QoS profiles are those of the topic
contract (:mod:`pneu_msgs_py.topics`).

Determinism: the same sequence of ``write`` calls produces byte-identical
``.mcap`` and ``metadata.yaml`` files. ``rosbags`` 0.11.9 embeds no wall-clock
time, random value, host name or path other than the bag's own directory name
(checked by reading ``rosbags/rosbag2/writer.py`` and ``storage_mcap.py`` and
by the tests): the MCAP header names the library (``rosbags-<version>``), the
message publish time equals the log time, chunk CRCs are written as 0 and
``metadata.yaml`` only holds counts, times taken from the messages and the
file name. Nothing had to be neutralized; the tests guard this.

:class:`BagReader` and :func:`read_arrays` read any rosbag2 directory
(MCAP or SQLite 3) whose topics use the types of :mod:`pneu_msgs_py.msg`,
decoding with :func:`pneu_msgs_py.cdr.deserialize`.
"""

from __future__ import annotations

import errno
import functools
import os
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Literal, NamedTuple, cast

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer, WriterError

from .cdr import deserialize, serialize
from .msg import MSG_TYPES, Bool, Float64, FluidPressure, JointState, Message
from .topics import TOPICS, QosSpec, TopicSpec, get_topic

if TYPE_CHECKING:
    from rosbags.interfaces import Connection
    from rosbags.typesys.store import Typestore

__all__ = [
    'BagReader',
    'BagTopic',
    'BagWriter',
    'JointStateArrays',
    'ScalarArrays',
    'read_arrays',
    'rosbags_qos',
]

BAG_VERSION: Literal[9] = 9
"""rosbag2 metadata version written (the one ROS 2 Jazzy writes)."""

# rmw's "infinite" duration as rosbag2 (Jazzy) writes it into metadata.yaml.
_INFINITE = QosTime(9223372036, 854775807)


@functools.cache
def jazzy_typestore() -> Typestore:
    """Return ``rosbags``' ROS 2 Jazzy typestore (built once).

    Returns
    -------
    Typestore
        ``get_typestore(Stores.ROS2_JAZZY)``.
    """
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def rosbags_qos(qos: QosSpec) -> Qos:
    """Convert a contract QoS to the ``rosbags`` profile stored in the bag.

    Parameters
    ----------
    qos : QosSpec
        Contract QoS.

    Returns
    -------
    rosbags.interfaces.Qos
        Same policies; deadline, lifespan and liveliness lease infinite,
        liveliness automatic (the ROS 2 defaults).
    """
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=qos.depth,
        reliability=QosReliability.RELIABLE if qos.reliability == 'reliable' else QosReliability.BEST_EFFORT,
        durability=QosDurability.VOLATILE if qos.durability == 'volatile' else QosDurability.TRANSIENT_LOCAL,
        deadline=_INFINITE,
        lifespan=_INFINITE,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_INFINITE,
        avoid_ros_namespace_conventions=False,
    )


def _rosbags_version() -> str:
    from importlib.metadata import version

    return version('rosbags')


def _exists_error(path: Path) -> FileExistsError:
    return FileExistsError(errno.EEXIST, f'{os.strerror(errno.EEXIST)}, not overwriting bag', str(path))


class BagWriter:
    """Write a rosbag2 directory (MCAP storage) for topics of the contract.

    Use as a context manager; the bag is opened on enter and finalized
    (MCAP summary and ``metadata.yaml`` written) on exit, also when the block
    raises, so that what was recorded up to a failure stays readable.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory to create; must not exist. Parents are created.
    topics : iterable of str or TopicSpec, optional
        Topics to register, in this order (connection ids follow it).
        Default: every topic of :data:`pneu_msgs_py.topics.TOPICS`.
    custom_data : mapping of str to str, optional
        Stored as ``custom_data`` in ``metadata.yaml``.

    Raises
    ------
    FileExistsError
        `path` exists (its ``filename`` is the path).
    ValueError
        Unknown or duplicate topic.

    Examples
    --------
    >>> with BagWriter(tmp / 'run1', [MASTER_STATE]) as bag:  # doctest: +SKIP
    ...     bag.write(MASTER_STATE, t_ns, serialize_joint_state(t_ns, 'master', y, v, f))
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        topics: Iterable[str | TopicSpec] | None = None,
        *,
        custom_data: Mapping[str, str] | None = None,
    ) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise _exists_error(self.path)
        specs = [get_topic(t) for t in (TOPICS.values() if topics is None else topics)]
        names = [s.name for s in specs]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f'topics registered twice: {dupes}')
        self._specs: tuple[TopicSpec, ...] = tuple(specs)
        self._custom_data = dict(custom_data or {})
        self._writer: Writer | None = None
        # topic -> (rosbags connection, message class)
        self._conns: dict[str, tuple[Connection, type[Message]]] = {}

    @property
    def topics(self) -> tuple[TopicSpec, ...]:
        """Registered topics, in connection order."""
        return self._specs

    def open(self) -> None:
        """Create the bag directory and register the connections.

        Raises
        ------
        FileExistsError
            `path` was created by someone else since construction.
        RuntimeError
            Already open.
        """
        if self._writer is not None:
            raise RuntimeError(f'bag {self.path} is already open')
        # No determinism fix-ups are needed here: rosbags' Writer/McapWriter
        # write no wall-clock time or random value (see the module docstring);
        # test_determinism guards it against a rosbags upgrade.
        try:
            writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
            for key, value in self._custom_data.items():
                writer.set_custom_data(key, value)
            writer.open()
        except WriterError:
            # The only WriterError Writer() and open() raise: the path exists.
            raise _exists_error(self.path) from None
        ts = jazzy_typestore()
        try:
            for spec in self._specs:
                conn = writer.add_connection(
                    spec.name,
                    spec.ros_type,
                    typestore=ts,
                    offered_qos_profiles=[rosbags_qos(spec.qos)],
                )
                self._conns[spec.name] = (conn, spec.msg_class)
        except BaseException:
            writer.abort()
            raise
        storage: Any = writer.storage  # rosbags' McapWriter: what flush() uses is not in its declared type
        if not (callable(getattr(storage, 'close_chunk', None)) and hasattr(storage, 'chunk')
                and hasattr(storage, 'bio')):  # what flush() relies on
            writer.abort()
            raise RuntimeError(f'rosbags {_rosbags_version()}: its MCAP writer has no close_chunk/chunk/bio; '
                               'BagWriter.flush needs them (tested with rosbags 0.11.9)')
        storage.bio.flush()  # the MCAP header reaches the file at once
        self._writer = writer

    def write(self, topic: str, log_time_ns: int, data: bytes | bytearray | memoryview | Message) -> None:
        """Append one message.

        Parameters
        ----------
        topic : str
            A registered topic name.
        log_time_ns : int
            Record (receive) time, ns, >= 0.
        data : bytes-like or Message
            CDR bytes (as produced by :mod:`pneu_msgs_py.cdr`, not checked) or a
            message dataclass of the topic's type (serialized here).

        Raises
        ------
        ValueError
            Topic not registered, or negative time.
        TypeError
            Dataclass of the wrong type.
        RuntimeError
            Bag not open.
        """
        try:
            conn, cls = self._conns[topic]
        except KeyError:
            raise ValueError(
                f'topic {topic!r} is not registered in bag {self.path}; registered: {list(self._conns)}'
            ) from None
        if not isinstance(data, (bytes, bytearray, memoryview)):
            if type(data) is not cls:
                raise TypeError(f'{topic} carries {cls.ROS_TYPE}, got {type(data).__name__}')
            data = serialize(data)
        t = int(log_time_ns)
        if t < 0:
            raise ValueError(f'log_time_ns must be >= 0, got {t}')
        writer = self._writer
        if writer is None:
            raise RuntimeError(f'bag {self.path} is not open')
        writer.write(conn, t, cast(bytes, data))  # bytes, bytearray or memoryview: written as they are

    def flush(self) -> None:
        """Close the MCAP chunk being filled, if it holds a message, and hand the file's bytes to the OS.

        ``rosbags`` keeps a chunk in memory until it reaches 1 MiB, and the
        schemas and channels travel in the first chunk; a process killed
        before a chunk closes loses all of it.  After :meth:`flush`, every
        message written so far is in the file, in complete chunks, whatever
        happens to the process next (a SIGKILL, a crash): the file opens with
        :func:`pneu_msgs_py.recover.recover`.  The bytes are in the operating
        system's cache, not necessarily on the disk (no ``fsync``: a power cut
        can still lose what the disk had not written).  The recorder calls this
        every :data:`pneu_msgs_py.parameters.FLUSH_EVERY_S`.

        Raises
        ------
        RuntimeError
            Bag not open.
        """
        writer = self._writer
        if writer is None:
            raise RuntimeError(f'bag {self.path} is not open')
        storage: Any = writer.storage
        # rosbags' McapWriter: `chunk` is the pending chunk (its `msgs`: message offsets per channel),
        # `close_chunk()` writes it out with its message indexes, `bio` is the buffered file.
        if storage.chunk.msgs:
            storage.close_chunk()
        storage.bio.flush()

    def close(self) -> None:
        """Finalize the bag (MCAP summary, ``metadata.yaml``). Idempotent."""
        writer, self._writer = self._writer, None
        if writer is not None:
            try:
                writer.close()
            except BaseException:
                writer.abort()
                raise

    def __enter__(self) -> BagWriter:
        """Open the bag."""
        self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close the bag, also on error."""
        self.close()


class BagTopic(NamedTuple):
    """A topic of a bag: its ROS 2 type name and its number of messages."""

    ros_type: str
    count: int  # type: ignore[assignment]  # the field's name (users read .count) shadows tuple.count


class BagReader:
    """Read a rosbag2 directory with ``rosbags``, decoding with :mod:`pneu_msgs_py.cdr`.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory (with ``metadata.yaml``).

    Raises
    ------
    FileNotFoundError
        `path` does not exist.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), str(self.path))

    def topics(self) -> dict[str, BagTopic]:
        """Topics in the bag.

        Returns
        -------
        dict
            Topic name -> :class:`BagTopic` ``(ros_type, count)``, in the
            order the topics were registered.
        """
        out: dict[str, BagTopic] = {}
        with Reader(self.path) as reader:
            for conn in reader.connections:
                prev = out.get(conn.topic)
                count = conn.msgcount + (prev.count if prev else 0)
                out[conn.topic] = BagTopic(conn.msgtype, count)
        return out

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, int, Any]]:
        """Iterate over messages in log-time order.

        Parameters
        ----------
        topics : iterable of str, optional
            Topics to read. Default: every topic whose type is in
            :data:`pneu_msgs_py.msg.MSG_TYPES` (others, e.g. ``/rosout`` of a
            ``ros2 bag record`` bag, are skipped).

        Yields
        ------
        tuple
            ``(topic, log_time_ns, message)``; the message is the
            :data:`~pneu_msgs_py.msg.MSG_TYPES` class of the topic's type (typed
            ``Any``: which class it is depends on the topic, known only at run time).

        Raises
        ------
        ValueError
            A requested topic is not in the bag or has a type unknown here, or
            a message cannot be decoded.
        """
        with Reader(self.path) as reader:
            conns = self._select(reader, topics)
            if not conns:  # rosbags reads every connection when given none
                return
            for conn, log_time, raw in reader.messages(connections=conns):
                try:
                    msg = deserialize(raw, conn.msgtype)
                except ValueError as exc:
                    raise ValueError(f'{self.path}: {conn.topic} at log time {log_time} ns: {exc}') from None
                yield conn.topic, log_time, msg

    def raw_messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
        """Like :meth:`messages`, yielding the CDR bytes undecoded: ``(topic, log_time_ns, data)``."""
        with Reader(self.path) as reader:
            conns = self._select(reader, topics)
            if not conns:
                return
            for conn, log_time, raw in reader.messages(connections=conns):
                yield conn.topic, log_time, bytes(raw)

    def _select(self, reader: Reader, topics: Iterable[str] | None) -> list[Any]:
        if topics is None:
            return [c for c in reader.connections if c.msgtype in MSG_TYPES]
        wanted = list(topics)
        present = {c.topic: c for c in reader.connections}
        missing = [t for t in wanted if t not in present]
        if missing:
            raise ValueError(f'{self.path}: topics not in bag: {missing}; bag has {sorted(present)}')
        conns = [c for c in reader.connections if c.topic in wanted]
        unknown = sorted({f'{c.topic} ({c.msgtype})' for c in conns if c.msgtype not in MSG_TYPES})
        if unknown:
            raise ValueError(f'{self.path}: no decoder for {unknown}')
        return conns


class JointStateArrays(NamedTuple):
    """A single-joint ``JointState`` topic as arrays, one row per message.

    Attributes
    ----------
    log_time_ns, stamp_ns : numpy.ndarray of int64
        Record time and ``header.stamp``, ns.
    position, velocity, effort : numpy.ndarray of float64
        First joint, in m, m/s and N; NaN where the sequence was empty.
    """

    log_time_ns: np.ndarray
    stamp_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class ScalarArrays(NamedTuple):
    """A ``FluidPressure``, ``Float64`` or ``Bool`` topic as arrays.

    Attributes
    ----------
    log_time_ns : numpy.ndarray of int64
        Record time, ns.
    stamp_ns : numpy.ndarray of int64 or None
        ``header.stamp``, ns, for FluidPressure; None for headerless types.
    value : numpy.ndarray
        float64 ``fluid_pressure`` (Pa) or ``data``; bool for ``Bool``.
    """

    log_time_ns: np.ndarray
    stamp_ns: np.ndarray | None
    value: np.ndarray


_ARRAY_TYPES = (JointState.ROS_TYPE, FluidPressure.ROS_TYPE, Float64.ROS_TYPE, Bool.ROS_TYPE)


def read_arrays(
    path: str | os.PathLike[str], topics: Iterable[str] | None = None
) -> dict[str, Any]:
    """Read the numeric topics of a bag as numpy arrays.

    Each value is a :class:`JointStateArrays` or a :class:`ScalarArrays` by the topic's type (typed ``Any``:
    which one depends on the topic, known only at run time).

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory.
    topics : iterable of str, optional
        Topics to read; default every JointState, FluidPressure, Float64 and
        Bool topic of the bag.

    Returns
    -------
    dict
        Topic -> :class:`JointStateArrays` (JointState) or
        :class:`ScalarArrays` (the others), rows in log-time order.

    Raises
    ------
    ValueError
        A requested topic has another type, or a JointState message has more
        than one joint (use :meth:`BagReader.messages` for those).
    """
    reader = BagReader(path)
    info = reader.topics()
    if topics is None:
        wanted = [t for t, ti in info.items() if ti.ros_type in _ARRAY_TYPES]
    else:
        wanted = list(topics)
        bad = [f'{t} ({info[t].ros_type})' for t in wanted if t in info and info[t].ros_type not in _ARRAY_TYPES]
        if bad:
            raise ValueError(f'read_arrays handles {_ARRAY_TYPES}, not {bad}')
    rows: dict[str, list[tuple[Any, ...]]] = {t: [] for t in wanted}
    nan = float('nan')
    if wanted:
        for topic, log_time, msg in reader.messages(wanted):
            if isinstance(msg, JointState):
                if len(msg.name) > 1 or max(len(msg.position), len(msg.velocity), len(msg.effort)) > 1:
                    raise ValueError(f'{topic} at {log_time} ns has {len(msg.name)} joints; expected one')
                rows[topic].append(
                    (
                        log_time,
                        msg.header.stamp.to_ns(),
                        msg.position[0] if msg.position else nan,
                        msg.velocity[0] if msg.velocity else nan,
                        msg.effort[0] if msg.effort else nan,
                    )
                )
            elif isinstance(msg, FluidPressure):
                rows[topic].append((log_time, msg.header.stamp.to_ns(), msg.fluid_pressure))
            else:
                rows[topic].append((log_time, msg.data))
    out: dict[str, JointStateArrays | ScalarArrays] = {}
    for topic in wanted:
        ros_type = info[topic].ros_type
        r = rows[topic]
        log_t = np.array([x[0] for x in r], dtype=np.int64)
        if ros_type == JointState.ROS_TYPE:
            out[topic] = JointStateArrays(
                log_t,
                np.array([x[1] for x in r], dtype=np.int64),
                np.array([x[2] for x in r], dtype=np.float64),
                np.array([x[3] for x in r], dtype=np.float64),
                np.array([x[4] for x in r], dtype=np.float64),
            )
        elif ros_type == FluidPressure.ROS_TYPE:
            out[topic] = ScalarArrays(
                log_t,
                np.array([x[1] for x in r], dtype=np.int64),
                np.array([x[2] for x in r], dtype=np.float64),
            )
        else:
            dtype = np.bool_ if ros_type == Bool.ROS_TYPE else np.float64
            out[topic] = ScalarArrays(log_t, None, np.array([x[1] for x in r], dtype=dtype))
    return out
