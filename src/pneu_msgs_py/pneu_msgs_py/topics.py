"""The topic contract: one source of truth for names, types and QoS.

Every node, the channel, the recorder and the analysis tools take topic
names, message classes and QoS from :data:`TOPICS`; nothing else spells a
topic name.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal, NamedTuple

from .msg import Bool, DiagnosticArray, Float64, FluidPressure, JointState, Message, String

__all__ = [
    'CHANNEL_STATUS',
    'DIAGNOSTICS',
    'DIAGNOSTICS_TOPIC',
    'GRAPH_READERS',
    'MASTER_PRESSURE_N',
    'MASTER_PRESSURE_P',
    'MASTER_SLAVE_STATE',
    'MASTER_STATE',
    'MASTER_STATUS',
    'MASTER_VALVE_CMD',
    'PREFLIGHT_PING',
    'PREFLIGHT_PING_TOPIC',
    'PREFLIGHT_PONG',
    'PREFLIGHT_PONG_TOPIC',
    'QOS_EVENTS',
    'QOS_LATCHED',
    'QOS_STREAM',
    'QosSpec',
    'RECORDER_STATUS',
    'SCENARIO',
    'SIDE_TOPICS',
    'SLAVE_CONTACT',
    'SLAVE_ENABLE',
    'SLAVE_ENABLE_SERVICE',
    'SLAVE_MASTER_STATE',
    'SLAVE_PRESSURE_N',
    'SLAVE_PRESSURE_P',
    'SLAVE_STATE',
    'SLAVE_STATUS',
    'SLAVE_VALVE_CMD',
    'SideTopics',
    'TOPICS',
    'TopicSpec',
    'get_topic',
    'validate_topic_name',
]

Reliability = Literal['reliable', 'best_effort']
Durability = Literal['volatile', 'transient_local']
History = Literal['keep_last']


@dataclass(frozen=True, slots=True)
class QosSpec:
    """QoS of a topic, in ROS 2 terms (deadline, lifespan, liveliness: defaults).

    Attributes
    ----------
    reliability : {'reliable', 'best_effort'}
        Delivery guarantee.
    durability : {'volatile', 'transient_local'}
        Whether late joiners receive the last `depth` samples.
    history : {'keep_last'}
        History kind.
    depth : int
        History depth, samples (>= 1).
    """

    reliability: Reliability = 'reliable'
    durability: Durability = 'volatile'
    history: History = 'keep_last'
    depth: int = 10

    def __post_init__(self) -> None:
        """Validate the fields.

        Raises
        ------
        ValueError
            Unknown policy value or depth < 1.
        """
        if self.reliability not in ('reliable', 'best_effort'):
            raise ValueError(f'reliability must be reliable|best_effort, not {self.reliability!r}')
        if self.durability not in ('volatile', 'transient_local'):
            raise ValueError(f'durability must be volatile|transient_local, not {self.durability!r}')
        if self.history != 'keep_last':
            raise ValueError(f'history must be keep_last, not {self.history!r}')
        if isinstance(self.depth, bool) or not isinstance(self.depth, int) or self.depth < 1:
            raise ValueError(f'depth must be an int >= 1, not {self.depth!r}')


QOS_STREAM = QosSpec('best_effort', 'volatile', 'keep_last', 10)
"""The 500 Hz streams (state, pressures, valve inputs, contact): best effort.

A sample is never retransmitted: 2 ms later the next one replaces it, so a
lost sample costs one period, not a stall behind a retransmission.  No reader
can hold a writer up (no acknowledgements, no history kept for it), and on
two slow cores best effort halves the graph's CPU and latency against reliable
(BENCHMARKS.md).  A subscriber must ask for best effort (or the sensor-data
profile); a reliable one does not match.  The recorder counts what it lost
from the writers' sequence numbers."""
QOS_EVENTS = QosSpec('reliable', 'volatile', 'keep_last', 10)
"""Status (10 Hz, mode changes) and operator requests (``/slave/enable``): reliable."""
QOS_LATCHED = QosSpec('reliable', 'transient_local', 'keep_last', 1)
"""Published once, delivered to late joiners (``/scenario``)."""


@dataclass(frozen=True, slots=True)
class TopicSpec:
    """One topic of the contract.

    Attributes
    ----------
    name : str
        Absolute ROS 2 topic name, e.g. ``'/master/state'``.
    msg_class : type
        Message class from :mod:`pneu_msgs_py.msg`.
    qos : QosSpec
        QoS that publishers offer and subscribers request.
    description : str
        Content and units.
    """

    name: str
    msg_class: type[Message]
    qos: QosSpec
    description: str

    @property
    def ros_type(self) -> str:
        """ROS 2 type name, e.g. ``'sensor_msgs/msg/JointState'``."""
        return self.msg_class.ROS_TYPE



MASTER_STATE = '/master/state'
SLAVE_STATE = '/slave/state'
SLAVE_MASTER_STATE = '/slave/master_state'
MASTER_SLAVE_STATE = '/master/slave_state'
MASTER_PRESSURE_P = '/master/pressure_p'
MASTER_PRESSURE_N = '/master/pressure_n'
SLAVE_PRESSURE_P = '/slave/pressure_p'
SLAVE_PRESSURE_N = '/slave/pressure_n'
MASTER_VALVE_CMD = '/master/valve_cmd'
SLAVE_VALVE_CMD = '/slave/valve_cmd'
SLAVE_CONTACT = '/slave/contact'
SLAVE_ENABLE = '/slave/enable'
MASTER_STATUS = '/master/status'
SLAVE_STATUS = '/slave/status'
CHANNEL_STATUS = '/channel/status'
RECORDER_STATUS = '/recorder/status'
SCENARIO = '/scenario'


class SideTopics(NamedTuple):
    """One side's topics: its state, pressures, valve command and status, and the other side's state as it
    receives it (after the channel)."""

    state: str
    pressure_p: str
    pressure_n: str
    valve_cmd: str
    status: str
    remote: str


SIDE_TOPICS = {
    'master': SideTopics(MASTER_STATE, MASTER_PRESSURE_P, MASTER_PRESSURE_N, MASTER_VALVE_CMD, MASTER_STATUS,
                         MASTER_SLAVE_STATE),
    'slave': SideTopics(SLAVE_STATE, SLAVE_PRESSURE_P, SLAVE_PRESSURE_N, SLAVE_VALVE_CMD, SLAVE_STATUS,
                        SLAVE_MASTER_STATE),
}
"""Each role's :class:`SideTopics`."""


def _specs() -> dict[str, TopicSpec]:
    s, e = QOS_STREAM, QOS_EVENTS
    rows: list[tuple[str, type[Message], QosSpec, str]] = [
        (
            MASTER_STATE,
            JointState,
            s,
            'name ["master"], position [y_m] m, velocity [dy_m/dt] m/s, effort [f_h] N '
            '(force of the hand on the master, + along +y)',
        ),
        (
            SLAVE_STATE,
            JointState,
            s,
            'name ["slave"], position [y_s] m, velocity m/s, effort [f_e] N '
            '(force of the slave on the environment, + along +y)',
        ),
        (SLAVE_MASTER_STATE, JointState, s, '/master/state as the slave receives it, after the channel'),
        (MASTER_SLAVE_STATE, JointState, s, '/slave/state as the master receives it, after the channel'),
        (MASTER_PRESSURE_P, FluidPressure, s, 'master chamber P pressure, Pa absolute'),
        (MASTER_PRESSURE_N, FluidPressure, s, 'master chamber N pressure, Pa absolute'),
        (SLAVE_PRESSURE_P, FluidPressure, s, 'slave chamber P pressure, Pa absolute'),
        (SLAVE_PRESSURE_N, FluidPressure, s, 'slave chamber N pressure, Pa absolute'),
        (MASTER_VALVE_CMD, Float64, s, 'master servovalve input voltage u applied (after saturation), V'),
        (SLAVE_VALVE_CMD, Float64, s, 'slave servovalve input voltage u applied (after saturation), V'),
        (SLAVE_CONTACT, Bool, s, 'slave in contact with the environment'),
        (SLAVE_ENABLE, String, e, "request to leave safe hold: data = the run's session id"),
        (MASTER_STATUS, DiagnosticArray, e, 'master mode, loop timing, counts, rejected samples'),
        (SLAVE_STATUS, DiagnosticArray, e, 'slave mode, loop timing, counts, rejected samples'),
        (CHANNEL_STATUS, DiagnosticArray, e, 'channel delay, counts, drops'),
        (RECORDER_STATUS, DiagnosticArray, e, 'recorder: messages recorded and lost per topic (1 Hz, and at the end)'),
        (SCENARIO, String, QOS_LATCHED, 'the scenario and all parameters as YAML, published once'),
    ]
    return {name: TopicSpec(name, cls, qos, desc) for name, cls, qos, desc in rows}


TOPICS: Mapping[str, TopicSpec] = _specs()
"""Topic name -> :class:`TopicSpec`, in contract order."""

SLAVE_ENABLE_SERVICE = '/slave/enable'
"""The slave's re-enable service (``rcl_interfaces/srv/SetParameters``, argument ``session``): accepted or
refused, with the reason.  (The topic of the same name carries the request without an answer.)"""

DIAGNOSTICS = '/diagnostics'
DIAGNOSTICS_TOPIC = TopicSpec(DIAGNOSTICS, DiagnosticArray, QOS_EVENTS,
                              "every node's status as on its own status topic, at 1 Hz and on a change of level "
                              "(ROS 2's aggregate; not recorded: the status topics carry the same statuses)")
"""ROS 2's ``/diagnostics``: outside :data:`TOPICS` (the recorded contract), since it repeats the status topics."""

PREFLIGHT_PING = '/preflight/ping'
PREFLIGHT_PONG = '/preflight/pong'
PREFLIGHT_PING_TOPIC = TopicSpec(PREFLIGHT_PING, JointState, QOS_STREAM,
                                 'pre-flight probe: header.stamp the send time, frame_id the probe\'s session, '
                                 'name ["ping"], position [number]')
PREFLIGHT_PONG_TOPIC = TopicSpec(PREFLIGHT_PONG, JointState, QOS_STREAM,
                                 'pre-flight answer: header.stamp the probe\'s reception, frame_id its session, name '
                                 '["pong"], position [number], velocity [reception to answer, s], effort [probes of '
                                 'the session received]')
"""``python -m pneu_sim.preflight``'s probes and answers, with the streams' QoS (not part of a run)."""

GRAPH_READERS: Mapping[str, int] = {
    name: 1 + (name in (MASTER_STATE, SLAVE_STATE, SLAVE_MASTER_STATE, MASTER_SLAVE_STATE))
    for name in TOPICS
}
"""Subscriptions each topic has in the orchestrated graph: the recorder's, plus the channel's (on the two
states) or a side's (on the relayed states).  An orchestrated node reports ready only when each of its
publishers has matched that many readers: a best-effort writer sends only to the readers it has matched, so
a reader matched late would miss the run's first samples."""

# ROS 2 topic name rules (rcl_validate_topic_name, fully qualified form):
# absolute, tokens of [A-Za-z0-9_] not starting with a digit, no '//' and no
# trailing '/'.
_TOPIC_RE = re.compile(r'^(/[A-Za-z_][A-Za-z0-9_]*)+$')


def validate_topic_name(name: str) -> str:
    """Check that `name` is a fully qualified ROS 2 topic name.

    Parameters
    ----------
    name : str
        Candidate name.

    Returns
    -------
    str
        `name`, unchanged.

    Raises
    ------
    ValueError
        Not absolute, empty token, trailing slash, or invalid character.
    """
    if not isinstance(name, str) or not _TOPIC_RE.match(name) or '__' in name:
        raise ValueError(f'not a fully qualified ROS 2 topic name: {name!r}')
    return name


def get_topic(name: str | TopicSpec) -> TopicSpec:
    """Look a topic up in the contract.

    Parameters
    ----------
    name : str or TopicSpec
        Topic name (or a spec, returned after checking it is the contract's).

    Returns
    -------
    TopicSpec
        The contract entry.

    Raises
    ------
    ValueError
        The topic is not part of the contract.
    """
    key = name.name if isinstance(name, TopicSpec) else name
    spec = TOPICS.get(key) if isinstance(key, str) else None
    if spec is None:
        raise ValueError(f'unknown topic {name!r}; the contract has: {", ".join(TOPICS)}')
    if isinstance(name, TopicSpec) and name != spec:
        raise ValueError(f'{name!r} differs from the contract entry {spec!r}')
    return spec
