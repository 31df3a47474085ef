"""The one module that picks the middleware.

Node code calls :func:`create_node` and uses the small :class:`Node`
interface below; it never imports ``rclpy`` or ``cyclonedds`` and never
branches on which one runs.  Messages cross the interface as CDR bytes (the
ROS 2 wire format, :mod:`pneu_msgs_py.cdr`), so both backends carry exactly the
same data.

Choice (``PNEU_MIDDLEWARE``):

* ``auto`` (default): ``rclpy`` when it can be imported (a sourced ROS 2 Jazzy
  environment), else Cyclone DDS;
* ``rclpy``: ROS 2 through ``rclpy`` (whatever RMW the environment selects);
* ``cyclonedds``: Eclipse Cyclone DDS directly (``pip install cyclonedds``),
  with ROS 2 topic and type name mangling, so stock ROS 2 nodes on the same
  domain (``rmw_cyclonedds_cpp``) see and read the topics.

Domain: ``ROS_DOMAIN_ID`` (default 0), as for ROS 2.  Discovery is
localhost-only and unicast by default (:func:`pneu_msgs_py.dds_backend.default_config`);
``CYCLONEDDS_URI`` replaces it, e.g. for a multi-host deployment.
"""
from __future__ import annotations

import importlib.util
import os
from typing import Callable, Protocol

from .topics import TopicSpec

BACKENDS = ('auto', 'rclpy', 'cyclonedds')

RawCallback = Callable[[bytes, int], None]
"""``callback(cdr_bytes, receive_time_ns)``, called from a middleware thread."""


class MiddlewareError(RuntimeError):
    """The middleware cannot be set up (bad domain id, backend missing, ...)."""


class Publisher(Protocol):
    def publish(self, data: bytes) -> None:
        """Send one CDR-serialized message."""

    def matched(self) -> int:
        """Number of matched subscriptions."""


class Subscription(Protocol):
    def matched(self) -> int:
        """Number of matched publications."""


class Node(Protocol):
    """What node code needs from a middleware."""

    name: str

    def publisher(self, topic: TopicSpec) -> Publisher:
        """A publisher for a topic of the contract (its QoS)."""

    def subscribe(self, topic: TopicSpec, callback: RawCallback) -> Subscription:
        """Call ``callback(bytes, receive_time_ns)`` for each message received."""

    def watch_parameters(self, current: dict[str, float | int | str],
                         callback: Callable[[str, str], bool]) -> None:
        """Expose ``current`` as parameters that can be changed while running.

        On ``rclpy`` they are declared ROS 2 parameters (``ros2 param set``);
        ``callback(name, text)`` applies a change and returns whether it was
        accepted.  The DDS backend has no parameter services: nodes offer
        another way there (the channel reads ``SET name value`` on stdin).
        """

    def close(self) -> None:
        """Release every entity."""


def backend_name() -> str:
    """The backend :func:`create_node` will use."""
    choice = os.environ.get('PNEU_MIDDLEWARE', 'auto').strip().lower() or 'auto'
    if choice not in BACKENDS:
        raise MiddlewareError(f'PNEU_MIDDLEWARE={choice!r}: choose one of {", ".join(BACKENDS)}')
    if choice == 'auto':
        return 'rclpy' if importlib.util.find_spec('rclpy') is not None else 'cyclonedds'
    return choice


def domain_id() -> int:
    """``ROS_DOMAIN_ID`` as an integer in [0, 232] (default 0)."""
    text = os.environ.get('ROS_DOMAIN_ID', '0').strip() or '0'
    try:
        value = int(text)
    except ValueError:
        raise MiddlewareError(f'ROS_DOMAIN_ID={text!r} is not an integer') from None
    if not 0 <= value <= 232:
        raise MiddlewareError(f'ROS_DOMAIN_ID={value} outside [0, 232]')
    return value


def create_node(name: str) -> Node:
    """A node named ``name`` on the chosen backend and domain."""
    backend = backend_name()
    if backend == 'rclpy':
        from .rclpy_backend import RclpyNode

        return RclpyNode(name)
    from .dds_backend import DdsNode

    return DdsNode(name, domain_id())
