"""Session-wide test settings: ROS 2 discovery stays on this host (never multicast on eth0); the suite's two
kinds of test, run side by side.

``bash scripts/dev.sh test`` runs pytest with pytest-xdist (``-n auto --dist loadgroup``):

* every test of ``tests/pneu_graph`` (a node graph in real time, its loops at SCHED_FIFO priorities) is in
  one group, ``graph``, run one after another on one worker, so no two graphs ever share the cores;
* the rest (CPU-bound, on the normal scheduler, which the graph's real-time loops always preempt) runs on
  the other workers meanwhile, each file as one unit (its module fixtures are computed once).

Each worker chooses its DDS domains from its own range (``PNEU_DOMAIN_IDS``), so two workers never meet on
one domain.  ``slow`` marks the tests that take 10 s or more (``-m "not slow"`` leaves them out).
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from pneu_msgs_py.fastdds import discovery_env  # noqa: E402
from pneu_sim.params import params_dir  # noqa: E402

# Every rclpy node a test starts, in this process or a child, uses the orchestrator's discovery (the shipped
# loopback profile: UDP on 127.0.0.1, no multicast), unless a test sets its own (the watchers' LOCALHOST, the
# two-hosts test inside network namespaces it creates).
os.environ.update(discovery_env(dict(os.environ), params_dir()))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

_WORKER = os.environ.get("PYTEST_XDIST_WORKER", "")
if _WORKER.startswith("gw"):
    _index, _count = int(_WORKER[2:]), max(1, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
    _span = 230 // _count
    os.environ["PNEU_DOMAIN_IDS"] = f"{1 + _index * _span}-{(_index + 1) * _span}"

GRAPH_DIR = Path(__file__).resolve().parent / "pneu_graph"


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: takes 10 s or more (deselect with -m 'not slow')")
    config.addinivalue_line("markers", "xdist_group(name): run with the other tests of the group, on one worker")


FIRST = ("pneu_graph", "test_sim_report.py")
"""Started first (the longest units: the graph group, about 7 min; the report, about 4 min on 2 cores)."""


@pytest.hookimpl(tryfirst=True)  # before xdist reads the groups
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The graph tests in one group, every other file in a group of its own (its module fixtures are
    computed once), the longest units first."""
    for item in items:
        path = Path(str(item.fspath))
        if GRAPH_DIR in path.parents:
            item.add_marker(pytest.mark.xdist_group("graph"))
            item.add_marker(pytest.mark.slow)
        else:
            item.add_marker(pytest.mark.xdist_group(path.relative_to(GRAPH_DIR.parent).as_posix()))

    def rank(item: pytest.Item) -> int:
        parts = Path(str(item.fspath)).parts
        return next((i for i, name in enumerate(FIRST) if name in parts), len(FIRST))

    items.sort(key=rank)  # stable: the order within each rank stays the collection order
