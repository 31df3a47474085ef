"""Slave node: runs the slave half of the 4-channel law at the control rate.

``pneu_slave [--ros-args -p NAME:=VALUE ...]`` (or ``python -m pneu_slave.node``)

Each period it takes the ``/slave/master_state`` samples that arrived, reads
the slave's driver (the simulated cylinder in front of its environment,
:func:`pneu_sim.drivers.sides.side_driver`), publishes ``/slave/state`` (stamped with
the time the sample was taken), the chamber pressures, the valve input
actually applied and ``/slave/contact``, and computes that input from its
sensors and the latest accepted master sample.  Physics and control live in
:mod:`pneu_sim`; the wiring shared with the master in :mod:`pneu_sim.nodes.side_node`.

Parameters: those of :func:`pneu_sim.config.node_params.declarations` (``environment``:
``free``/``soft``/``stiff``, the slave's), all read-only but the gains.
``expected_delay_s`` is the channel's one-way delay (the stale limit),
``session`` the run's id (samples whose ``header.frame_id`` differs are
rejected, see :mod:`pneu_sim.control.safety`).

Faults (:mod:`pneu_sim.control.safety`): every received sample is checked; without
fresh master samples the slave enters safe hold; it leaves it on a re-enable
naming the run's session: the ``/slave/enable`` service
(``rcl_interfaces/srv/SetParameters`` with the argument ``session``; it
answers accepted or refused, with the reason), the ``/slave/enable`` topic
(no answer), or the line ``ENABLE`` on stdin with ``start:=stdin``.  The mode
is on ``/slave/status`` (key ``mode``) and ``/diagnostics``, published at once
on a change.  A lifecycle client's ``deactivate`` holds it too; ``activate``
is then a re-enable.
"""
from __future__ import annotations

import threading
import time

from pneu_msgs_py import cdr
from pneu_msgs_py import topics as T
from pneu_msgs_py.msg import String
from pneu_msgs_py.node_runtime import Parameters, log, node_main
from pneu_sim.base.errors import PneuError
from pneu_sim.nodes.side_node import SideNode


class SlaveNode(SideNode):
    """The slave process: a side node with an environment, ``/slave/contact`` and ``/slave/enable``."""

    role = "slave"

    def _setup_extra(self, p: Parameters) -> None:
        p.str("environment")
        self.pub_contact = self.node.publisher(T.TOPICS[T.SLAVE_CONTACT])
        self.publishers.append(self.pub_contact)
        self.sub_enable = self.node.subscription(T.TOPICS[T.SLAVE_ENABLE])
        self._enable_requested = threading.Event()
        self._bool = cdr.serialize_bool
        self.gate.commands.on("ENABLE", lambda _args: self._enable_requested.set())
        self.node.request_service(T.SLAVE_ENABLE_SERVICE, self._enable_service)

    def _wrong_session(self, session: object) -> str | None:
        """Why a re-enable naming ``session`` is refused (None: it may go on); counted when refused.  Another
        run's operator cannot re-enable this slave; nor can anyone a slave that a lifecycle client deactivated
        (``activate`` ends that hold)."""
        if session != self.session:
            why = f"session {session!r} is not this run's"
        elif self.node.lifecycle_state != "active":
            why = "the node is deactivated: activate it (ros2 lifecycle set /pneu_slave activate)"
        else:
            return None
        self.side.supervisor.state.enable_refused += 1
        return why

    def _enable_service(self, args: dict) -> tuple[bool, str]:
        """``/slave/enable`` (service): accepted or refused at once, with the reason."""
        why = self._wrong_session(args.get("session"))
        if why is None:
            sup = self.side.supervisor
            mode = sup.mode
            if sup.request_enable(time.time_ns()):
                log(self.name, "re-enable accepted (service)")
                return True, ""
            why = (f"not in safe hold (mode {mode})" if mode != "safe_hold" else
                   "no fresh master samples, or a driver fault within the watchdog's timeout")
        log(self.name, f"re-enable refused (service): {why}", "warning")
        return False, why

    def _on_enable(self, data: bytes) -> None:
        """A re-enable on the topic counts only if it names this run's session."""
        try:
            msg = cdr.deserialize(data, T.TOPICS[T.SLAVE_ENABLE].ros_type)
        except cdr.CdrError:
            msg = None
        if not isinstance(msg, String):  # the topic's type: anything else is malformed
            log(self.name, "malformed /slave/enable ignored", "warning")
            return
        session = msg.data
        why = self._wrong_session(session)
        if why is None:
            self._enable_requested.set()
        else:
            log(self.name, f"/slave/enable ignored: {why}", "warning")

    def _before_step(self, k: int, now: int) -> None:
        if k % 10 == 0:  # an operator's request: 20 ms is soon enough
            for data, _rx in self.sub_enable.take():
                self._on_enable(data)
        if self._enable_requested.is_set():
            self._enable_requested.clear()
            if self.node.lifecycle_state != "active":
                log(self.name, "re-enable refused: the node is deactivated (activate ends its hold)", "warning")
                return
            ok = self.side.supervisor.request_enable(now)
            log(self.name, f"re-enable {'accepted' if ok else 'refused'} in mode {self.side.mode}")

    def _publish_extra(self, s) -> None:
        self.pub_contact.publish(self._bool(s.contact))

    def _status_extra(self) -> dict[str, str]:
        return {"impacts": str(self.driver.impacts)}


def main(argv: list[str] | None = None) -> None:
    node_main(SlaveNode, "pneu_slave", argv, (PneuError,))


if __name__ == "__main__":
    main()
