"""deploy/: the systemd units, the sysctl settings and the firewall rules agree with the code they serve."""
from __future__ import annotations

import configparser
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DEPLOY = ROOT / "deploy"


def _env() -> dict[str, str]:
    out = {}
    for line in (DEPLOY / "host.env.example").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            k, _, v = line.partition("=")
            out[k.strip()] = v.strip()
    return out


def _unit(name: str) -> configparser.ConfigParser:
    cp = configparser.ConfigParser(strict=False, interpolation=None)
    cp.optionxform = str
    cp.read(DEPLOY / "systemd" / name)
    return cp


@pytest.mark.parametrize("role", ["slave", "master"])
def test_the_host_units_run_a_command_pneu_host_accepts(role: str, tmp_path: Path) -> None:
    """Each unit's ExecStart, with the example's environment and a session, is a pneu_host command line that
    the command's own parser and checks accept (parsed up to the run, nothing started)."""
    from pneu_sim.tools import host

    unit = _unit(f"pneu-{role}-host@.service")
    svc = unit["Service"]
    assert svc["EnvironmentFile"] == "/etc/pneu/host.env" and svc["KillSignal"] == "SIGINT"
    script = shlex.split(svc["ExecStart"])[2]  # /bin/sh -c '...'
    env = {**_env(), "PNEU_BAGS": str(tmp_path)}
    line = re.sub(r"\$(\w+)", lambda m: env[m.group(1)], script.replace("%i", "run1"))  # as sh expands it
    words = shlex.split(line)
    assert words[0] == "exec" and words[1].endswith("/.venv/bin/pneu_host") and words[2] == role
    argv = words[2:]
    assert ("--out" in argv) == (role == "slave")  # only the slave's host records
    seen = {}

    def fake_run_host(role_, scenario, model, **kw):
        seen.update(role=role_, scenario=scenario, **kw)
        raise host.RunError("stopped before the run (test)")

    orig = host.run_host
    host.run_host = fake_run_host
    try:
        assert host.command(argv) == 1  # parsed and checked; the (faked) run says why it stopped
    finally:
        host.run_host = orig
    assert seen["role"] == role and seen["session"] == "run1" and seen["domain"] == int(env["PNEU_DOMAIN_ID"])
    assert seen["driver"] == env["PNEU_DRIVER"] and seen["interface"] == env["PNEU_INTERFACE"]


@pytest.mark.parametrize("role", ["slave", "master"])
def test_the_units_real_time_limit_covers_the_priorities(role: str) -> None:
    from pneu_sim.tools.orchestrate import priority_ladder

    svc = _unit(f"pneu-{role}-host@.service")["Service"]
    highest = max(priority_ladder(int(_env()["PNEU_RT_PRIORITY"])).values()) + 1  # middleware threads one above
    assert int(svc["LimitRTPRIO"]) >= highest and "CAP_SYS_NICE" in svc["AmbientCapabilities"]
    assert svc["Restart"] == "no"  # a teleoperation session is not restarted behind the operator's back


def test_sysctl_buffers_are_the_profiles() -> None:
    from pneu_msgs_py.fastdds import SOCKET_BUFFER_BYTES

    lines = dict(re.findall(r"^(net\.core\.\w+) = (\d+)$", (DEPLOY / "sysctl.d" / "90-pneu.conf").read_text(), re.M))
    assert lines == {"net.core.rmem_max": str(SOCKET_BUFFER_BYTES), "net.core.wmem_max": str(SOCKET_BUFFER_BYTES)}


def test_firewall_ports_are_the_domains() -> None:
    from pneu_msgs_py.fastdds import udp_ports

    text = (DEPLOY / "nftables" / "pneu.nft").read_text()
    lo, hi = udp_ports(int(_env()["PNEU_DOMAIN_ID"]))
    assert set(re.findall(r"udp dport (\d+-\d+)", text)) == {f"{lo}-{hi}"}
    assert f"{lo}-{hi}" in (ROOT / "docs" / "deployment.md").read_text()
    assert udp_ports(0) == (7410, 7473)  # RTPS: 7400 + 250 d + 10 + 2 p, p < 32, and the user port one above


def test_the_shipped_sros2_policy_is_the_generated_one() -> None:
    """deploy/sros2/policy.xml is what ``python -m pneu_msgs_py.sros2`` writes (its content is checked against
    a running graph's endpoints in tests/pneu_graph/test_graph_ros_tooling.py), and it is well-formed."""
    import xml.etree.ElementTree as ET

    from pneu_msgs_py.sros2 import ENCLAVES, policy_xml

    text = (DEPLOY / "sros2" / "policy.xml").read_text()
    assert text == policy_xml(), "regenerate: python -m pneu_msgs_py.sros2 --out deploy/sros2/policy.xml"
    root = ET.fromstring(text)
    paths = [e.get("path") for e in root.iter("enclave")]
    assert paths == [*ENCLAVES.values(), "/pneu/coordinator"]
    slave = next(e for e in root.iter("enclave") if e.get("path") == "/pneu/slave")
    published = {t.text for b in slave.iter("topics") if b.get("publish") == "ALLOW" for t in b}
    assert "slave/state" in published and not any(t.startswith("master/") for t in published)
