"""The Fast DDS participant profile of the graph: UDP only, on one interface, unicast discovery of listed peers.

Why not ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: in that mode rmw_fastrtps
always adds Fast DDS's shared-memory transport, and a shared-memory reader that
stops taking (a watcher stopped with SIGSTOP, or stuck in a callback) fills its
port, after which every write to it waits for the port's health check: writes
to a best-effort topic held a control loop for 2.0 s on this machine
(``tests/pneu_graph/test_graph_watchers.py``).  Over UDP a reader that does not
read only loses its own datagrams: nothing reaches back to the writer.  The
profile below is what LOCALHOST means (loopback, unicast, no multicast), with
UDP instead of shared memory, and ``non_blocking_send`` so that not even a full
socket buffer can make a write wait.  It costs 4-14 % more CPU than shared
memory on this machine, and no latency (BENCHMARKS.md).

It applies with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` (rmw_fastrtps
then takes the participant from the profile) and
``FASTRTPS_DEFAULT_PROFILES_FILE`` naming the file: :func:`discovery_env` sets
both for the orchestrator and the tools, unless the caller chose a discovery
range or a profile file himself.  For two hosts::

    python -m pneu_msgs_py.fastdds --interface 10.0.0.2 --peers 10.0.0.1,10.0.0.2 --out /etc/pneu/fastdds.xml
    export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT FASTRTPS_DEFAULT_PROFILES_FILE=/etc/pneu/fastdds.xml
"""
from __future__ import annotations

import argparse
import ipaddress
import os
import sys
from pathlib import Path
from xml.sax.saxutils import escape

LOOPBACK = "127.0.0.1"
PROFILE_NAME = "pneu_graph"
FASTDDS_RMWS = ("", "rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")
SOCKET_BUFFER_BYTES = 4 * 1024 * 1024
"""UDP socket buffers asked for (the kernel caps them at ``net.core.rmem_max``/``wmem_max``, 212992 bytes
by default and 4 MiB on this machine: ``sysctl -w net.core.rmem_max=4194304`` on a deployment host).  At
the graph's 5 500 datagrams/s a 4 MiB receive buffer rides out a stall of its receive thread of a second or
more; the default one about 50 ms."""


INITIAL_ANNOUNCEMENTS = (40, 100_000_000)
"""Participant announcements at start-up: this many, this far apart (ns), instead of Fast DDS's 5 at 100 ms.

A participant answers a new one only at its next periodic announcement (every 3 s): a node that comes up
after its peers' five initial announcements are over (four Python processes starting on two cores, 1-2 s
apart) used to wait up to 3 s to be discovered; 4 s of initial announcements cover the skew (about 5 KB/s
per participant for those 4 s, on loopback)."""


MAX_PARTICIPANTS = 32
"""Participants per host a peer probes (``maxInitialPeersRange``): a host's nodes, its coordinator, its
pre-flight and its watchers together."""


def udp_ports(domain: int) -> tuple[int, int]:
    """The UDP ports (first, last, inclusive) the graph's participants of ``domain`` listen on: RTPS's
    well-known unicast ports (metatraffic ``7410 + 250 d + 2 p``, user ``7411 + 250 d + 2 p``) for participants
    ``p`` in ``[0, MAX_PARTICIPANTS)``; no multicast port (the profile has none).  What a host's firewall opens
    to its peer."""
    if isinstance(domain, bool) or not isinstance(domain, int) or not 0 <= domain <= 232:
        raise ProfileError(f"--domain-id: {domain!r} is not a DDS domain in [0, 232]")
    first = 7410 + 250 * domain
    return first, first + 2 * (MAX_PARTICIPANTS - 1) + 1


class ProfileError(ValueError):
    """An interface or peer that is not an IPv4 address (exit code 2, one line)."""


def _ipv4(text: str, what: str) -> str:
    try:
        return str(ipaddress.IPv4Address(text.strip()))
    except ValueError:
        raise ProfileError(f"{what}: {text!r} is not an IPv4 address") from None


def profile_xml(interface: str = LOOPBACK, peers: list[str] | None = None) -> str:
    """The participant profile: UDPv4 bound to ``interface`` only, discovery unicast to ``peers``.

    Parameters
    ----------
    interface : str
        IPv4 address of the one interface the participants use (default
        loopback: nothing leaves this host).
    peers : list of str, optional
        Addresses of every host of the run, this one included (default
        ``[interface]``); each is probed on the domain's first 32 participant
        ports, as ROS 2 does for static peers.
    """
    iface = _ipv4(interface, "--interface")
    hosts = [_ipv4(p, "--peers") for p in (peers or [iface])]
    if not hosts:
        raise ProfileError("--peers: list at least one address")
    peer_xml = "".join(f"\n          <locator><udpv4><address>{escape(h)}</address></udpv4></locator>"
                       for h in hosts)
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<!-- The participant profile of the pneumatic teleoperation graph (pneu_msgs_py.fastdds):
     UDPv4 on {iface} only, unicast discovery of the listed peers, no multicast, no shared memory.
     Use with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT FASTRTPS_DEFAULT_PROFILES_FILE=<this file>. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>pneu_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>{escape(iface)}</address></interfaceWhiteList>
      <non_blocking_send>true</non_blocking_send>
      <sendBufferSize>{SOCKET_BUFFER_BYTES}</sendBufferSize>
      <receiveBufferSize>{SOCKET_BUFFER_BYTES}</receiveBufferSize>
      <maxInitialPeersRange>{MAX_PARTICIPANTS}</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="{PROFILE_NAME}" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>pneu_udp</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>{INITIAL_ANNOUNCEMENTS[0]}</count>
            <period><sec>0</sec><nanosec>{INITIAL_ANNOUNCEMENTS[1]}</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>{escape(iface)}</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>{peer_xml}
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
"""


def shipped_profile(params_dir: str | os.PathLike[str]) -> Path:
    """The loopback profile shipped in ``params/`` (``fastdds_localhost.xml``)."""
    return Path(params_dir) / "fastdds_localhost.xml"


def discovery_env(base: dict[str, str], params_dir: str | os.PathLike[str]) -> dict[str, str]:
    """``base`` with the graph's discovery defaults added where the caller set none.

    * A discovery range (``ROS_AUTOMATIC_DISCOVERY_RANGE``) or a profile file
      (``FASTRTPS_DEFAULT_PROFILES_FILE``) in ``base``: the caller's choice,
      unchanged.
    * Else, on Fast DDS: ``SYSTEM_DEFAULT`` with the shipped loopback profile.
    * Else (another RMW, e.g. ``rmw_cyclonedds_cpp`` on an apt-installed
      Jazzy): ``LOCALHOST``.
    """
    env = dict(base)
    if "ROS_AUTOMATIC_DISCOVERY_RANGE" in env or "FASTRTPS_DEFAULT_PROFILES_FILE" in env:
        return env
    if env.get("RMW_IMPLEMENTATION", "") in FASTDDS_RMWS:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(shipped_profile(params_dir))
    else:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_msgs_py.fastdds",
                                     description="Write the graph's Fast DDS participant profile (UDP, unicast).")
    parser.add_argument("--interface", default=LOOPBACK, metavar="ADDR",
                        help="IPv4 address of the interface to use (default 127.0.0.1)")
    parser.add_argument("--peers", default=None, metavar="A,B",
                        help="addresses of every host of the run, comma-separated (default: the interface)")
    parser.add_argument("--out", type=Path, default=None, metavar="FILE", help="write here (default: stdout)")
    parser.add_argument("--ports", action="store_true", help="print the UDP port range of --domain-id instead "
                                                             "(for a firewall)")
    parser.add_argument("--domain-id", default="0", metavar="N", help="with --ports: the domain (default 0)")
    args = parser.parse_args(argv)
    if args.ports:
        try:
            lo, hi = udp_ports(int(args.domain_id))
        except (ValueError, ProfileError):
            print(f"error: --domain-id: {args.domain_id!r} is not a DDS domain in [0, 232]", file=sys.stderr)
            return 2
        print(f"{lo}-{hi}")
        return 0
    try:
        text = profile_xml(args.interface, [p for p in (args.peers or "").split(",") if p.strip()] or None)
    except ProfileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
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
