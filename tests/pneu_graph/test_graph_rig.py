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
    """``params/`` with the fingertip grip (rig_study.FINGERTIP) pressing slowly and holding: the intended
    motion ``y0 + A (1 - cos(2 pi f t))`` at f = 0.025 Hz peaks at 20 s (3 N) and recedes only a little by
    25 s, so the slave reaches the soft obstacle at about 11 s and stays on it to the end."""
    import shutil

    import yaml

    from pneu_sim.model.params import params_dir
    from pneu_sim.studies.rig_study import FINGERTIP

    d = tmp_path / "params"
    shutil.copytree(params_dir(), d)
    doc = yaml.safe_load((d / "hand.yaml").read_text())
    hand = doc["/**"]["ros__parameters"]["hand"]
    hand.update(FINGERTIP, amplitude_m=0.0325, frequency_Hz=0.025, cycles=0.0)
    (d / "hand.yaml").write_text(yaml.safe_dump(doc))
    return d


def test_fingertip_pressed_on_the_obstacle_tdpa_er_on_the_graph_as_in_process(tmp_path: Path) -> None:
    """The fingertip grip, soft obstacle, 5 m hoses, 0.1 s (the case 4ch cannot hold when held on the obstacle
    from the start: test_sim_tdpa), pressed slowly and held for 14 s, the only form the graph runs: tdpa-er's
    contact holds on the graph as in process.  In this form 4ch holds too with the
    hoses' frequency-dependent losses (its 2.5 Hz, 4.8 kPa oscillation appears at 0.2 s, where tdpa-er is only
    marginally better on the graph: a 1.3 kPa pressure ring in one run), so the contrast is the held runs'."""
    params = _fingertip_params(tmp_path)
    args = ["soft", "0.1", "--plant", "rig", "--hose", "5", "--gains", "exp", "--duration", "25",
            "--params-dir", str(params)]

    def simulate(arch: str) -> dict:
        r = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", *args, "--arch", arch, "--no-bag", "--json"],
                           capture_output=True, text=True, check=True, timeout=240)
        return json.loads(r.stdout)

    def held(phase: dict) -> bool:
        """No growing or sustained mode: stable, settling, or only an irregular motion under 0.1 mm (the
        passivity controller's chatter as it dissipates: 64 um on the graph, 65 um with tdpa in process)."""
        return phase["verdict"] in ("stable", "settling") or (
            phase["kind"] == "irregular" and phase["signal"].endswith(".position") and phase["amplitude"] < 1e-4)

    sims = {arch: simulate(arch) for arch in ("4ch", "tdpa-er")}
    for arch in ("4ch", "tdpa-er"):
        assert held(sims[arch]["stability"]["phases"]["contact"]), (arch, sims[arch]["stability"])
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", *args, "--arch", "tdpa-er",
                          "--out", str(tmp_path / "bag"), "--json"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    g = json.loads(res.stdout)
    assert g["first_contact_s"] is not None and g["contact_fraction"] > 0.4
    assert held(g["stability"]["phases"]["contact"]), g["stability"]
    # The other phases are not compared here: the free approach rings at 2 Hz with every architecture (a mode
    # no port books, docs/model-and-control.md) and the short end after the slow press carries a 1.8 Hz ripple
    # of up to 0.07 mm in some graph runs only: with these slow modes the graph's timing decides the verdict.
    assert all(c["published"] == c["recorded"] for c in g["counts"].values())
