"""Process-tree helpers of the graph tests (from /proc): an orchestrator's nodes, found and checked."""
from __future__ import annotations

import time
from pathlib import Path


def descendants(pid: int) -> set[int]:
    """All descendants of ``pid``."""
    out: set[int] = set()
    todo = [pid]
    while todo:
        p = todo.pop()
        try:
            kids = Path(f"/proc/{p}/task/{p}/children").read_text().split()
        except OSError:
            continue
        for k in map(int, kids):
            if k not in out:
                out.add(k)
                todo.append(k)
    return out


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def alive(pids: set[int]) -> set[int]:
    """Those of ``pids`` still running one of our programs."""
    return {p for p in pids if Path(f"/proc/{p}").exists() and "pneu" in cmdline(p)}


def wait_nodes(pid: int, modules: tuple[str, ...], timeout: float = 30.0) -> dict[str, int]:
    """PIDs of the descendants of ``pid`` started as ``python -m <module>...`` (``pneu_slave`` finds
    ``pneu_slave.node``), once all are there."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        found = {}
        for p in descendants(pid):
            for m in modules:
                if f"-m {m}" in cmdline(p):
                    found[m] = p
        if len(found) == len(modules):
            return found
        time.sleep(0.1)
    raise AssertionError(f"nodes {modules} not started")
