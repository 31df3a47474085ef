"""A stock rclpy node (tests/pneu_graph/stock_node.py, not project code) joins an orchestrated run."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

STOCK = Path(__file__).with_name("stock_node.py")


def test_stock_node_sees_the_graph_and_changes_the_delay(tmp_path: Path) -> None:
    from pneu_sim.tools.orchestrate import free_domain

    domain = free_domain()
    # the watcher as a user runs one: ROS 2's LOCALHOST range (shared memory and UDP); the graph's nodes
    # have the orchestrator's profile (UDP only), so the two meet over UDP on loopback
    env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    watcher = subprocess.Popen([sys.executable, str(STOCK), "--set-delay", "0.05", "--timeout", "60"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        run = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "free", "0.1", "--domain-id",
                              str(domain), "--duration", "10", "--out", str(tmp_path / "bag"), "--json"],
                             capture_output=True, text=True, timeout=180, env=dict(os.environ))
        out, err = watcher.communicate(timeout=60)
    finally:
        if watcher.poll() is None:
            watcher.kill()
            watcher.wait()
    assert run.returncode == 0, run.stderr[-2000:]
    assert watcher.returncode == 0, err[-2000:]
    seen = json.loads(out.strip().splitlines()[-1])
    assert {"pneu_master", "pneu_slave", "pneu_channel"} <= set(seen["nodes"])
    assert seen["master_state"] > 100 and seen["master_names"] == ["master"]
    assert seen["set"] == {"successful": True, "reason": ""}
    assert seen["delay_before_ms"] == pytest.approx(100.0, abs=5.0)
    assert seen["delay_after_ms"] == pytest.approx(50.0, abs=5.0)
    # the run went on undisturbed: every message the nodes published is in the bag
    result = json.loads(run.stdout)
    assert all(c["published"] == c["recorded"] for c in result["counts"].values())
    assert result["nodes"]["pneu_channel"]["delay_s"] == 0.05  # the channel's final status
