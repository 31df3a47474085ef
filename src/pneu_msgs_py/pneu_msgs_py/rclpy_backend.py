"""rclpy backend of :mod:`pneu_msgs_py.middleware`, for machines with ROS 2 Jazzy.

Thin on purpose: publishers and subscriptions use the real ROS 2 message
types of ``sensor_msgs``/``std_msgs``/``diagnostic_msgs`` for matching, and
carry the CDR bytes of :mod:`pneu_msgs_py.cdr` directly (``publish(bytes)`` and
``raw=True`` subscriptions), so node code is the same as on the DDS backend.
A background executor thread delivers callbacks.
"""
from __future__ import annotations

import importlib
import threading
import time
from typing import Any

from .middleware import RawCallback
from .topics import QosSpec, TopicSpec

_INIT_LOCK = threading.Lock()


def _ros_class(ros_type: str) -> Any:
    pkg, _, name = ros_type.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def _qos(spec: QosSpec) -> Any:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliability == 'reliable' else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if spec.durability == 'transient_local'
                    else DurabilityPolicy.VOLATILE))


class _Pub:
    def __init__(self, pub: Any) -> None:
        self._pub = pub

    def publish(self, data: bytes) -> None:
        self._pub.publish(data)

    def matched(self) -> int:
        return self._pub.get_subscription_count()


class _Sub:
    def __init__(self, node: Any, topic: str) -> None:
        self._node = node
        self._topic = topic

    def matched(self) -> int:
        return self._node.count_publishers(self._topic)


class RclpyNode:
    """An ``rclpy`` node spun by a background executor."""

    def __init__(self, name: str) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        with _INIT_LOCK:
            if not rclpy.ok():
                rclpy.init()
        self.name = name
        self._node = rclpy.create_node(name)
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._executor.spin, name=f'{name}-executor', daemon=True)
        self._thread.start()

    def publisher(self, topic: TopicSpec) -> _Pub:
        return _Pub(self._node.create_publisher(_ros_class(topic.ros_type), topic.name, _qos(topic.qos)))

    def subscribe(self, topic: TopicSpec, callback: RawCallback) -> _Sub:
        now = time.time_ns
        self._node.create_subscription(_ros_class(topic.ros_type), topic.name,
                                       lambda data: callback(bytes(data), now()), _qos(topic.qos), raw=True)
        return _Sub(self._node, topic.name)

    def watch_parameters(self, current: dict[str, Any], callback: Any) -> None:
        from rcl_interfaces.msg import SetParametersResult

        for name, value in current.items():
            if not self._node.has_parameter(name):
                self._node.declare_parameter(name, value)

        def on_set(params: list[Any]) -> Any:
            ok = all(callback(p.name, str(p.value)) for p in params if p.name in current)
            return SetParametersResult(successful=ok, reason='' if ok else 'value refused')

        self._node.add_on_set_parameters_callback(on_set)

    def close(self) -> None:
        import rclpy

        self._executor.shutdown()
        self._node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
