"""The parts of rclpy's private API the middleware relies on: one seam, one function each.

:mod:`pneu_msgs_py.middleware` runs every node in one thread, with no executor, and moves messages as CDR
bytes (how it holds 500 Hz on two slow cores: its module docstring, BENCHMARKS.md).  rclpy has no public API
for six of the things that needs, so they reach below it, and only here:

* :func:`raw_publisher`: the publisher's handle's ``publish_raw`` (publish CDR bytes, no message object);
* :func:`raw_taker`: the subscription's handle's ``take_message`` with ``raw=True`` (the bytes and the
  message info: reception time, publication sequence number);
* :func:`parameter_overrides`: the node's ``_parameter_overrides`` (what ``--ros-args -p`` and
  ``--params-file`` gave, before declaration: unknown parameters are refused, a bad value is named);
* :func:`wait_set` and :func:`wait`: an rcl wait set on subscriptions and one guard condition
  (``rclpy.impl``'s ``WaitSet``), so that the channel blocks until a sample arrives or it is woken;
* :func:`take_request`: the service's handle's ``service_take_request`` (answer the parameter services in
  the loop thread, no executor);
* :func:`log_writer`: rcutils' log call (``rclpy_logging_rcutils_log``) without the per-call frame inspection of
  rclpy's ``Logger`` (its ``inspect.getframeinfo`` reads source files: 0.9 ms a call, 26 ms the first, measured
  here; a 2 ms loop that logs a mode change cannot pay that).

Each has its own test, named after it (``tests/pneu_msgs_py/test_msgs_rclpy_internals.py``), against the
pinned rclpy: a release that changes one of them fails that test, with the name of what changed, instead of
a graph test that times out.
"""
from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from typing import Any


def raw_publisher(publisher: Any) -> Callable[[bytes], None]:
    """``f(cdr_bytes)`` that publishes serialized bytes on an rclpy ``Publisher``."""
    return publisher.handle.publish_raw


def raw_taker(subscription: Any, msg_class: Any) -> Callable[[], tuple[bytes, Mapping[str, int]] | None]:
    """``f()``: the oldest sample of an rclpy ``Subscription``, ``(cdr_bytes, info)``, or None.

    ``info`` has ``received_timestamp`` (ns, system clock, stamped by the middleware on arrival) and
    ``publication_sequence_number`` (the writer's).
    """
    return functools.partial(subscription.handle.take_message, msg_class, True)  # one C call in the loop


def parameter_overrides(node: Any) -> Mapping[str, Any]:
    """The parameters given to an rclpy ``Node`` on its command line or in its parameter file, by name
    (``rclpy.parameter.Parameter`` values), before any is declared."""
    return getattr(node, "_parameter_overrides", {})


def wait_set(subscriptions: int, context: Any) -> Any:
    """An rcl wait set for ``subscriptions`` subscriptions and one guard condition, in ``context``."""
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

    return _rclpy.WaitSet(subscriptions, 1, 0, 0, 0, 0, context.handle)


def wait(ws: Any, subscriptions: Sequence[Any], guard: Any, timeout_ns: int) -> None:
    """Block until one of the rclpy ``subscriptions`` has data, ``guard`` (a ``GuardCondition``) is triggered, or
    ``timeout_ns`` passes, on the wait set ``ws`` (:func:`wait_set`, sized for them)."""
    ws.clear_entities()
    for s in subscriptions:
        ws.add_subscription(s.handle)
    ws.add_guard_condition(guard.handle)
    ws.wait(max(0, int(timeout_ns)))


def take_request(service: Any) -> tuple[Any, Any]:
    """The oldest pending request of an rclpy ``Service``: ``(request, header)``, both None when there is none;
    answer it with ``service.send_response(response, header)``."""
    return service.handle.service_take_request(service.srv_type.Request)


LOG_LEVELS = ("debug", "info", "warning", "error")
"""The severities :func:`log_writer`'s function takes, by name."""


def log_writer(logger: Any) -> Callable[[str, str], None]:
    """``f(level, text)`` that logs ``text`` through an rclpy logger (stderr and ``/rosout``, filtered by the
    logger's level), naming the caller's function, file and line, at the cost of the C call.

    ``level`` is one of :data:`LOG_LEVELS`.
    """
    import sys

    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from rclpy.logging import LoggingSeverity

    severities = dict(zip(LOG_LEVELS, (LoggingSeverity.DEBUG, LoggingSeverity.INFO, LoggingSeverity.WARN,
                                        LoggingSeverity.ERROR)))
    name, enabled, emit = logger.name, logger.is_enabled_for, _rclpy.rclpy_logging_rcutils_log

    def write(level: str, text: str) -> None:
        severity = severities[level]
        if enabled(severity):
            caller = sys._getframe(2)  # the caller of node_runtime.log
            emit(severity, name, text, caller.f_code.co_name, caller.f_code.co_filename, caller.f_lineno)

    return write
