"""The in-process simulator and the bag writer need no middleware: they run where rclpy cannot be imported."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

BLOCK = """
import sys
class _NoRos:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('rclpy', 'rcl_interfaces', 'rmw', 'sensor_msgs', 'std_msgs'):
            raise ImportError(f'{name} blocked by the test')
        return None
sys.meta_path.insert(0, _NoRos())
import runpy
sys.argv = ['pneu_sim.simulate'] + sys.argv[1:]
runpy.run_module('pneu_sim.simulate', run_name='__main__')
"""


def test_simulate_with_a_bag_without_rclpy(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    res = subprocess.run([sys.executable, "-c", BLOCK, "stiff", "0.1", "--duration", "1", "--out", str(bag)],
                         capture_output=True, text=True, timeout=120, env=dict(os.environ))
    assert res.returncode == 0, res.stderr[-2000:]
    assert (bag / "metadata.yaml").is_file() and "free-motion tracking" in res.stdout
    assert "rclpy" not in res.stderr
