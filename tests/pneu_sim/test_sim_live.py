"""``python -m pneu_sim.live BAG``: a bag served over the Foxglove WebSocket protocol, read by a real client."""
from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from foxglove_client import FoxgloveClient  # noqa: E402

from pneu_sim.tools.live import Decimator  # noqa: E402


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("live") / "bag"
    subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "stiff", "0.1", "--duration", "3", "--quiet",
                    "--out", str(out)], check=True, capture_output=True)
    return out


def test_bag_served_and_decoded_by_a_foxglove_client(bag: Path) -> None:
    port = _free_port()
    server = subprocess.Popen([sys.executable, "-m", "pneu_sim.live", str(bag), "--port", str(port), "--loop"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        client = FoxgloveClient(f"ws://127.0.0.1:{port}")
        wanted = ["/master/state", "/slave/master_state", "/slave/status", "/live/delay_master_to_slave_ms"]
        client.read_until_advertised(wanted)
        assert client.server_info["name"] == "pneu_live"
        ch = client.channels["/master/state"]
        assert ch["schemaName"] == "sensor_msgs/msg/JointState" and "float64[] position" in ch["schema"]
        client.subscribe(wanted)
        got = client.receive(80, timeout_s=30)
        client.close()
    finally:
        server.terminate()
        server.wait(10)
    by = {}
    for topic, log_time, payload in got:
        by.setdefault(topic, []).append((log_time, payload))
    assert set(by) >= {"/master/state", "/slave/master_state", "/live/delay_master_to_slave_ms"}, set(by)
    js = client.decode("/master/state", by["/master/state"][-1][1])
    assert list(js.name) == ["master"] and 0.0 <= js.position[0] <= 0.1
    delay = client.decode("/live/delay_master_to_slave_ms", by["/live/delay_master_to_slave_ms"][-1][1])
    assert delay.data == pytest.approx(100.0, abs=0.5)  # the bag's recorded delay (simulated: exactly 100 ms)
    status = [client.decode("/slave/status", p) for _, p in by.get("/slave/status", [])]
    assert all(s.status[0].name == "pneu_slave" for s in status)
    # decimated to the display rate (50 Hz): a 500 Hz stream arrives about every 20 ms, never faster than 10 ms
    times = [t for t, _ in by["/master/state"]]
    assert all(b - a >= 10_000_000 for a, b in zip(times, times[1:]))


def test_a_bag_plays_from_its_start_for_a_client_that_comes_late(bag: Path) -> None:
    """Without --loop, the playback waits for the first subscription (and says so): the first state a client
    gets is the bag's first, however late it connects."""
    from pneu_msgs_py.bag import read_arrays

    port = _free_port()
    server = subprocess.Popen([sys.executable, "-m", "pneu_sim.live", str(bag), "--port", str(port),
                               "--display-rate", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert "serving" in server.stderr.readline()
        assert "the playback starts at its first subscription" in server.stderr.readline()
        client = FoxgloveClient(f"ws://127.0.0.1:{port}")
        client.read_until_advertised(["/master/state"])
        client.subscribe(["/master/state"])
        got = client.receive(20, timeout_s=30)
        client.close()
        assert server.stderr.readline().startswith("playing ")
    finally:
        server.terminate()
        server.wait(10)
    first = client.decode("/master/state", got[0][2])
    stamps = read_arrays(bag, ["/master/state"])["/master/state"].stamp_ns
    assert first.header.stamp.sec * 1_000_000_000 + first.header.stamp.nanosec == int(min(stamps))


@pytest.mark.parametrize("args, needle", [(["--port", "x"], "--port"), (["--display-rate", "-1"], "--display-rate"),
                                          (["--rate", "2"], "--rate"), (["--now"], "--now"),
                                          (["/nonexistent"], "not a rosbag2")])
def test_bad_arguments(args: list[str], needle: str) -> None:
    res = subprocess.run([sys.executable, "-m", "pneu_sim.live", *args], capture_output=True, text=True, timeout=30)
    assert res.returncode == 2 and needle in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_decimator_keeps_the_latest_per_period_and_every_event() -> None:
    d = Decimator(50.0, events={"/slave/status"})
    for k in range(10):  # 10 samples 2 ms apart, and a status
        d.offer("/master/state", bytes([k]), k * 2_000_000)
    d.offer("/slave/status", b"s", 5_000_000)
    first = d.emit(18_000_000)
    assert first == [("/slave/status", b"s", 5_000_000, 5_000_000), ("/master/state", bytes([9]), 18_000_000,
                                                                       18_000_000)]
    d.offer("/master/state", b"x", 20_000_000)
    assert d.emit(25_000_000) == []  # the next display period starts at 38 ms
    assert d.emit(38_000_000)[0][1] == b"x"
    every = Decimator(0.0)
    every.offer("/master/state", b"a", 1)
    every.offer("/master/state", b"b", 2)
    assert [x[1] for x in every.emit(3)] == [b"a", b"b"]


def test_layout_names_only_what_the_live_view_serves() -> None:
    """Every message path of the shipped Foxglove layout starts with a topic that pneu_sim.tools.live serves."""
    import json

    from pneu_msgs_py import topics as T
    from pneu_sim.tools.live import DELAY_TOPICS, LAYOUT

    layout = json.loads(LAYOUT.read_text())
    served = set(T.TOPICS) | set(DELAY_TOPICS.values())
    paths = []
    for cfg in layout["configById"].values():
        paths += [p["value"] for p in cfg.get("paths", [])] + ([cfg["topicPath"]] if "topicPath" in cfg else [])
    assert paths and all(p.split(".")[0] in served for p in paths), paths

    def panels(node):
        return [node] if isinstance(node, str) else panels(node["first"]) + panels(node["second"])

    assert sorted(panels(layout["layout"])) == sorted(layout["configById"])
