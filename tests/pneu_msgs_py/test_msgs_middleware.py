"""The middleware configuration: loopback by default, explicit unicast peers for multi-host runs."""
from __future__ import annotations

import pytest


# --- multi-host configuration (issue 5) ---------------------------------------------------------

def test_network_config_lists_the_peers_on_one_interface(monkeypatch) -> None:
    from pneu_msgs_py.dds_backend import LOCALHOST_CONFIG, default_config, network_config

    xml = network_config("eth1", ["10.0.0.1", "10.0.0.2"])
    assert '<NetworkInterface name="eth1"/>' in xml and "<AllowMulticast>false</AllowMulticast>" in xml
    assert '<Peer address="10.0.0.1"/><Peer address="10.0.0.2"/>' in xml and "127.0.0.1" not in xml
    assert '<NetworkInterface address="10.0.0.2"/>' in network_config("10.0.0.2", ["10.0.0.1"])
    monkeypatch.delenv("CYCLONEDDS_URI", raising=False)
    monkeypatch.delenv("PNEU_DDS_INTERFACE", raising=False)
    monkeypatch.delenv("PNEU_DDS_PEERS", raising=False)
    assert default_config() == LOCALHOST_CONFIG
    monkeypatch.setenv("PNEU_DDS_INTERFACE", "veth0")
    monkeypatch.setenv("PNEU_DDS_PEERS", "10.1.0.1, 10.1.0.2")
    assert '<Peer address="10.1.0.2"/>' in default_config()
    monkeypatch.setenv("CYCLONEDDS_URI", "file:///etc/cyclone.xml")
    assert default_config() is None  # the user's own file wins


@pytest.mark.parametrize("iface, peers, word", [("", ["10.0.0.1"], "PNEU_DDS_INTERFACE"),
                                                ("eth0", [], "PNEU_DDS_PEERS"),
                                                ("eth0", ["host.example"], "not an IP address")])
def test_network_config_refuses_what_cannot_work(iface, peers, word) -> None:
    from pneu_msgs_py.dds_backend import network_config
    from pneu_msgs_py.middleware import MiddlewareError

    with pytest.raises(MiddlewareError, match=word):
        network_config(iface, peers)
