"""The rig on the graph (issue 11): the nodes take the plant, hose and architecture parameters, and a
``stiff 0.1 --plant rig --arch tdpa`` run agrees with the in-process one within the graph tolerances."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from test_graph_runs import TOLERANCES, assert_phases_agree

ARGS = ["stiff", "0.1", "--plant", "rig", "--arch", "tdpa", "--hose", "5", "--gains", "exp", "--duration", "8"]


def test_rig_with_tdpa_on_the_graph_agrees_with_in_process(tmp_path: Path) -> None:
    from pneu_msgs_py.bag import BagReader

    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", *ARGS, "--out", str(tmp_path / "bag"),
                          "--json"], capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stderr[-2000:]
    g = json.loads(res.stdout)
    sim = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", *ARGS, "--no-bag", "--json"],
                         capture_output=True, text=True, check=True, timeout=240)
    s = json.loads(sim.stdout)
    for key, (atol, rtol) in TOLERANCES.items():
        assert abs(g[key] - s[key]) <= atol + rtol * abs(s[key]), (key, g[key], s[key])
    assert_phases_agree(g["stability"], s["stability"])
    assert all(c["published"] == c["recorded"] for c in g["counts"].values())
    # the scenario reached the nodes: tdpa's two-joint samples in the bag, the rig in the recorded scenario
    _, _, first = next(iter(BagReader(tmp_path / "bag").messages(["/master/state"])))
    assert list(first.name) == ["master", "master_energy"]
    assert "plant: rig" in next(iter(BagReader(tmp_path / "bag").messages(["/scenario"])))[2].data
