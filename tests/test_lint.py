"""Lint and types, as part of the test suite: ruff on every Python file of the repository (``ruff.toml``) and
mypy on the packages of ``src/`` (``mypy.ini``: the default level, the model and control core strict).

Both run as subprocesses of the pinned tools in this environment, so a finding fails this test with the
tools' own report.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, check=False)


def test_ruff() -> None:
    r = _run("ruff", "check", "--no-cache", ".")
    assert r.returncode == 0, r.stdout + r.stderr


def test_mypy() -> None:
    r = _run("mypy", "--config-file", "mypy.ini", "--cache-dir", "/dev/null")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Success" in r.stdout, r.stdout


def test_the_core_is_checked_strictly() -> None:
    """The strict section names the modules of the model and control core that exist (a renamed module must not
    fall out of it unnoticed)."""
    import configparser

    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "mypy.ini")
    strict = [s for s in cfg.sections() if cfg[s].get("disallow_untyped_defs") == "True"]
    assert len(strict) == 1
    modules = strict[0].removeprefix("mypy-").split(",")
    for name in modules:
        pkg, *path = name.split(".")
        assert (ROOT / "src" / pkg / pkg / "/".join(path)).with_suffix(".py").is_file(), name
    assert {"pneu_sim.model.plant", "pneu_sim.model.valve", "pneu_sim.control.four_channel", "pneu_sim.control.tdpa",
            "pneu_sim.control.safety"} <= set(modules)
