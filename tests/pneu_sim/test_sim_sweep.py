"""The sweep (pneu_sim.studies.sweep) on real Dask clusters: a LocalCluster of two workers, and a scheduler and
workers as separate processes with a worker killed mid-sweep and another joining; every cell exactly once,
the same rows as the cell function run here, resumable."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pneu_sim.studies import sweep as S
from pneu_sim.studies.rig_study import FINGERTIP_FAILURE_DELAY_S

AXES = {"environment": ["stiff"], "delay_s": [0.0, 0.1], "architecture": ["4ch", "tdpa"], "gains": ["exp"],
        "grip": ["eq17"], "hose_slave_m": [0.0], "plant": ["rig"], "force_gain_V_per_N": [-1.0], "hose_master_m": [0.0]}
"""4 cells, about a second each here."""


def _rows(out: Path) -> list[dict]:
    import pyarrow.parquet as pq

    return pq.read_table(out / "results.parquet").to_pylist()


def _same(a: dict, b: dict) -> bool:
    """Equal but for the wall time (bit for bit: the same machine, the same code, other processes)."""
    return {k: v for k, v in a.items() if k not in ("elapsed_s", "commit", "params_sha256")} == \
        {k: v for k, v in b.items() if k not in ("elapsed_s", "commit", "params_sha256")}


def test_axes_parse_and_bad_ones_are_refused_in_one_line(capsys) -> None:
    assert S.parse_axis("--delay", "0:0.5:0.1", True) == [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
    assert S.parse_axis("--arch", "4ch, tdpa", False) == ["4ch", "tdpa"]
    assert S.cell_id({**{a: v[0] for a, v in AXES.items()}, "delay_s": 0.1}) == "stiff|0.1|4ch|exp|eq17|0|rig|-1|0"
    assert len(S.cells(AXES)) == 4
    for argv, flag in ((["--delay", "0:1:0"], "--delay"), (["--delay", "0.003"], "--delay"),
                       (["--arch", "5ch"], "--arch"), (["--env", "free"], "--env"), (["--hose-slave", "99"],
                                                                                     "--hose-slave"),
                       (["--grip", "glove"], "--grip"), (["--delay", "0,0"], "--delay"), (["--workers", "0"],
                                                                                          "--workers")):
        with pytest.raises(SystemExit) as e:
            S.main([*argv, "--out", "/tmp/never-made-by-this-test"])
        err = capsys.readouterr().err.strip().splitlines()
        assert e.value.code == 2 and len(err) == 1 and flag in err[0], (argv, err)
    assert not Path("/tmp/never-made-by-this-test").exists()


def test_a_local_cluster_of_two_workers_gives_every_cell_once_and_resumes(tmp_path: Path) -> None:
    from distributed import Client

    out = tmp_path / "sweep"
    with S.local_cluster(2) as cluster, Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        res = S.sweep(AXES, out, client=client)
        assert (res["cells"], res["computed"]) == (4, 4)
        again = S.sweep(AXES, out, client=client)  # resumed: nothing to compute
        assert (again["cells"], again["computed"], again["resumed"]) == (4, 0, 4)
    rows = _rows(out)
    assert [r["cell"] for r in rows] == [S.cell_id(c) for c in S.cells(AXES)]  # each once, in order
    here = [S.run_cell(None, c) for c in S.cells(AXES)]
    assert all(_same(a, b) for a, b in zip(rows, here))
    assert {r["observed"] for r in rows} <= {"stable", "unstable"} and all(r["commit"] for r in rows)
    with pytest.raises(Exception, match="another sweep"):
        S.sweep({**AXES, "delay_s": [0.2]}, out, client=None)
    from pneu_sim.analysis.plots import plot_sweep_map

    png = plot_sweep_map(rows, tmp_path / "map.png", x="delay_s", y="grip", facet="architecture")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def _dask(*args: str, log: Path) -> subprocess.Popen:
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__DAEMON="False", **S.ONE_THREAD)
    with open(log, "w") as fh:
        return subprocess.Popen([str(Path(sys.executable).with_name("dask")), *args], stdout=fh, stderr=subprocess.STDOUT,
                                env=env, start_new_session=True)


def _stop(p: subprocess.Popen, sig: int = signal.SIGTERM) -> None:
    if p.poll() is None:
        os.killpg(p.pid, sig)
    try:
        p.wait(20)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(10)


def test_a_worker_killed_mid_sweep_and_another_joining_loses_no_cell_and_repeats_none(tmp_path: Path) -> None:
    """``dask scheduler`` and ``dask worker`` as separate processes; the first worker is killed (SIGKILL) once a
    cell is in the journal, a second one joins; the sweep ends with every cell exactly once."""
    sched_file = tmp_path / "scheduler.json"
    axes = {**AXES, "delay_s": [0.0, 0.05, 0.1]}  # 6 cells
    procs = [_dask("scheduler", "--scheduler-file", str(sched_file), "--port", "0", "--no-dashboard",
                   log=tmp_path / "scheduler.log")]
    try:
        end = time.monotonic() + 60
        while not sched_file.exists():
            assert time.monotonic() < end and procs[0].poll() is None, (tmp_path / "scheduler.log").read_text()
            time.sleep(0.05)
        first = _dask("worker", "--scheduler-file", str(sched_file), "--nthreads", "1", "--nworkers", "1",
                      "--no-dashboard", "--no-nanny", log=tmp_path / "worker1.log")
        procs.append(first)
        out = tmp_path / "sweep"
        run = subprocess.Popen([sys.executable, "-m", "pneu_sim.sweep", "--env", "stiff", "--delay", "0,0.05,0.1",
                                "--arch", "4ch,tdpa", "--scheduler-file", str(sched_file), "--out", str(out), "--json"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        procs.append(run)
        journal = out / "cells.jsonl"
        end = time.monotonic() + 120
        while not (journal.exists() and journal.read_text().strip()):
            assert time.monotonic() < end and run.poll() is None, run.stderr.read() if run.poll() is not None else ""
            time.sleep(0.05)
        os.killpg(first.pid, signal.SIGKILL)  # mid-sweep: cells left, one perhaps running on it
        first.wait(10)
        procs.append(_dask("worker", "--scheduler-file", str(sched_file), "--nthreads", "1", "--nworkers", "1",
                           "--no-dashboard", "--no-nanny", log=tmp_path / "worker2.log"))
        stdout, stderr = run.communicate(timeout=180)
        assert run.returncode == 0, stderr[-3000:]
    finally:
        for p in reversed(procs):
            if isinstance(p, subprocess.Popen) and p.args and "pneu_sim.sweep" in p.args:
                if p.poll() is None:
                    p.kill()
                    p.wait(10)
            else:
                _stop(p)
    res = json.loads(stdout)
    assert res["cells"] == 6 and res["computed"] == 6
    cells = [r["cell"] for r in _rows(out)]
    assert sorted(cells) == sorted(S.cell_id(c) for c in S.cells(axes)) and len(set(cells)) == 6
    lines = [json.loads(x)["cell"] for x in journal.read_text().splitlines() if x.strip()]
    assert len(lines) == len(set(lines)) == 6  # journaled once each: none lost, none repeated


def test_a_specification_file_gives_the_axes_and_flags_override_them(tmp_path: Path, capsys) -> None:
    spec = tmp_path / "map.yaml"
    spec.write_text("axes:\n  environment: [soft, stiff]\n  delay_s: 0:0.1:0.05\n  grip: [eq17, 0.50]\n"
                    "  hose_slave_m: 5\nparams_dir: null\n")
    texts, params = S.read_spec(spec)
    assert params is None
    axes = S.parse_axes({a: texts.get(a, S.DEFAULTS[a]) for a in S.AXES}, str(spec))
    assert axes["environment"] == ["soft", "stiff"] and axes["delay_s"] == [0.0, 0.05, 0.1]
    assert axes["grip"] == ["eq17", "0.5"] and axes["hose_slave_m"] == [5.0] and axes["plant"] == ["rig"]
    for text, key in (("axes:\n  delay: [0]\n", "axes.delay: unknown axis"),
                      ("axes:\n  delay_s: [0.003]\n", "axes.delay_s: 0.003: not a whole number"),
                      ("axes:\n  delay_s: [a]\n", "axes.delay_s:"),
                      ("axes: [1]\n", "axes: a mapping"), ("axes: {}\nout: x\n", "out: unknown key"),
                      ("axes:\n  grip: [{a: 1}]\n", "axes.grip: a value"), ("axes: [\n", "not YAML")):
        spec.write_text(text)
        with pytest.raises(SystemExit) as e:
            S.main([str(spec), "--out", str(tmp_path / "never")])
        err = capsys.readouterr().err.strip().splitlines()
        assert e.value.code == 2 and len(err) == 1 and str(spec) in err[0] and key in err[0], (text, err)
    # a flag given replaces the file's axis, checked as the flag
    spec.write_text("axes:\n  delay_s: [0.003]\n")
    with pytest.raises(SystemExit) as e:
        S.main([str(spec), "--out", str(tmp_path / "never")])
    capsys.readouterr()
    spec.write_text("axes:\n  delay_s: [0.1]\n")
    with pytest.raises(SystemExit) as e:
        S.main([str(spec), "--delay", "0.003", "--out", str(tmp_path / "never")])
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and err == ["error: argument --delay: 0.003: not a whole number of 2 ms periods"], err
    with pytest.raises(SystemExit) as e:
        S.main([str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "never")])
    assert e.value.code == 2 and "cannot be read" in capsys.readouterr().err
    assert not (tmp_path / "never").exists()


def test_a_cells_grip_and_force_gain_make_its_model(model) -> None:
    """Firmness 0 and 1 are exactly the fingertip grip and Eq. 17's hand; --force-gain replaces the set's C_f
    (keeping its C_y); -1 keeps the set."""
    from pneu_sim.studies.rig_study import FINGERTIP

    base = {a: v[0] for a, v in AXES.items()}
    m0, g0 = S.cell_model(model, {**base, "grip": "0"})
    mf, _ = S.cell_model(model, {**base, "grip": "fingertip"})
    assert m0.hand == mf.hand and {k: getattr(mf.hand, k) for k in FINGERTIP} == FINGERTIP
    m1, _ = S.cell_model(model, {**base, "grip": "1"})
    assert m1.hand == model.hand and g0 == "exp"
    mc, gc = S.cell_model(model, {**base, "force_gain_V_per_N": 2.5})
    assert mc.gain_sets[gc].force_gain_V_per_N == 2.5
    assert mc.gain_sets[gc].position_gain_V_per_m == model.gain_sets["exp"].position_gain_V_per_m


def test_margins_of_a_sweep_are_located_and_checked_against_its_cells(tmp_path: Path) -> None:
    """The fingertip grip's failure (soft obstacle, 5 m hoses on both sides): along the delay the linear
    margin lies in (0, 0.13] s and the simulator's first unstable cell is 0.13 s (agree); along the grip at 0.13 s
    the critical firmness lies in (0, 1) and the simulator fails with the fingertip (agree); at 0 s neither
    finds one.  Each located margin is the one the bisection finds run here."""
    from distributed import Client

    from pneu_sim.studies import margins as G

    axes = {**AXES, "environment": ["soft"], "architecture": ["4ch"], "grip": ["eq17", "fingertip"],
            "hose_slave_m": [5.0], "hose_master_m": [5.0], "delay_s": [0.0, FINGERTIP_FAILURE_DELAY_S]}
    out = tmp_path / "margins"
    with S.local_cluster(2) as cluster, Client(cluster) as client:
        S.sweep(axes, out, client=client)
        entries = S.margins(_rows(out), out, client=client)
    saved = json.loads((out / "margins.json").read_text())
    assert saved == json.loads(json.dumps(entries))
    got = {(e["along"], e["series"].get("grip", e["series"].get("delay_s"))): e for e in entries}
    tip = got[("delay_s", "fingertip")]
    d = FINGERTIP_FAILURE_DELAY_S
    assert tip["simulator"] == d and tip["bracket"] == [0.0, d] and tip["agree"], tip
    assert 0.0 < tip["linear"] <= d
    m, gains = S.cell_model(S._model(None), {**{a: v[0] for a, v in axes.items()}, "grip": "fingertip"})
    assert tip["linear"] == G.locate(m, gains, tip)
    hand = got[("delay_s", "eq17")]
    assert hand["linear"] is None and hand["simulator"] is None and hand["agree"], hand
    at = got[("grip", d)]
    assert at["grid"] == [1.0, 0.0] and at["simulator"] == 0.0 and at["agree"] and 0.0 < at["linear"] < 1.0, at
    assert got[("grip", 0.0)]["linear"] is None and got[("grip", 0.0)]["simulator"] is None
    assert any("delay margin [soft" in line and "agree" in line for line in S.margins_text(entries))
