"""Pure-Python mirrors of the ROS 2 Jazzy message types used by this project.

Every class mirrors one type of ``ros-jazzy-common-interfaces`` with the field
names, field order and field types of the ROS definition, so that
:mod:`pneu_msgs_py.cdr` can serialize it to exactly the bytes a ROS 2 node
would put on the wire (and a rosbag2 recorder would write to disk).

Each class carries two class attributes:

``ROS_TYPE``
    The ROS 2 type name, e.g. ``'sensor_msgs/msg/JointState'``.
``FIELDS``
    The wire layout: a tuple of ``(field_name, field_type)`` pairs in ROS
    order. ``field_type`` is a primitive (``'int32'``, ``'uint32'``,
    ``'uint8'``, ``'bool'``, ``'float64'``, ``'string'``), a sequence of a
    primitive (``'float64[]'``, ``'string[]'``), a nested ROS type name, or a
    sequence of a nested ROS type (``'diagnostic_msgs/msg/KeyValue[]'``).

Only the standard library is used. Time stamps are integer nanoseconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

__all__ = [
    'Bool',
    'DiagnosticArray',
    'DiagnosticStatus',
    'Float64',
    'FluidPressure',
    'Header',
    'JointState',
    'KeyValue',
    'MSG_TYPES',
    'Message',
    'String',
    'Time',
]

_NS_PER_S = 1_000_000_000


@dataclass(slots=True)
class Time:
    """``builtin_interfaces/msg/Time``.

    Attributes
    ----------
    sec : int
        Seconds since the epoch of the clock, int32.
    nanosec : int
        Nanoseconds within the second, uint32, in ``[0, 1e9)``.
    """

    ROS_TYPE: ClassVar[str] = 'builtin_interfaces/msg/Time'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (('sec', 'int32'), ('nanosec', 'uint32'))

    sec: int = 0
    nanosec: int = 0

    @classmethod
    def from_ns(cls, stamp_ns: int) -> Time:
        """Build a stamp from integer nanoseconds.

        Parameters
        ----------
        stamp_ns : int
            Time in ns. Negative values floor towards -inf, as ``rclpy`` does,
            so ``nanosec`` is always in ``[0, 1e9)``.

        Returns
        -------
        Time
            The stamp.
        """
        sec, nanosec = divmod(int(stamp_ns), _NS_PER_S)
        return cls(sec, nanosec)

    def to_ns(self) -> int:
        """Return the stamp as integer nanoseconds.

        Returns
        -------
        int
            ``sec * 1e9 + nanosec``, ns.
        """
        return self.sec * _NS_PER_S + self.nanosec


@dataclass(slots=True)
class Header:
    """``std_msgs/msg/Header``.

    Attributes
    ----------
    stamp : Time
        Time at which the sample was taken, on the sender's clock.
    frame_id : str
        Coordinate frame; empty in this project.
    """

    ROS_TYPE: ClassVar[str] = 'std_msgs/msg/Header'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (
        ('stamp', 'builtin_interfaces/msg/Time'),
        ('frame_id', 'string'),
    )

    stamp: Time = field(default_factory=Time)
    frame_id: str = ''


@dataclass(slots=True)
class JointState:
    """``sensor_msgs/msg/JointState``.

    Attributes
    ----------
    header : Header
        Stamp of the sample.
    name : list of str
        Joint names.
    position : list of float
        Positions, m (prismatic joints).
    velocity : list of float
        Velocities, m/s.
    effort : list of float
        Forces, N.
    """

    ROS_TYPE: ClassVar[str] = 'sensor_msgs/msg/JointState'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (
        ('header', 'std_msgs/msg/Header'),
        ('name', 'string[]'),
        ('position', 'float64[]'),
        ('velocity', 'float64[]'),
        ('effort', 'float64[]'),
    )

    header: Header = field(default_factory=Header)
    name: list[str] = field(default_factory=list)
    position: list[float] = field(default_factory=list)
    velocity: list[float] = field(default_factory=list)
    effort: list[float] = field(default_factory=list)


@dataclass(slots=True)
class FluidPressure:
    """``sensor_msgs/msg/FluidPressure``.

    Attributes
    ----------
    header : Header
        Stamp of the sample.
    fluid_pressure : float
        Absolute pressure, Pa.
    variance : float
        Variance of the measurement, Pa^2; 0 means unknown.
    """

    ROS_TYPE: ClassVar[str] = 'sensor_msgs/msg/FluidPressure'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (
        ('header', 'std_msgs/msg/Header'),
        ('fluid_pressure', 'float64'),
        ('variance', 'float64'),
    )

    header: Header = field(default_factory=Header)
    fluid_pressure: float = 0.0
    variance: float = 0.0


@dataclass(slots=True)
class Float64:
    """``std_msgs/msg/Float64``.

    Attributes
    ----------
    data : float
        The value (in this project: valve voltage, V).
    """

    ROS_TYPE: ClassVar[str] = 'std_msgs/msg/Float64'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (('data', 'float64'),)

    data: float = 0.0


@dataclass(slots=True)
class Bool:
    """``std_msgs/msg/Bool``.

    Attributes
    ----------
    data : bool
        The value.
    """

    ROS_TYPE: ClassVar[str] = 'std_msgs/msg/Bool'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (('data', 'bool'),)

    data: bool = False


@dataclass(slots=True)
class String:
    """``std_msgs/msg/String``.

    Attributes
    ----------
    data : str
        The text (UTF-8 on the wire).
    """

    ROS_TYPE: ClassVar[str] = 'std_msgs/msg/String'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (('data', 'string'),)

    data: str = ''


@dataclass(slots=True)
class KeyValue:
    """``diagnostic_msgs/msg/KeyValue``.

    Attributes
    ----------
    key : str
        What the value is.
    value : str
        The value, as text.
    """

    ROS_TYPE: ClassVar[str] = 'diagnostic_msgs/msg/KeyValue'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (('key', 'string'), ('value', 'string'))

    key: str = ''
    value: str = ''


@dataclass(slots=True)
class DiagnosticStatus:
    """``diagnostic_msgs/msg/DiagnosticStatus``.

    Attributes
    ----------
    level : int
        ``byte`` (uint8): one of :attr:`OK`, :attr:`WARN`, :attr:`ERROR`,
        :attr:`STALE`. An ``int`` here (``rclpy`` uses a 1-byte ``bytes``).
    name : str
        Name of the component.
    message : str
        Human-readable status.
    hardware_id : str
        Hardware identifier.
    values : list of KeyValue
        Additional data.
    """

    ROS_TYPE: ClassVar[str] = 'diagnostic_msgs/msg/DiagnosticStatus'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (
        ('level', 'uint8'),
        ('name', 'string'),
        ('message', 'string'),
        ('hardware_id', 'string'),
        ('values', 'diagnostic_msgs/msg/KeyValue[]'),
    )
    OK: ClassVar[int] = 0
    WARN: ClassVar[int] = 1
    ERROR: ClassVar[int] = 2
    STALE: ClassVar[int] = 3

    level: int = 0
    name: str = ''
    message: str = ''
    hardware_id: str = ''
    values: list[KeyValue] = field(default_factory=list)


@dataclass(slots=True)
class DiagnosticArray:
    """``diagnostic_msgs/msg/DiagnosticArray``.

    Attributes
    ----------
    header : Header
        Stamp of the report.
    status : list of DiagnosticStatus
        One entry per reported component.
    """

    ROS_TYPE: ClassVar[str] = 'diagnostic_msgs/msg/DiagnosticArray'
    FIELDS: ClassVar[tuple[tuple[str, str], ...]] = (
        ('header', 'std_msgs/msg/Header'),
        ('status', 'diagnostic_msgs/msg/DiagnosticStatus[]'),
    )

    header: Header = field(default_factory=Header)
    status: list[DiagnosticStatus] = field(default_factory=list)


Message = (Time | Header | JointState | FluidPressure | Float64 | Bool | String | KeyValue | DiagnosticStatus
           | DiagnosticArray)
"""Any of the message classes of this module."""

MSG_TYPES: dict[str, type[Message]] = {
    cls.ROS_TYPE: cls
    for cls in (
        Time,
        Header,
        JointState,
        FluidPressure,
        Float64,
        Bool,
        String,
        KeyValue,
        DiagnosticStatus,
        DiagnosticArray,
    )
}
"""Registry: ROS 2 type name -> message class."""
