"""Two test "hosts": network namespaces joined by a veth pair, made by the test itself (nothing leaves them).

The fixture skips, saying why, where the machine forbids network namespaces (not root, no ``ip``, no veth).
"""
from __future__ import annotations

import os
import random
import shutil
import subprocess

import pytest


def ip(*args: str) -> subprocess.CompletedProcess:
    """Run ``ip ARGS``."""
    return subprocess.run(["ip", *args], capture_output=True, text=True)


@pytest.fixture()
def two_hosts():
    if os.geteuid() != 0:
        pytest.skip("network namespaces need root")
    if shutil.which("ip") is None:
        pytest.skip("the ip tool (iproute2) is not installed")
    tag = f"{os.getpid() % 10000}{random.randint(0, 99)}"
    ns = (f"pneu_m{tag}", f"pneu_s{tag}")
    veth = (f"pm{tag}", f"ps{tag}")
    net = f"10.{random.randint(200, 250)}.{random.randint(0, 255)}"
    addr = (f"{net}.1", f"{net}.2")
    made: list[str] = []
    try:
        for n in ns:
            r = ip("netns", "add", n)
            if r.returncode != 0:
                pytest.skip(f"cannot create a network namespace: {r.stderr.strip()}")
            made.append(n)
        r = ip("link", "add", veth[0], "type", "veth", "peer", "name", veth[1])
        if r.returncode != 0:
            pytest.skip(f"cannot create a veth pair: {r.stderr.strip()}")
        for n, v, a in zip(ns, veth, addr):
            for cmd in (["link", "set", v, "netns", n], ["-n", n, "addr", "add", f"{a}/24", "dev", v],
                        ["-n", n, "link", "set", v, "up"], ["-n", n, "link", "set", "lo", "up"]):
                r = ip(*cmd)
                assert r.returncode == 0, (cmd, r.stderr)
        yield {"ns": ns, "veth": veth, "addr": addr}
    finally:
        for n in made:
            ip("netns", "del", n)  # deletes the veth ends inside it too




@pytest.fixture()
def relayed_hosts():
    """Three namespaces, ``a - r - b``: ``a`` and ``b`` reach each other only through ``r``, which does not
    forward IP itself (``tests/pneu_graph/relay.py`` runs there and does it, with a delay and a loss)."""
    if os.geteuid() != 0:
        pytest.skip("network namespaces need root")
    if shutil.which("ip") is None:
        pytest.skip("the ip tool (iproute2) is not installed")
    tag = f"{os.getpid() % 10000}{random.randint(0, 99)}"
    ns = {k: f"pneu_{k}{tag}" for k in ("a", "r", "b")}
    veth = {"a": f"pa{tag}", "ra": f"pra{tag}", "rb": f"prb{tag}", "b": f"pb{tag}"}
    x, y = random.randint(200, 250), random.randint(0, 253)
    addr = {"a": f"10.{x}.{y}.1", "ra": f"10.{x}.{y}.2", "b": f"10.{x}.{y + 1}.1", "rb": f"10.{x}.{y + 1}.2"}
    made: list[str] = []
    try:
        for n in ns.values():
            r = ip("netns", "add", n)
            if r.returncode != 0:
                pytest.skip(f"cannot create a network namespace: {r.stderr.strip()}")
            made.append(n)
        for left, right in (("a", "ra"), ("rb", "b")):
            r = ip("link", "add", veth[left], "type", "veth", "peer", "name", veth[right])
            if r.returncode != 0:
                pytest.skip(f"cannot create a veth pair: {r.stderr.strip()}")
        home = {"a": "a", "ra": "r", "rb": "r", "b": "b"}
        for end, where in home.items():
            n = ns[where]
            for cmd in (["link", "set", veth[end], "netns", n], ["-n", n, "addr", "add", f"{addr[end]}/24", "dev",
                        veth[end]], ["-n", n, "link", "set", veth[end], "up"], ["-n", n, "link", "set", "lo", "up"]):
                r = ip(*cmd)
                assert r.returncode == 0, (cmd, r.stderr)
        for cmd in (["-n", ns["a"], "route", "add", f"10.{x}.{y + 1}.0/24", "via", addr["ra"]],
                    ["-n", ns["b"], "route", "add", f"10.{x}.{y}.0/24", "via", addr["rb"]]):
            r = ip(*cmd)
            assert r.returncode == 0, (cmd, r.stderr)
        for key in ("net.ipv4.ip_forward=0", "net.ipv4.conf.all.send_redirects=0"):
            r = subprocess.run(["ip", "netns", "exec", ns["r"], "sysctl", "-qw", key], capture_output=True, text=True)
            assert r.returncode == 0, r.stderr
        yield {"ns": ns, "veth": veth, "addr": addr}
    finally:
        for n in made:
            ip("netns", "del", n)
