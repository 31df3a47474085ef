"""Master node: runs the master half of the 4-channel law at the control rate.

``pneu_master [--ros-args -p NAME:=VALUE ...]`` (or ``python -m pneu_master.node``)

Each period it takes the ``/master/slave_state`` samples that arrived, reads
the master's driver (the simulated cylinder with the operator's hand,
:func:`pneu_sim.drivers.sides.side_driver`), publishes ``/master/state`` (stamped
with the time the sample was taken), the chamber pressures and the valve
input actually applied, and computes that input from its sensors and the
latest accepted slave sample.  Physics and control live in :mod:`pneu_sim`;
the wiring shared with the slave in :mod:`pneu_sim.nodes.side_node`.

Parameters (:func:`pneu_sim.config.node_params.declarations`, all read-only):
``params_dir``, ``gains``, ``arch``, ``duration_s`` (0: until stopped),
``start`` (``auto``/``stdin``/``lifecycle``), ``rt_priority``, ``expected_delay_s``,
``session``, ``driver``, ``driver_timeout_s``, the simulated plant's and hand's (``plant``, ``hose_m``,
``motion``, ``environment``: the obstacle a press-hold motion presses on, ...) and the live gains.  Without fresh slave samples
the force feedback fades out (mode ``remote_lost`` on ``/master/status``) and
back in when they return (:mod:`pneu_sim.control.safety`).
"""
from __future__ import annotations

from pneu_msgs_py.node_runtime import node_main
from pneu_sim.base.errors import PneuError
from pneu_sim.nodes.side_node import SideNode


class MasterNode(SideNode):
    """The master process."""

    role = "master"


def main(argv: list[str] | None = None) -> None:
    node_main(MasterNode, "pneu_master", argv, (PneuError,))


if __name__ == "__main__":
    main()
