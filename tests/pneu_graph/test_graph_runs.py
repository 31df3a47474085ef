"""The graph's runs: rates, bags readable without our code, agreement with the in-process simulator."""
from __future__ import annotations

import numpy as np
import pytest
from graph_scenarios import SCENARIOS

# The graph is asynchronous: the other side's sample reaches a controller 0-2 ms
# later than in the in-process simulator and loops wake with jitter. The contact
# phase at 500 Hz chatters (docs/reproducing-the-paper.md): its peaks scatter from run to run (soft 0:
# 5.7-10.2 N over five graph runs, 5.7 N in process), so contact is compared by
# its mean force, and peaks only against a loose bound.
TOLERANCES = {
    "first_contact_s": (0.03, 0.0),          # absolute s, relative
    "free_tracking_rms_mm": (0.05, 0.25),
    "free_force_peak_N": (0.15, 0.25),
    "contact_force_mean_N": (1.0, 0.25),
}


SUSTAINED = ("oscillating", "diverged")


def assert_phases_agree(g: dict, s: dict) -> None:
    """The graph's stability verdict, phase by phase, against the in-process one.

    Nothing diverges on the graph; a phase stable in process is not sustained on the graph (the graph's
    timing does not make an oscillation of its own); a phase with a sustained periodic mode in process
    still oscillates on the graph (``settling`` or ``oscillating``: the graph's timing may shift which of
    the mode's harmonics dominates, 4.8 or 9.8 Hz for stiff 0.1 s). A phase ``settling`` in process, or
    sustained only as irregular motion (a bounce, the passivity controller's chatter: both set by
    sub-period timing), may go either way."""
    assert g["verdict"] != "diverged", g
    for name, sp in s["phases"].items():
        gp = g["phases"][name]
        if sp["verdict"] in SUSTAINED and sp["kind"] == "periodic":
            assert gp["verdict"] in ("settling", "oscillating"), (name, gp, sp)
        elif sp["verdict"] == "stable":
            assert gp["verdict"] not in SUSTAINED, (name, gp, sp)


@pytest.mark.parametrize("scenario", SCENARIOS, ids=["_".join(s) for s in SCENARIOS])
def test_graph_agrees_with_in_process(graph_runs, scenario) -> None:
    run = graph_runs[scenario]
    g, s = run["graph"], run["sim"]
    for key, (atol, rtol) in TOLERANCES.items():
        assert abs(g[key] - s[key]) <= atol + rtol * abs(s[key]), (key, g[key], s[key])
    assert_phases_agree(g["stability"], s["stability"])
    assert g["contact_force_rms_N"] < 2.0 * s["contact_force_rms_N"] + 1.0
    for key in ("contact_force_peak_N", "operator_force_peak_N"):
        assert g[key] < 2.5 * s[key] + 5.0, (key, g[key], s[key])


@pytest.mark.parametrize("scenario", SCENARIOS, ids=["_".join(s) for s in SCENARIOS])
def test_state_topics_at_500_hz(graph_runs, scenario) -> None:
    from pneu_msgs_py.bag import read_arrays

    arrays = read_arrays(graph_runs[scenario]["bag"], ["/master/state", "/slave/state"])
    for topic, a in arrays.items():
        stamps = np.sort(a.stamp_ns)
        rate = (stamps.size - 1) / ((stamps[-1] - stamps[0]) / 1e9)
        assert abs(rate - 500.0) <= 5.0, (topic, rate)
        assert stamps.size >= 4990


def test_experienced_delay_matches_request(graph_runs) -> None:
    for (_env, delay), run in graph_runs.items():
        d = run["graph"]["delay_ms"]["master_to_slave"]
        assert d["p50"] == pytest.approx(float(delay) * 1e3, abs=2.0)
        assert d["p50"] >= float(delay) * 1e3


@pytest.mark.parametrize("scenario", SCENARIOS, ids=["_".join(s) for s in SCENARIOS])
def test_delay_figures_are_what_the_nodes_experienced(graph_runs, scenario) -> None:
    """``delay_ms`` is each receiving node's own figure (from its last status in the bag), the same as the
    node's report to the orchestrator; the recorder's comes apart, as ``recorded_delay_ms``, and is later."""
    g = graph_runs[scenario]["graph"]
    assert g["delay_source"] == "nodes"
    for direction, node in (("master_to_slave", "pneu_slave"), ("slave_to_master", "pneu_master")):
        mine, told, rec = g["delay_ms"][direction], g["nodes"][node], g["recorded_delay_ms"][direction]
        for fig in ("mean", "p50", "p99", "max"):
            assert mine[fig] == told[f"delay_{fig}_ms"], (direction, fig)
        assert mine["count"] == told["delay_samples"] > 4900
        # bounds that hold for any host's noise: the channel releases nothing before its delay, and at most
        # 1 % of the samples lie above the p99 (binned to the microsecond), none above the max
        delay_ms = float(scenario[1]) * 1e3
        assert delay_ms <= mine["p50"] <= mine["p99"] <= mine["max"], (direction, mine)
        assert delay_ms <= mine["mean"] <= mine["p99"] + 0.001 + 0.01 * (mine["max"] - mine["p99"]), (direction, mine)
        # the recorder takes every sample too (nothing lost), a little later than the node did
        assert rec["count"] >= mine["count"] - 5 and rec["p50"] >= mine["p50"] - 0.01, (direction, rec, mine)


def test_nothing_lost_on_loopback(graph_runs) -> None:
    import warnings

    for run in graph_runs.values():
        for topic, c in run["graph"]["counts"].items():
            assert c["recorded"] == c["published"], topic
        assert not run["graph"]["nodes"]["pneu_recorder"].get("lost"), run["graph"]["nodes"]["pneu_recorder"]
        for name, tail in run["graph"]["stuck_at_exit"].items():  # handled (killed after its run), but shown
            warnings.warn(f"{name} did not exit after its run: " + " | ".join(tail), stacklevel=2)


def test_bag_readable_by_mcap_ros2(graph_runs) -> None:
    """Independent of our reader: mcap + mcap-ros2-support decode the JointState stream."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag = graph_runs[("stiff", "0.1")]["bag"]
    (mcap_file,) = bag.glob("*.mcap")
    n = 0
    with open(mcap_file, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, _channel, _message, ros_msg in reader.iter_decoded_messages(topics=["/master/state"]):
            assert schema.name == "sensor_msgs/msg/JointState"
            assert list(ros_msg.name) == ["master"] and 0.0 <= ros_msg.position[0] <= 0.1
            n += 1
    assert n >= 4990


def test_bag_readable_by_rosbags(graph_runs) -> None:
    from rosbags.highlevel import AnyReader

    bag = graph_runs[("soft", "0")]["bag"]
    with AnyReader([bag]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        assert topics["/slave/contact"] == "std_msgs/msg/Bool"
        conns = [c for c in reader.connections if c.topic == "/scenario"]
        (_, _, raw), = list(reader.messages(connections=conns))
        text = reader.deserialize(raw, "std_msgs/msg/String").data
        assert "environment: soft" in text


def test_analyze_gives_what_orchestrate_printed(graph_runs) -> None:
    import json
    import subprocess
    import sys

    run = graph_runs[("stiff", "0.1")]
    res = subprocess.run([sys.executable, "-m", "pneu_sim.analyze", str(run["bag"]), "--json"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    analysed, printed = json.loads(res.stdout), run["graph"]
    assert set(printed) - {"scenario", "domain_id", "nodes", "session", "died", "stuck_at_exit"} == set(analysed)
    for key in analysed:
        assert analysed[key] == printed[key], key


def test_recorder_status_counts_what_the_bag_holds(graph_runs) -> None:
    """``/recorder/status`` (1 Hz, and ``stopped`` at the end) counts what went into the bag and what was lost."""
    from rosbags.highlevel import AnyReader

    bag = graph_runs[("stiff", "0.1")]["bag"]
    with AnyReader([bag]) as reader:
        total = sum(c.msgcount for c in reader.connections)
        conns = [c for c in reader.connections if c.topic == "/recorder/status"]
        statuses = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=conns)]
    assert len(statuses) >= 10  # a 10 s run at 1 Hz, and the last one
    modes = [s.status[0].message for s in statuses]
    assert set(modes[:-1]) == {"recording"} and modes[-1] == "stopped", modes
    last = {kv.key: kv.value for kv in statuses[-1].status[0].values}
    assert int(last["recorded_total"]) == total - 1  # all but this last status itself
    # nothing lost: OK while recording; STALE once stopped (the figures no longer change)
    assert last["lost_total"] == "0" and {s.status[0].level for s in statuses[:-1]} == {0}
    assert statuses[-1].status[0].level == 3
    recorded = [int({kv.key: kv.value for kv in s.status[0].values}["recorded_total"]) for s in statuses]
    assert recorded == sorted(recorded) and recorded[0] < recorded[-1]
