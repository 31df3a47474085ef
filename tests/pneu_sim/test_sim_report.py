"""The paper reproduction report (pneu_sim.tools.report): one whole run, its files, its claims, its errors."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "report"
    # --quick: every section, on the coarser grids (rig_study.QUICK, report.QUICK_DISPLAYED)
    r = subprocess.run([sys.executable, "-m", "pneu_sim.report", "--out", str(out), "--quick"], capture_output=True,
                       text=True, timeout=1500)
    assert r.returncode == 0, r.stderr
    return out, r


@pytest.mark.slow
def test_report_files_and_figures(report):
    out, r = report
    assert "report written to" in r.stdout and "[report]" in r.stderr  # progress on stderr
    md = (out / "report.md").read_text()
    summary = json.loads((out / "report.json").read_text())
    figures = sorted(p.name for p in out.glob("*.png"))
    assert {"nyquist.png", "stability.png", "hybrid_no_delay.png", "hybrid_delay_0.1.png"} <= set(figures)
    assert len([f for f in figures if f.startswith("run_")]) == 8  # the scenario table
    for name in figures:
        data = (out / name).read_bytes()
        assert data[:8] == PNG and len(data) > 20_000, name
        assert f"({name})" in md  # every figure is linked from the report
    assert len(summary["scenarios"]) == 8 and summary["elapsed_s"] > 0  # its time is a benchmark (bench_report)
    assert {"beyond_boundary.png", "beyond_grip_soft.png", "beyond_controllers.png", "beyond_tdpa_energy.png",
            "beyond_tdpa_stiff_0.1.png"} <= set(figures)
    assert "## Beyond the paper" in md and len(summary["beyond"]["controllers"]) == 24  # quick: hoses 0 and 5 m
    assert summary["quick"] and "Quick grid" in md
    shown = summary["displayed"]
    assert "## Displayed impedance in contact" in md and "displayed.png" in figures
    assert len(shown) == 6 and {r["architecture"] for r in shown} == {"4ch", "tdpa", "tdpa-er"}
    assert all(r["stiffness_ratio"] is not None and (r["in_contact"] or r["observed"] == "unstable") for r in shown)
    tip = {r["architecture"]: r["observed"] for r in shown if r["grip"] == "fingertip"}
    assert tip == {"4ch": "unstable", "tdpa": "stable", "tdpa-er": "stable"}  # soft, 5 m hoses, 0.13 s
    assert (out / ".pneu_report").is_file()
    assert "Infinity" not in (out / "report.json").read_text() and "NaN" not in (out / "report.json").read_text()


@pytest.mark.slow
def test_report_claims(report):
    out, _ = report
    summary = json.loads((out / "report.json").read_text())
    claims = summary["claims"]
    assert len(claims) >= 12 and all(c["holds"] in ("yes", "partly", "no") for c in claims)
    assert all(c["why"] for c in claims if c["holds"] != "yes")  # every mismatch is explained
    md = (out / "report.md").read_text()
    for c in claims:  # the Markdown table has five columns on every row
        row = next(line for line in md.splitlines() if line.startswith(f"| {c['source'].replace('|', '')}")
                   and c["statement"].replace("|", "\\|") in line)
        assert row.replace("\\|", "").count("|") == 6, row
    stiff_sim = next(s for s in summary["stability"]["delay_sweeps"]
                     if s["environment"] == "stiff" and s["gains"] == "sim")
    assert stiff_sim["agree_within_one_step"]  # the must-show
    stiff_cf = next(s for s in summary["stability"]["cf_sweeps"] if s["environment"] == "stiff")
    assert stiff_cf["agree_within_one_step"]


@pytest.mark.parametrize("where", ["unrelated_report_md", "cwd", "parent_of_cwd"])
def test_report_never_replaces_a_users_directory(tmp_path, where):
    d = tmp_path / "work"
    d.mkdir()
    (d / "report.md").write_text("my own notes")
    cwd = d if where != "parent_of_cwd" else (d / "sub")
    cwd.mkdir(exist_ok=True)
    out = {"unrelated_report_md": str(d), "cwd": ".", "parent_of_cwd": ".."}[where]
    r = subprocess.run([sys.executable, "-m", "pneu_sim.report", "--out", out], capture_output=True, text=True,
                       timeout=60, cwd=cwd)
    assert r.returncode == 2 and "--out" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert (d / "report.md").read_text() == "my own notes"


def test_report_refuses_a_directory_that_is_not_a_report(tmp_path):
    d = tmp_path / "mine"
    d.mkdir()
    (d / "thesis.tex").write_text("do not delete")
    r = subprocess.run([sys.executable, "-m", "pneu_sim.report", "--out", str(d)], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and "--out" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert (d / "thesis.tex").read_text() == "do not delete"
    r = subprocess.run([sys.executable, "-m", "pneu_sim.report", "--out", str(tmp_path / "no" / "such")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "does not exist" in r.stderr


@pytest.mark.slow
def test_report_replaces_its_own_previous_report(report, tmp_path):
    """The swap of the real report (made once by the fixture, copied here): a second report replaces it,
    stale files go, nothing temporary is left; a failing build leaves the previous report in place."""
    from pneu_sim.tools.report import write_replacing

    out = tmp_path / "report"
    shutil.copytree(report[0], out)
    (out / "stale.png").write_bytes(b"old")

    def build(tmp):
        (tmp / "report.json").write_text(json.dumps({"claims": ["new"]}))
        return {"claims": ["new"]}

    assert write_replacing(out, build) == {"claims": ["new"]}
    assert not (out / "stale.png").exists() and json.loads((out / "report.json").read_text())["claims"] == ["new"]
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temporary or old copy left

    def failing(tmp):
        (tmp / "half.png").write_bytes(b"x")
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        write_replacing(out, failing)
    assert json.loads((out / "report.json").read_text())["claims"] == ["new"] and not (out / "half.png").exists()
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]
