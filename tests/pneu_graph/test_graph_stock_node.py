"""A stock rclpy node (tests/pneu_graph/stock_node.py, not project code) joins an orchestrated run."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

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
    # the delay seen on the relayed topic is the channel's plus the transport's: at least the set delay
    # (less 5 ms, the channel's 2 ms period and the clocks' read), and at most 5 ms more than the set
    # delay plus two transport hops (master -> channel -> watcher), each taken as the latency measured in
    # the same run on /master/state, one hop that no channel delays (a loaded or pinned machine adds its
    # scheduling wait to every hop alike)
    for key, set_ms in (("before", 100.0), ("after", 50.0)):
        delay_ms, floor_ms = seen[f"delay_{key}_ms"], seen[f"floor_{key}_ms"]
        assert set_ms - 5.0 <= delay_ms <= set_ms + 5.0 + 2.0 * floor_ms, (key, delay_ms, floor_ms)
    # the run went on undisturbed: every message the nodes published is in the bag
    result = json.loads(run.stdout)
    assert all(c["published"] == c["recorded"] for c in result["counts"].values())
    assert result["nodes"]["pneu_channel"]["delay_s"] == 0.05  # the channel's final status
