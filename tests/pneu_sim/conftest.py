from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pneu_sim.config.loader import load_model
from pneu_sim.model.params import params_dir


@pytest.fixture(scope="session")
def model():
    """The project's parameter set."""
    return load_model()


@pytest.fixture()
def params_copy(tmp_path: Path) -> Path:
    """A writable copy of params/ for tests that break a file."""
    dst = tmp_path / "params"
    shutil.copytree(params_dir(), dst)
    return dst
