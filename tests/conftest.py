"""Session-wide test settings: ROS 2 discovery stays on this host (never multicast on eth0); the suite's two
kinds of test, run side by side.

``bash scripts/dev.sh test`` runs pytest with pytest-xdist (``-n auto --dist loadscope
--no-loadscope-reorder``, the units of :func:`pytest_xdist_make_scheduler`):

* every test of ``tests/pneu_graph`` (a node graph in real time, its loops at SCHED_FIFO priorities) is in
  one group, ``graph``, run one after another on one worker, so no two graphs ever share the cores;
* the rest (CPU-bound) runs on the other workers meanwhile, each file as one unit (its module fixtures are
  computed once), on SCHED_IDLE: it takes only the CPU the graph leaves, so the graph runs as on a quiet
  machine.

Each worker chooses its DDS domains from its own range (``PNEU_DOMAIN_IDS``), so two workers never meet on
one domain.  ``slow`` marks the tests that take 10 s or more (``-m "not slow"`` leaves them out).
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from pneu_msgs_py.fastdds import discovery_env  # noqa: E402
from pneu_sim.model.params import params_dir  # noqa: E402

# Every rclpy node a test starts, in this process or a child, uses the orchestrator's discovery (the shipped
# loopback profile: UDP on 127.0.0.1, no multicast), unless a test sets its own (the watchers' LOCALHOST, the
# two-hosts test inside network namespaces it creates).
os.environ.update(discovery_env(dict(os.environ), params_dir()))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

_WORKER = os.environ.get("PYTEST_XDIST_WORKER", "")
if _WORKER.startswith("gw"):
    # beside the graph, one process per test: the report's and the rig study's pools of two CPU-bound workers,
    # even on SCHED_IDLE, disturbed the graph's loops (watched runs' period p99 4.5-7.5 ms against 2.9 ms)
    os.environ.setdefault("PNEU_JOBS", "1")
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
        if _is_graph(item):
            item.add_marker(pytest.mark.slow)

    def rank(item: pytest.Item) -> int:
        parts = Path(str(item.fspath)).parts
        return next((i for i, name in enumerate(FIRST) if name in parts), len(FIRST))

    items.sort(key=rank)  # stable: the order within each rank stays the collection order


def _is_graph(item: pytest.Item) -> bool:
    return GRAPH_DIR in Path(str(item.fspath)).parents


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    """Beside the graph (under xdist), every other test runs on SCHED_IDLE, its subprocesses too: it gets only
    the CPU the graph leaves (its loops are real-time, but its recorder's writer and the orchestrator are on
    the normal scheduler, and a CPU-bound test beside them showed in their timing: a 105 ms status publish)."""
    if _WORKER and hasattr(os, "SCHED_IDLE"):
        policy = os.SCHED_OTHER if _is_graph(item) else os.SCHED_IDLE
        try:
            if os.sched_getscheduler(0) != policy:
                os.sched_setscheduler(0, policy, os.sched_param(0))
        except OSError:  # not allowed here: run as it is
            pass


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


@pytest.fixture()
def params_copy(tmp_path: Path) -> Path:
    """A writable copy of params/ (for the tests that break a file), in the test's own directory."""
    import shutil

    dst = tmp_path / "params"
    shutil.copytree(params_dir(), dst)
    return dst
