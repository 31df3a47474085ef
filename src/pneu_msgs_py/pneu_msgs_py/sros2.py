"""The SROS2 permissions policy of the graph: each enclave may use its own topics and services, nothing else.

``python -m pneu_msgs_py.sros2 [--out FILE]`` writes it (``deploy/sros2/policy.xml`` is its output; a test
keeps the two equal and compares the policy with what each node has in a running graph).  On an
apt-installed Jazzy with DDS Security::

    ros2 security create_keystore keys
    ros2 security create_permission keys /pneu/slave deploy/sros2/policy.xml   # and each enclave below
    export ROS_SECURITY_KEYSTORE=$PWD/keys ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce
    pneu_slave --ros-args --enclave /pneu/slave ...

The enclaves: ``/pneu/master``, ``/pneu/slave``, ``/pneu/channel``, ``/pneu/recorder`` (one node each) and
``/pneu/coordinator`` (the orchestrator's and ``pneu_host``'s client of the lifecycle, parameter and enable
services).  The names are the policy format's: relative to the namespace ``/``, ``~/`` the node's own.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from xml.sax.saxutils import escape

from . import topics as T

NODE_SERVICES = ("describe_parameters", "get_parameters", "get_parameter_types", "list_parameters",
                 "set_parameters", "set_parameters_atomically", "get_type_description",
                 "change_state", "get_state", "get_available_states", "get_available_transitions",
                 "get_transition_graph")
"""The services every node of the graph answers: rclpy's parameter and type-description services and the
managed node's lifecycle services."""
NODE_PUBLISHES = ("/rosout", "/parameter_events", T.DIAGNOSTICS, "~/transition_event")
"""What every node publishes besides its own topics: its log, parameter events, its diagnostics, its
lifecycle transitions."""


def node_endpoints() -> dict[str, dict[str, tuple[str, ...]]]:
    """Each node's own topics and services: ``publish``, ``subscribe``, ``reply`` (absolute names, ``~/`` for
    the node's private ones), from the topic contract."""
    out: dict[str, dict[str, tuple[str, ...]]] = {}
    for role, names in T.SIDE_TOPICS.items():
        pub = [names.state, names.pressure_p, names.pressure_n, names.valve_cmd, names.status]
        sub = [names.remote]
        reply: list[str] = []
        if role == "slave":
            pub.append(T.SLAVE_CONTACT)
            sub.append(T.SLAVE_ENABLE)
            reply.append(T.SLAVE_ENABLE_SERVICE)
        out[f"pneu_{role}"] = {"publish": tuple(pub), "subscribe": tuple(sub), "reply": tuple(reply)}
    out["pneu_channel"] = {"publish": (T.SLAVE_MASTER_STATE, T.MASTER_SLAVE_STATE, T.CHANNEL_STATUS),
                           "subscribe": (T.MASTER_STATE, T.SLAVE_STATE), "reply": ()}
    out["pneu_recorder"] = {"publish": (T.RECORDER_STATUS, T.SCENARIO), "subscribe": tuple(T.TOPICS), "reply": ()}
    for ends in out.values():
        ends["publish"] = tuple(sorted({*ends["publish"], *NODE_PUBLISHES}))
        ends["reply"] = tuple(sorted({*ends["reply"], *(f"~/{s}" for s in NODE_SERVICES)}))
    return out


ENCLAVES = {"pneu_master": "/pneu/master", "pneu_slave": "/pneu/slave", "pneu_channel": "/pneu/channel",
            "pneu_recorder": "/pneu/recorder"}
COORDINATORS = ("pneu_coordinator", "pneu_host")
"""The node names of the orchestrator's and ``pneu_host``'s client (enclave ``/pneu/coordinator``)."""


def _rel(name: str) -> str:
    return name if name.startswith("~/") else name.lstrip("/")


def _block(kind: str, mode: str, names: tuple[str, ...] | list[str], tag: str) -> str:
    if not names:
        return ""
    items = "".join(f"\n            <{tag}>{escape(_rel(n))}</{tag}>" for n in sorted(names))
    return f"\n          <{kind} {mode}=\"ALLOW\">{items}\n          </{kind}>"


def policy_xml() -> str:
    """The policy (sros2 format 0.2.0)."""
    ends = node_endpoints()
    enclaves = []
    for node, path in ENCLAVES.items():
        e = ends[node]
        body = (_block("topics", "publish", e["publish"], "topic") + _block("topics", "subscribe", e["subscribe"],
                                                                             "topic")
                + _block("services", "reply", e["reply"], "service"))
        enclaves.append(f"""    <enclave path="{path}">
      <profiles>
        <profile ns="/" node="{node}">{body}
        </profile>
      </profiles>
    </enclave>""")
    requests = sorted({f"/{n}/{s}" for n in ENCLAVES for s in NODE_SERVICES} | {T.SLAVE_ENABLE_SERVICE})
    profiles = "".join(f"""
        <profile ns="/" node="{node}">{_block("topics", "publish", list(NODE_PUBLISHES[:2]), "topic")}""" +
                       f"""{_block("services", "request", requests, "service")}
        </profile>""" for node in COORDINATORS)
    enclaves.append(f"""    <enclave path="/pneu/coordinator">
      <profiles>{profiles}
      </profiles>
    </enclave>""")
    return ("""<?xml version="1.0" encoding="UTF-8"?>
<!-- SROS2 permissions of the pneumatic teleoperation graph (python -m pneu_msgs_py.sros2): each enclave may
     publish, subscribe and serve only its own topics and services. -->
<policy version="0.2.0">
  <enclaves>
""" + "\n".join(enclaves) + """
  </enclaves>
</policy>
""")


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_msgs_py.sros2",
                                     description="Write the graph's SROS2 permissions policy.")
    parser.add_argument("--out", type=Path, default=None, metavar="FILE", help="write here (default: stdout)")
    args = parser.parse_args(argv)
    text = policy_xml()
    if args.out is None:
        sys.stdout.write(text)
        return 0
    try:
        args.out.write_text(text)
    except OSError as exc:
        print(f"error: --out {args.out}: {exc.strerror}", file=sys.stderr)
        return 2
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(command(argv))


if __name__ == "__main__":
    main()
