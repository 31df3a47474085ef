"""The graph as processes: ROS 2 interoperability on the wire, failures, interruption, bad input."""
# no `from __future__ import annotations`: cyclonedds resolves the IDL field types at class creation

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import float64, int32, sequence, uint32
from dataclasses import dataclass

from graph_procs import alive, cmdline, descendants, wait_nodes


def _start(tmp_path: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", *args, "--out", str(tmp_path / "bag")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


# sensor_msgs/msg/JointState written from the ROS 2 type names alone (not our code).
@final
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@final
@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@final
@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header
    name: sequence[str]
    position: sequence[float64]
    velocity: sequence[float64]
    effort: sequence[float64]


def test_independent_ros2_style_subscriber_reads_master_state(tmp_path: Path) -> None:
    from cyclonedds.domain import Domain, DomainParticipant
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    from pneu_sim.orchestrate import free_domain

    domain = free_domain()
    config = ('<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces>'
              '<AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address="127.0.0.1"/>'
              '</Peers><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>50'
              '</MaxAutoParticipantIndex></Discovery></Domain></CycloneDDS>')
    _dom = Domain(domain, config)  # noqa: F841 (keeps the configured domain alive)
    dp = DomainParticipant(domain)
    js = JointState
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))
    reader = DataReader(dp, Topic(dp, "rt/master/state", js, qos=qos), qos=qos)
    proc = _start(tmp_path, "free", "0", "--duration", "4", "--domain-id", str(domain))
    got = []
    try:
        end = time.monotonic() + 60
        while time.monotonic() < end and len(got) < 200 and proc.poll() is None:
            got += reader.take(N=100)
            time.sleep(0.05)
    finally:
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err[-1000:]
    assert len(got) >= 200
    assert all(list(m.name) == ["master"] and len(m.position) == 1 for m in got)
    assert 0.0 <= got[-1].position[0] <= 0.1


def test_node_death_is_reported_and_leaves_no_orphans(tmp_path: Path) -> None:
    proc = _start(tmp_path, "stiff", "0.1", "--duration", "20")
    try:
        nodes = wait_nodes(proc.pid, ("pneu_slave", "pneu_master", "pneu_channel"))
        time.sleep(4.0)  # discovery done, run under way
        every = descendants(proc.pid)
        os.kill(nodes["pneu_slave"], signal.SIGKILL)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1
    assert "pneu_slave" in err and "exited" in err
    time.sleep(0.5)
    assert not alive(every), [cmdline(p) for p in alive(every)]


def test_interrupt_stops_everything(tmp_path: Path) -> None:
    proc = _start(tmp_path, "soft", "0", "--duration", "20")
    try:
        wait_nodes(proc.pid, ("pneu_slave", "pneu_master", "pneu_channel"))
        time.sleep(3.0)
        every = descendants(proc.pid)
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    time.sleep(0.5)
    assert not alive(every)


@pytest.mark.parametrize("args, needle", [
    (["wall", "0.1"], "argument ENV"),
    (["stiff", "-1"], "argument DELAY"),
    (["stiff", "0.1", "--loss", "2"], "argument --loss"),
    (["stiff", "0.1", "--domain-id", "999"], "argument --domain-id"),
    (["stiff", "0.1", "--params-dir", "/nonexistent"], "/nonexistent"),
    (["stiff", "0.1", "--outage", "1"], "argument --outage"),
    (["stiff", "0.1", "--allow-exit", "pneu_slave"], "argument --allow-exit"),
    (["stiff", "0.1", "--slave-driver", "usb0"], "argument --slave-driver"),
])
def test_bad_input_starts_nothing(tmp_path: Path, args: list[str], needle: str) -> None:
    t0 = time.monotonic()
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", *args, "--out", str(tmp_path / "b")],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert needle in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "b").exists()
    assert time.monotonic() - t0 < 20


def test_bad_parameter_file_starts_nothing(tmp_path: Path, params_copy: Path) -> None:
    """The orchestrator validates the files the nodes will read, before starting them."""
    text = (params_copy / "valve_fit.yaml").read_text().replace("degree_u: 3", "degree_u: x")
    (params_copy / "valve_fit.yaml").write_text(text)
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0", "--params-dir",
                          str(params_copy), "--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "valve_fit.degree_u" in res.stderr


def test_node_start_failure_is_reported(tmp_path: Path) -> None:
    """A node that exits at start (bad middleware setting) stops the run, named, exit code 1."""
    env = dict(os.environ, PNEU_MIDDLEWARE="zenoh")
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "free", "0", "--duration", "2",
                          "--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=60, env=env)
    assert res.returncode == 1
    assert re.search(r"node pneu_\w+ exited with code 2: .*PNEU_MIDDLEWARE='zenoh'", res.stderr), res.stderr
