from __future__ import annotations

import pytest

from pneu_sim.config.loader import load_model


@pytest.fixture(scope="session")
def model():
    """The project's parameter set."""
    return load_model()

