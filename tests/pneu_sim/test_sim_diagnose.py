"""``rig_study --diagnose BAG``: a simulated bag of each mechanism of the table gets its name.

Each bag is a simulator run made to show one mechanism, by a setting that is known to give it
(the report's stability and rig sections measured them):

* sampling chatter: the paper's plant and simulation gains on the stiff obstacle, 0 s (250 Hz);
* hose ring: the same with 5 m of hose on both sides (the first ring, 27 Hz), and on the slave
  only (the MRI installation: the hose's third standing wave, 91 Hz, as the linear model predicts);
* delayed loop: the rig with a light fingertip grip, the soft obstacle, 0.1 s, 5 m on the slave
  (near 1 / (4 T_d) = 2.5 Hz);
* stick-slip: the rig with ten times its friction and a breakaway three times its Coulomb force,
  the operator moving slowly in free space until the run ends.

A stable run has nothing to diagnose; bad input is one line and exit 2.
"""
from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from pneu_sim.analysis.diagnose import (
    DELAY_BAND,
    HOSE_BAND,
    SOUND_SPEED_M_PER_S,
    delay_band_Hz,
    hose_band_Hz,
    hose_mode,
    modes,
)
from pneu_sim.model.params import params_dir
from pneu_sim.studies import rig_study, simulate


def _edit(path: Path, pattern: str, value: str) -> None:
    text = path.read_text()
    new, n = re.subn(pattern, value, text, count=1)
    assert n == 1, pattern
    path.write_text(new)


@pytest.fixture(scope="module")
def bags(tmp_path_factory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("mechanisms")
    finger = base / "p_finger"
    shutil.copytree(params_dir(), finger)
    for key, value in (("stiffness_N_per_m", "200.0"), ("damping_Ns_per_m", "2.0"), ("mass_kg", "0.01")):
        _edit(finger / "hand.yaml", rf"{key}: [0-9.e+-]+", f"{key}: {value}")
    stick = base / "p_stick"
    shutil.copytree(params_dir(), stick)
    _edit(stick / "rig.yaml", r"coulomb_N: [0-9.e+-]+", "coulomb_N: 3.0")
    _edit(stick / "rig.yaml", r"breakaway_N: [0-9.e+-]+", "breakaway_N: 9.0")
    for key, value in (("amplitude_m", "0.02"), ("frequency_Hz", "0.05"), ("cycles", "10.0")):
        _edit(stick / "hand.yaml", rf"{key}: [0-9.e+-]+", f"{key}: {value}")
    runs = {"sampling-chatter": ["stiff", "0"],
            "hose-ring": ["stiff", "0", "--hose", "5"],
            "hose-ring-slave": ["stiff", "0", "--hose-slave", "5"],
            "delayed-loop": ["soft", "0.1", "--plant", "rig", "--gains", "exp", "--hose-slave", "5",
                             "--params-dir", str(finger)],
            "stick-slip": ["free", "0", "--plant", "rig", "--gains", "exp", "--duration", "8",
                           "--params-dir", str(stick)],
            "stable": ["stiff", "0", "--gains", "exp"]}
    out = {}
    for name, args in runs.items():
        bag = base / name
        assert simulate.command([*args, "--out", str(bag), "--quiet"]) == 0
        out[name] = bag
    return out


def _diagnose(capsys, bag: Path, *args: str) -> dict:
    capsys.readouterr()
    assert rig_study.command(["--diagnose", str(bag), "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_sampling_chatter(bags, capsys) -> None:
    d = _diagnose(capsys, bags["sampling-chatter"])
    assert d["mechanism"] == "sampling-chatter", d["why"]
    assert d["frequency_Hz"] == pytest.approx(250.0, rel=0.02)
    assert any(c.endswith(".valve") for c in d["carriers"])


def test_hose_ring(bags, capsys) -> None:
    d = _diagnose(capsys, bags["hose-ring"], "--hose", "5")
    assert d["mechanism"] == "hose-ring", d["why"]
    lo, hi = hose_band_Hz(5.0)
    assert lo <= d["frequency_Hz"] <= hi and hose_mode(d["frequency_Hz"], 5.0) == 1
    assert any(c.startswith("slave.pressure") for c in d["carriers"])
    # Told the hoses are 1 m long (first ring 86-189 Hz), the 27 Hz ring is below their quarter wave: not theirs.
    assert _diagnose(capsys, bags["hose-ring"], "--hose", "1")["mechanism"] != "hose-ring"


def test_hose_ring_on_the_slave_only(model, bags, capsys) -> None:
    from pneu_sim.model.rig import HoseLengths
    from pneu_sim.studies.stability import dominant_mode

    d = _diagnose(capsys, bags["hose-ring-slave"], "--hose-slave", "5")
    assert d["mechanism"] == "hose-ring", d["why"]
    assert d["side"] == "slave" and any(c.startswith("slave.pressure") for c in d["carriers"])
    # The independent check that it is the hose's: the linear model with that hose predicts this mode
    # unstable (93.1 Hz) and within 5 % of the observed frequency.
    pred = dominant_mode(model, "stiff", "sim", "4ch", 0.0, plant="paper", hose_m=HoseLengths(0.0, 5.0))
    assert pred["predicted"] == "unstable"
    assert d["frequency_Hz"] == pytest.approx(pred["mode_Hz"], rel=0.05)
    assert hose_mode(d["frequency_Hz"], 5.0) == 0  # above the first ring: a higher standing wave
    assert "higher standing wave" in d["why"]


def test_delayed_loop_mode(bags, capsys) -> None:
    d = _diagnose(capsys, bags["delayed-loop"], "--hose-slave", "5")
    assert d["mechanism"] == "delayed-loop", d["why"]
    assert d["delay_s"] == pytest.approx(0.1, abs=1e-3)  # from the bag's channel samples
    lo, hi = delay_band_Hz(0.1)
    assert lo <= d["frequency_Hz"] <= hi
    assert any(c.startswith("master.") for c in d["carriers"]) and any(c.startswith("slave.") for c in d["carriers"])
    # Told the delay was 1 s (band 0.125-0.375 Hz), the 2.5 Hz mode is not the delayed loop's.
    assert _diagnose(capsys, bags["delayed-loop"], "--hose-slave", "5", "--delay", "1")["mechanism"] != "delayed-loop"


def test_stick_slip(bags, capsys) -> None:
    d = _diagnose(capsys, bags["stick-slip"])
    assert d["mechanism"] == "stick-slip", d["why"]
    assert d["side"] == "slave"


def test_a_stable_run_has_nothing_to_diagnose(bags, capsys) -> None:
    d = _diagnose(capsys, bags["stable"])
    assert d["mechanism"] is None and d["stability_verdict"] == "stable"
    capsys.readouterr()
    assert rig_study.command(["--diagnose", str(bags["stable"])]) == 0
    assert "no oscillation" in capsys.readouterr().out


@pytest.mark.parametrize("args, key", [(["--diagnose", "/nonexistent/bag"], "/nonexistent/bag"),
                                       (["--hose-slave", "-1"], "--hose-slave"),
                                       (["--delay", "nan"], "--delay")])
def test_bad_input_is_one_line(bags, capsys, args, key) -> None:
    argv = args if args[0] == "--diagnose" else ["--diagnose", str(bags["stable"]), *args]
    with pytest.raises(SystemExit) as exc:
        rig_study.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err


def test_bands_are_the_documented_ones() -> None:
    # c = 343 m/s: a 5 m hose's half wave 34.3 Hz; the band from the quarter wave to 1.1 x the half wave.
    assert SOUND_SPEED_M_PER_S == pytest.approx(343.2, abs=0.2)
    assert hose_band_Hz(5.0) == pytest.approx((SOUND_SPEED_M_PER_S / 20.0, 1.1 * SOUND_SPEED_M_PER_S / 10.0))
    assert HOSE_BAND == (0.25, 0.55) and DELAY_BAND == (0.5, 1.5)
    assert delay_band_Hz(0.1) == pytest.approx((1.25, 3.75))


def test_modes_group_by_frequency_and_rank_sustained_first() -> None:
    def o(verdict, f, snr, kind="periodic"):
        return {"verdict": verdict, "kind": kind, "frequency_Hz": f, "amplitude": 1.0, "unit": "m", "snr": snr,
                "growth_per_s": 0.0}

    st = {"phases": {
        "free": {"end_s": 1.5, "oscillations": {"slave.position": o("settling", 3.0, 50.0),
                                                "slave.force": o("settling", 3.1, 40.0)}},
        "contact": {"end_s": 4.0, "oscillations": {"master.valve": o("oscillating", 27.0, 9.0),
                                                   "slave.pressure_p": o("oscillating", 26.5, 8.0),
                                                   "slave.position": o("oscillating", None, 30.0, "irregular")}}}}
    found = modes(st)
    assert [(m["phase"], m["frequency_Hz"] is None, m["verdict"]) for m in found] == [
        ("contact", False, "oscillating"), ("contact", True, "oscillating"), ("free", False, "settling")]
    assert sorted(found[0]["carriers"]) == ["master.valve", "slave.pressure_p"]
    assert np.isclose(found[0]["frequency_Hz"], 27.0)


def _fake_run(f_Hz: float, seconds: float = 4.0):
    """Both sides moving at ``f_Hz`` (positions, velocities), 500 Hz stamps: what diagnose() reads of a run."""
    from types import SimpleNamespace

    t = np.arange(int(seconds * 500)) / 500.0
    y = 0.05 + 1e-4 * np.sin(2 * np.pi * f_Hz * t)
    v = 2 * np.pi * f_Hz * 1e-4 * np.cos(2 * np.pi * f_Hz * t)
    side = SimpleNamespace(stamp_ns=(t * 1e9).astype(np.int64), position_m=y, velocity_m_per_s=v)
    return SimpleNamespace(master=side, slave=side)


def _stability(f_Hz: float, snr: dict[str, float]) -> dict:
    osc = {name: {"verdict": "oscillating", "kind": "periodic", "frequency_Hz": f_Hz, "amplitude": 1.0, "unit": "Pa",
                  "snr": v, "growth_per_s": 0.0} for name, v in snr.items()}
    return {"verdict": "oscillating", "phases": {"contact": {"end_s": 3.9, "verdict": "oscillating",
                                                             "oscillations": osc}}}


def test_a_mode_above_the_first_ring_is_the_hose_s_only_where_nothing_else_fits_and_its_side_carries_it() -> None:
    from pneu_sim.analysis.diagnose import diagnose

    both = {"master.position": 10.0, "master.pressure_p": 20.0, "slave.position": 10.0, "slave.pressure_p": 20.0}
    run = _fake_run(50.0)
    hoses = {"master": 5.0, "slave": 5.0}
    # 50 Hz with 5 m hoses on both sides and 5 ms of delay (band 25-75 Hz): the delayed loop, not a hose wave.
    d = diagnose(run, _stability(50.0, both), hose_m=hoses, delay_s=0.005, rate_Hz=500.0)
    assert d.mechanism == "delayed-loop", d.why
    # Without the delay, carried more by the slave: its hose's higher wave.
    slave_more = {**both, "slave.pressure_p": 60.0}
    d = diagnose(run, _stability(50.0, slave_more), hose_m=hoses, delay_s=0.0, rate_Hz=500.0)
    assert d.mechanism == "hose-ring" and d.side == "slave", d.why
    # The slave's hoses only, the master carrying it more: not the slave's hose.
    master_more = {**both, "master.pressure_p": 60.0}
    d = diagnose(run, _stability(50.0, master_more), hose_m={"master": 0.0, "slave": 5.0}, delay_s=0.0, rate_Hz=500.0)
    assert d.mechanism == "unexplained", d.why
    # A sinusoidal motion never dwells at rest: 8 Hz on the positions without hoses is not stick-slip.
    d = diagnose(_fake_run(8.0), _stability(8.0, both), hose_m={"master": 0.0, "slave": 0.0}, delay_s=0.0,
                 rate_Hz=500.0)
    assert d.mechanism == "unexplained", d.why
