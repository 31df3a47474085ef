"""Starting and ending a run of managed nodes through the standard ROS 2 services (no project protocol).

What :mod:`pneu_sim.tools.orchestrate` (all nodes on this host) and :mod:`pneu_sim.tools.host` (the slave's
host, the master on the other) do with the nodes, started with ``start:=lifecycle``:

1. :func:`wait_configured`: every node answers ``GetState`` with ``inactive`` (it configured itself: its
   parameters were good, its model and driver loaded);
2. :func:`start_together`: arm the channel and the sides (``start_at_ns`` = -1), activate every node in
   order (``ChangeState``; a node refuses until its peers are matched, and is asked again), then give the
   armed ones one start time, :data:`START_MARGIN_S` ahead;
3. during the run, the slave's re-enable is the ``/slave/enable`` service;
4. :func:`shut_down`: ``ChangeState`` shutdown, in the order that lets the recorder take the last samples.

Each wait is for the event, with a deadline; ``check()`` is called while waiting (it raises when a local
process died).  This module is ROS-free: the calls go through :class:`pneu_msgs_py.middleware.NodeManager`.
"""
from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from pneu_sim.base.errors import PneuError

START_MARGIN_S = 0.5
"""The run starts this long after the last node was activated, s (every node has the start time by then)."""
ARMED = ("pneu_channel", "pneu_slave", "pneu_master")
"""The nodes that wait for a start time once active (the recorder records from its activation)."""
ORDER = ("pneu_recorder", *ARMED)
"""Activation order: the recorder first, so that it has the run's first samples."""


class CoordinationError(PneuError):
    """A node did not configure, match its peers or take the start in time (exit code 1, the node named)."""


def check_rmw() -> None:
    """Refuse (exit code 2, one line) an ``RMW_IMPLEMENTATION`` this ROS 2 does not have, before any node starts:
    rcl would end this process when it joins the graph (:func:`pneu_msgs_py.middleware.rmw_problem`)."""
    from pneu_msgs_py.middleware import rmw_problem
    from pneu_sim.base.errors import ScenarioError

    problem = rmw_problem()
    if problem:
        raise ScenarioError("RMW_IMPLEMENTATION", problem)


def manager_for(env: dict[str, str], name: str = "pneu_coordinator") -> Any:
    """A :class:`pneu_msgs_py.middleware.NodeManager` on the nodes' domain and discovery settings (``env``:
    theirs; this process's environment is set to it while the middleware reads it)."""
    from pneu_msgs_py.middleware import NodeManager

    keys = ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE", "ROS_STATIC_PEERS")
    saved = {k: os.environ.get(k) for k in keys}
    try:
        for k in keys:
            if k in env:
                os.environ[k] = env[k]
            else:
                os.environ.pop(k, None)
        return NodeManager(name)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def wait_configured(manager: Any, names: Iterable[str], deadline: float, check: Callable[[], None],
                    hint: str = "") -> None:
    """Until every node of ``names`` is ``inactive`` (``deadline``: ``time.monotonic()``)."""
    for name in names:
        while manager.state(name, timeout_s=0.5) != "inactive":
            check()
            if time.monotonic() > deadline:
                raise CoordinationError(f"{name} was not configured in time{hint}")


def start_together(manager: Any, names: Sequence[str], deadline: float, check: Callable[[], None],
                   say: Callable[[str], None] | None = None) -> int:
    """Arm, activate (in :data:`ORDER`) and start ``names`` on one instant; that instant (wall clock, ns)."""
    armed = [n for n in ARMED if n in names]
    for name in armed:
        got = manager.set_parameters(name, {"start_at_ns": -1})
        if got is None or not got[0][0]:
            raise CoordinationError(f"{name} refused to be armed: {got}")
    for name in [n for n in ORDER if n in names]:
        while manager.change(name, "activate") is not True:  # refused until its peers are matched
            check()
            if time.monotonic() > deadline:
                raise CoordinationError(f"{name} did not match its peers in time")
            time.sleep(0.02)
    t0 = time.time_ns() + int(START_MARGIN_S * 1e9)
    for name in armed:
        got = manager.set_parameters(name, {"start_at_ns": t0})
        if got is None or not got[0][0]:
            raise CoordinationError(f"{name} refused the start time: {got}")
    # always, --json or not: what a watcher keys to (the run's t = 0 on the wall clock)
    print(f"run starts at {t0} ns (wall clock)", file=sys.stderr, flush=True)
    return t0


def re_enable(manager: Any, session: str) -> tuple[bool, str] | None:
    """Ask the slave to leave safe hold (the ``/slave/enable`` service); its answer, or None."""
    from pneu_msgs_py import topics as T

    return manager.request(T.SLAVE_ENABLE_SERVICE, {"session": session})


def shut_down(manager: Any, names: Iterable[str]) -> dict[str, bool | None]:
    """``ChangeState`` shutdown to each of ``names``, in that order; each answer (None: none)."""
    return {name: manager.change(name, "shutdown", timeout_s=2.0) for name in names}
