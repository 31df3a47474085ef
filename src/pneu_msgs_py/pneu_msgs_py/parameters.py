"""Node parameters as declared: each parameter's name, type, default, description and range.

What the nodes declare through rclpy (:mod:`pneu_msgs_py.middleware`), what ``--help`` and ``ros2 param
describe`` show, and what ``params/teleop.yaml`` lists: the nodes' half of the contract, as the topics are the
other half (:mod:`pneu_msgs_py.topics`).  The scenario's parameters of the side and channel nodes are
declared with :mod:`pneu_sim.config.scenario`'s table; the run's own (start, priority) here.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ParamSpec:
    """A node parameter: declared through rclpy with a descriptor.

    Attributes
    ----------
    name : str
        Parameter name.
    default : bool, int, float or str
        Default value; its type is the parameter's type (ROS 2 refuses a value
        of another type, e.g. ``-p delay_s:=0`` for a double: write ``0.0``).
    description : str
        What it is, with its unit.
    read_only : bool
        True (default) where a change cannot apply while running.
    low, high : float or None
        Range of a numeric parameter (``FloatingPointRange``/``IntegerRange``
        of the descriptor), inclusive.
    choices : tuple of str
        Allowed values of a string parameter (in the descriptor's
        ``additional_constraints``; checked by the node).
    """

    name: str
    default: bool | int | float | str
    description: str
    read_only: bool = True
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.default, (bool, int, float, str)):
            raise TypeError(f"parameter {self.name}: default must be bool, int, float or str")
        if (self.low is not None or self.high is not None) and (
                isinstance(self.default, (bool, str))):
            raise TypeError(f"parameter {self.name}: a range needs a numeric parameter")

START_MODES = ('auto', 'stdin', 'lifecycle')
"""How a node's run starts (its ``start`` parameter): :class:`pneu_msgs_py.node_runtime.StartGate`."""

START_PARAMETER = ParamSpec(
    "start", "auto", "auto: when the peers are matched (after 30 s anyway); stdin: READY / START <t0_ns> "
    "(the orchestrator); lifecycle: when a lifecycle client activates it, at start_at_ns", choices=START_MODES)
START_AT_PARAMETER = ParamSpec(
    "start_at_ns", 0, "start:=lifecycle: the run starts at this wall-clock time, ns (0: at activation; -1: at the "
    "time set next: a coordinator arms every node, then gives them one start)", read_only=False, low=-1)
"""The start parameters of the channel and the side nodes (the recorder has its own ``start``)."""

FLUSH_EVERY_S = 0.25
"""Default of the recorder's ``flush_every_s``: it closes its MCAP chunk and hands the bytes to the OS this often,
s (:meth:`pneu_msgs_py.bag.BagWriter.flush`); a recorder killed at any moment loses at most about this much plus
its poll period of messages."""

RECORDER_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec("output", "", "bag directory to create (required)"),
    ParamSpec("scenario_file", "", "YAML file published once on /scenario (transient local)"),
    ParamSpec("start", "auto", "auto: record at once; stdin: READY when every stream is matched, STOP to end; "
              "lifecycle: record at once, activate is refused until every stream is matched, shutdown ends it",
              choices=START_MODES),
    ParamSpec("rt_priority", 0, "SCHED_FIFO priority of the middleware threads, which stamp arrivals (the loop "
              "that writes the bag stays on the normal scheduler; 0: normal scheduler)", low=0, high=98),
    ParamSpec("flush_every_s", FLUSH_EVERY_S, "close the MCAP chunk and hand the bytes to the OS this often, s: "
              "a recorder killed at any moment loses at most about this much (0: only when a chunk reaches "
              "1 MiB, about 2 s of a run)", low=0.0, high=60.0),
)
