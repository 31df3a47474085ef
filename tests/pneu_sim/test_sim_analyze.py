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
    from pneu_msgs_py import cdr
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.bag import BagWriter

    with BagWriter(tmp_path / "partial", [T.MASTER_STATE, T.SLAVE_CONTACT]) as bag:
        bag.write(T.MASTER_STATE, 0, cdr.serialize_joint_state(0, "master", 0.0, 0.0, 0.0))
        bag.write(T.SLAVE_CONTACT, 0, cdr.serialize_bool(False))
    res = _analyze(str(tmp_path / "partial"))
    assert res.returncode == 2 and "lacks topics /slave/state" in res.stderr


def test_a_ring_only_in_contact_is_not_stable(tmp_path: Path) -> None:
    """A bag whose slave carries a sustained 0.1 mm, 28 Hz ring only while in contact (3-6 s of 9 s), with
    the rig's position noise and 16-bit quantization on both sides: ``analyze`` calls the run oscillating,
    its contact phase at 28 Hz, and free motion and the end stable."""
    import numpy as np

    from pneu_msgs_py import cdr
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.bag import BagWriter

    rng = np.random.default_rng(7)
    t = np.arange(0.0, 9.0, 0.002)
    contact = (t >= 3.0) & (t < 6.0)
    motion = 0.05 + 0.015 * (1.0 - np.cos(2 * np.pi * 0.15 * t))
    q = 0.1 / 2 ** 16

    def sensed(x: np.ndarray) -> np.ndarray:
        return np.round((x + rng.normal(0.0, 2.5e-6, x.size)) / q) * q

    y_s = sensed(motion + np.where(contact, 1e-4 * np.sin(2 * np.pi * 28.0 * t), 0.0))
    y_m = sensed(motion)
    f = np.where(contact, 5.0, 0.0)
    with BagWriter(tmp_path / "ring", [T.MASTER_STATE, T.SLAVE_STATE, T.SLAVE_CONTACT]) as bag:
        for i, ti in enumerate(t):
            ns = int(round(ti * 1e9))
            bag.write(T.MASTER_STATE, ns, cdr.serialize_joint_state(ns, "master", float(y_m[i]), 0.0, float(f[i])))
            bag.write(T.SLAVE_STATE, ns, cdr.serialize_joint_state(ns, "slave", float(y_s[i]), 0.0, float(f[i])))
            bag.write(T.SLAVE_CONTACT, ns, cdr.serialize_bool(bool(contact[i])))
    res = _analyze(str(tmp_path / "ring"), "--json")
    assert res.returncode == 0, res.stderr
    st = json.loads(res.stdout)["stability"]
    assert st["verdict"] == "oscillating" and st["sustained"] is True and st["phase"] == "contact", st
    c = st["phases"]["contact"]
    assert c["signal"] == "slave.position" and abs(c["frequency_Hz"] - 28.0) < 0.1
    assert abs(c["amplitude"] - 1e-4) < 5e-6
    assert st["phases"]["free"]["verdict"] == "stable" and st["phases"]["end"]["verdict"] == "stable", st
