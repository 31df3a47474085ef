"""Session-wide test settings: ROS 2 discovery stays on this host (never multicast on eth0); the suite's two
kinds of test, run side by side.

``bash scripts/dev.sh test`` runs pytest with pytest-xdist (``-n auto --dist loadscope
--no-loadscope-reorder``, the units of :func:`pytest_xdist_make_scheduler`):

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


FIRST = ("pneu_graph", "test_sim_report.py")
"""Started first (the longest units: the graph group, about 7 min; the report, about 4 min on 2 cores)."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The graph tests are slow; the longest units run first."""
    for item in items:
        if GRAPH_DIR in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.slow)

    def rank(item: pytest.Item) -> int:
        parts = Path(str(item.fspath)).parts
        return next((i for i, name in enumerate(FIRST) if name in parts), len(FIRST))

    items.sort(key=rank)  # stable: the order within each rank stays the collection order


def pytest_xdist_make_scheduler(config: pytest.Config, log):
    """xdist's scope scheduling with two kinds of unit: the whole of tests/pneu_graph, and each other file.

    (``--dist loadgroup`` with ``xdist_group`` markers would say the same, but xdist 3.8 marks the group in
    ``item._nodeid``, which pytest 9.2 no longer reads: the groups were silently ignored.)
    """
    from xdist.scheduler import LoadScopeScheduling

    class GraphApart(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            path = nodeid.split("::", 1)[0]
            return "tests/pneu_graph" if path.startswith("tests/pneu_graph/") else path

    return GraphApart(config, log)
