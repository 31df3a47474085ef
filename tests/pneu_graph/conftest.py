"""Fixtures that run the node graph (real time, separate processes, loopback DDS)."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
from graph_scenarios import SCENARIOS
from netns import two_hosts  # noqa: F401 (a fixture for the tests of this directory)

MAX_OVERRUNS = 10
"""Periods (of 5000) a loop may wake more than a period late before a run counts as disturbed."""


def orchestrate(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pneu_sim.orchestrate", *args], capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="session")
def graph_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], dict]:
    """The paper's four graph scenarios (10 s each), with their bags; in-process runs beside them."""
    base = tmp_path_factory.mktemp("graph")
    out = {}
    for env, delay in SCENARIOS:
        # A run during which the machine stalled a control loop (overruns: ticks woken more than a
        # period late, which shift the stamps the metrics use) is repeated, at most twice, and the least
        # disturbed attempt (fewest overruns, the earlier on a tie) is kept: the comparison is about the
        # graph, not about a busy machine. (This virtual machine's host once stalled a SCHED_FIFO slave
        # loop for 31 ms in a third attempt, after two attempts with fewer overruns.)
        attempts = []
        for attempt in range(3):
            bag = base / f"{env}_{delay}_{attempt}"
            res = orchestrate(env, delay, "--out", str(bag), "--json")
            assert res.returncode == 0, res.stderr[-2000:]
            graph = json.loads(res.stdout)
            overruns = max(graph["nodes"][n].get("overruns", 0) for n in ("pneu_master", "pneu_slave"))
            attempts.append((overruns, attempt, graph, bag))
            if overruns <= MAX_OVERRUNS:
                break
        _, _, graph, bag = min(attempts, key=lambda a: (a[0], a[1]))
        sim = subprocess.run([sys.executable, "-m", "pneu_sim.simulate", env, delay, "--no-bag", "--json"],
                             capture_output=True, text=True, check=True)
        out[(env, delay)] = {"graph": graph, "sim": json.loads(sim.stdout), "bag": bag}
    return out

