"""``orchestrate --repeat N``: graph runs differ from run to run; N runs, their medians and spreads."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def test_repeat_runs_the_scenario_n_times_and_gives_medians_and_spreads(tmp_path: Path) -> None:
    out = tmp_path / "bags"
    res = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0", "--duration", "3", "--repeat",
                          "2", "--out", str(out), "--json"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    got = json.loads(res.stdout)
    rep, runs = got["repeat"], got["runs"]
    assert rep["runs"] == 2 and len(runs) == 2 and sum(rep["verdicts"].values()) == 2
    assert [Path(r["bag"]) for r in runs] == [out / "run_1", out / "run_2"]
    peaks = sorted(r["contact_force_peak_N"] for r in runs)
    assert rep["min"]["contact_force_peak_N"] == peaks[0] and rep["max"]["contact_force_peak_N"] == peaks[1]
    assert rep["spread"]["contact_force_peak_N"] == peaks[1] - peaks[0]
    # progress on stderr with --json too: each run's start and its progress
    assert "run 1 of 2" in res.stderr and "run 2 of 2" in res.stderr and "running stiff 0 s" in res.stderr
    bad = subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", "stiff", "0", "--repeat", "0"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--repeat" in bad.stderr
