"""``python -m pneu_sim.analyze``: the run's own figures from its bag, errors that name what is missing."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest


def _analyze(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pneu_sim.analyze", *args], capture_output=True, text=True)


def test_analyze_gives_what_simulate_printed(tmp_path: Path) -> None:
    sim = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "soft", "0.01", "--jitter", "0.001",
                          "--duration", "3", "--json", "--out", str(tmp_path / "b")], capture_output=True, text=True)
    assert sim.returncode == 0, sim.stderr
    res = _analyze(str(tmp_path / "b"), "--json", "--plot", str(tmp_path / "fig.png"))
    assert res.returncode == 0, res.stderr
    printed, analysed = json.loads(sim.stdout), json.loads(res.stdout)
    assert set(printed) - {"scenario"} == set(analysed)
    for key in analysed:
        assert analysed[key] == printed[key], key
    png = (tmp_path / "fig.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


def test_analyze_summary_text(tmp_path: Path) -> None:
    subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "free", "0", "--duration", "1", "--quiet",
                    "--out", str(tmp_path / "b")], check=True, capture_output=True)
    res = _analyze(str(tmp_path / "b"))
    assert res.returncode == 0 and "free-motion tracking" in res.stdout and "stability" in res.stdout


@pytest.mark.parametrize("make, needle", [
    (lambda p: p.mkdir(), "not a rosbag2 directory"),
    (lambda p: None, "not a rosbag2 directory"),
])
def test_analyze_not_a_bag(tmp_path: Path, make, needle: str) -> None:
    make(tmp_path / "x")
    res = _analyze(str(tmp_path / "x"))
    assert res.returncode == 2 and needle in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_analyze_names_missing_topics(tmp_path: Path) -> None:
    from pneu_msgs_py import cdr, topics as T
    from pneu_msgs_py.bag import BagWriter

    with BagWriter(tmp_path / "partial", [T.MASTER_STATE, T.SLAVE_CONTACT]) as bag:
        bag.write(T.MASTER_STATE, 0, cdr.serialize_joint_state(0, "master", 0.0, 0.0, 0.0))
        bag.write(T.SLAVE_CONTACT, 0, cdr.serialize_bool(False))
    res = _analyze(str(tmp_path / "partial"))
    assert res.returncode == 2 and "lacks topics /slave/state" in res.stderr
