"""The rig on the graph: the nodes take the plant, hose and architecture parameters, and a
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


def _fingertip_params(tmp_path: Path) -> Path:
    """``params/`` with the fingertip grip (rig_study.FINGERTIP: 200 N/m, 2 N s/m, 10 g) instead of Eq. (17)'s hand."""
    import shutil

    import yaml

    from pneu_sim.model.params import params_dir
    from pneu_sim.studies.rig_study import FINGERTIP

    d = tmp_path / "params"
    shutil.copytree(params_dir(), d)
    doc = yaml.safe_load((d / "hand.yaml").read_text())
    doc["/**"]["ros__parameters"]["hand"].update(FINGERTIP)
    (d / "hand.yaml").write_text(yaml.safe_dump(doc))
    return d


def test_fingertip_held_on_the_obstacle_4ch_oscillates_and_tdpa_holds_on_the_graph_as_in_process(
        tmp_path: Path) -> None:
    """The fingertip grip, soft obstacle, 5 m hoses, 0.13 s (past the grip's margin,
    ``rig_study.FINGERTIP_FAILURE_DELAY_S``), the hand pressing from rest 5 mm before the obstacle and holding
    (``--motion press-hold``, the stability study's held-contact run, 9.56 s = 8 s + 12 T_d): 4ch ``oscillating``
    in contact, tdpa and tdpa-er not sustained (``stable`` or ``settling``), on the graph as in process."""
    from pneu_sim.studies.rig_study import FINGERTIP_FAILURE_DELAY_S

    params = _fingertip_params(tmp_path)
    d = FINGERTIP_FAILURE_DELAY_S
    args = ["soft", f"{d:g}", "--plant", "rig", "--hose", "5", "--gains", "exp", "--motion", "press-hold",
            "--duration", f"{8.0 + 12 * d:g}", "--params-dir", str(params)]
    want = {"4ch": ("oscillating",), "tdpa": ("stable", "settling"), "tdpa-er": ("stable", "settling")}
    for arch, verdict in want.items():
        r = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", *args, "--arch", arch, "--no-bag", "--json"],
                           capture_output=True, text=True, check=True, timeout=240)
        s = json.loads(r.stdout)["stability"]
        assert s["phases"]["contact"]["verdict"] in verdict, (arch, "in process", s)
        res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", *args, "--arch", arch,
                              "--out", str(tmp_path / f"bag_{arch}"), "--json"], capture_output=True, text=True,
                             timeout=300)
        assert res.returncode == 0, res.stderr[-2000:]
        g = json.loads(res.stdout)
        print(arch, "graph", json.dumps(g["stability"]["phases"]["contact"]), "in process",
              json.dumps(s["phases"]["contact"]))
        assert g["stability"]["phases"]["contact"]["verdict"] in verdict, (arch, "on the graph", g["stability"])
        assert g["first_contact_s"] is not None and g["contact_fraction"] > 0.8, g
        assert all(c["published"] == c["recorded"] for c in g["counts"].values())
