"""Cyclone DDS backend of :mod:`pneu_msgs_py.middleware` (no ROS installation needed).

Topics are ``rt/<name>`` with the ROS 2 mangled type names (:mod:`pneu_msgs_py.idl`)
and the contract's QoS.  Data goes to and from the wire as the CDR bytes that
:mod:`pneu_msgs_py.cdr` makes, written and taken raw (no Python-object
round trip in the 500 Hz loops).
"""
from __future__ import annotations

import os
import threading
import time
from typing import Any

from .middleware import MiddlewareError, RawCallback
from .topics import QosSpec, TopicSpec

LOCALHOST_CONFIG = """<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <Peers><Peer address="127.0.0.1"/></Peers>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>50</MaxAutoParticipantIndex>
    </Discovery>
  </Domain>
</CycloneDDS>"""
"""Localhost-only, unicast discovery (like ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``)."""


def network_config(interface: str, peers: list[str]) -> str:
    """Cyclone DDS configuration for a multi-host run: one interface, unicast discovery of listed peers.

    Parameters
    ----------
    interface : str
        Network interface name (``eth1``) or its IPv4 address.
    peers : list of str
        Addresses of every host of the run (this one included), no multicast.
    """
    import ipaddress
    from xml.sax.saxutils import quoteattr

    if not interface:
        raise MiddlewareError('PNEU_DDS_INTERFACE is empty: name the interface that reaches the other host')
    if not peers:
        raise MiddlewareError('PNEU_DDS_PEERS is empty: list the addresses of every host of the run')
    for p in peers:
        try:
            ipaddress.ip_address(p)
        except ValueError:
            raise MiddlewareError(f'PNEU_DDS_PEERS: {p!r} is not an IP address') from None
    try:
        ipaddress.ip_address(interface)
        nic = f'<NetworkInterface address={quoteattr(interface)}/>'
    except ValueError:
        nic = f'<NetworkInterface name={quoteattr(interface)}/>'
    peer_xml = ''.join(f'<Peer address={quoteattr(p)}/>' for p in peers)
    return (LOCALHOST_CONFIG.replace('<NetworkInterface name="lo"/>', nic)
            .replace('<Peer address="127.0.0.1"/>', peer_xml))


def default_config() -> str | None:
    """The Cyclone DDS configuration the nodes use.

    * ``CYCLONEDDS_URI`` set: None (the user's own configuration wins, as with ``rmw_cyclonedds_cpp``);
    * ``PNEU_DDS_INTERFACE`` and ``PNEU_DDS_PEERS`` (comma-separated addresses) set: :func:`network_config`;
    * else :data:`LOCALHOST_CONFIG`: loopback only.
    """
    if os.environ.get('CYCLONEDDS_URI'):
        return None
    iface, peers = os.environ.get('PNEU_DDS_INTERFACE'), os.environ.get('PNEU_DDS_PEERS')
    if iface is not None or peers is not None:
        return network_config(iface or '', [p.strip() for p in (peers or '').split(',') if p.strip()])
    return LOCALHOST_CONFIG


def _qos(spec: QosSpec) -> Any:
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.util import duration

    rel = (Policy.Reliability.Reliable(duration(seconds=1)) if spec.reliability == 'reliable'
           else Policy.Reliability.BestEffort)
    dur = Policy.Durability.TransientLocal if spec.durability == 'transient_local' else Policy.Durability.Volatile
    return Qos(rel, dur, Policy.History.KeepLast(spec.depth))


_DOMAINS: dict[int, Any] = {}
_DOMAINS_LOCK = threading.Lock()


class _Writer:
    def __init__(self, writer: Any) -> None:
        from cyclonedds._clayer import ddspy_write

        self._writer = writer
        self._ref = writer._ref
        self._write = ddspy_write

    def publish(self, data: bytes) -> None:
        pad = (-len(data)) % 4
        ret = self._write(self._ref, data + b'\0' * pad if pad else data)
        if ret < 0:
            raise MiddlewareError(f'write failed on {self._writer.topic.name} ({ret})')

    def matched(self) -> int:
        return len(self._writer.get_matched_subscriptions())


class _Reader:
    def __init__(self, reader: Any) -> None:
        self._reader = reader

    def matched(self) -> int:
        return len(self._reader.get_matched_publications())


class DdsNode:
    """A participant with raw CDR publishers and listener-driven subscriptions.

    Parameters
    ----------
    name : str
        Node name (for logs and the participant's user data).
    domain_id : int
        DDS domain.
    """

    def __init__(self, name: str, domain_id: int) -> None:
        try:
            from cyclonedds.core import Listener
            from cyclonedds.domain import Domain, DomainParticipant
        except ImportError as exc:  # pragma: no cover - cyclonedds is a pinned dependency
            raise MiddlewareError(f'cyclonedds is not installed ({exc})') from None
        self.name = name
        self._listener_cls = Listener
        with _DOMAINS_LOCK:
            config = default_config()
            if domain_id not in _DOMAINS and config is not None:
                _DOMAINS[domain_id] = Domain(domain_id, config)
        try:
            self._participant = DomainParticipant(domain_id)
        except Exception as exc:
            raise MiddlewareError(f'cannot join DDS domain {domain_id}: {exc}') from None
        self._topics: dict[str, Any] = {}
        self._entities: list[Any] = []
        self._closing = False

    def _topic(self, spec: TopicSpec) -> Any:
        from cyclonedds.topic import Topic

        from .idl import idl_type

        if spec.name not in self._topics:
            self._topics[spec.name] = Topic(self._participant, spec.dds_name, idl_type(spec.ros_type),
                                            qos=_qos(spec.qos))
        return self._topics[spec.name]

    def publisher(self, topic: TopicSpec) -> _Writer:
        from cyclonedds.pub import DataWriter

        w = DataWriter(self._participant, self._topic(topic), qos=_qos(topic.qos))
        self._entities.append(w)
        return _Writer(w)

    def subscribe(self, topic: TopicSpec, callback: RawCallback) -> _Reader:
        from cyclonedds._clayer import ddspy_take
        from cyclonedds.core import InstanceState, SampleState, ViewState
        from cyclonedds.sub import DataReader

        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        now = time.time_ns

        def on_data_available(reader: Any) -> None:
            received = now()
            if self._closing:
                return
            ret = ddspy_take(reader._ref, mask, 64)
            if isinstance(ret, int):
                return
            for data, info in ret:
                if info.valid_data:
                    callback(bytes(data), received)

        listener = self._listener_cls(on_data_available=on_data_available)
        r = DataReader(self._participant, self._topic(topic), qos=_qos(topic.qos), listener=listener)
        self._entities.append((r, listener))
        return _Reader(r)

    def watch_parameters(self, current: dict[str, Any], callback: Any) -> None:
        """No parameter services on plain DDS (see :meth:`pneu_msgs_py.middleware.Node.watch_parameters`)."""

    def close(self) -> None:
        """Detach the listeners, then delete the participant and everything in it.

        The order matters: a listener's C callback must never outlive the
        Python function it calls (interpreter teardown frees them in any
        order, and a middleware thread still delivering data then crashes).
        """
        if self._participant is None:
            return
        self._closing = True
        for entity in self._entities:
            if isinstance(entity, tuple):
                try:
                    entity[0].set_listener(None)
                except Exception:  # noqa: BLE001 - best effort during shutdown
                    pass
        try:
            self._participant.__del__()  # dds_delete: the participant and all its children
        except Exception:  # noqa: BLE001
            pass
        self._entities.clear()
        self._topics.clear()
        self._participant = None
