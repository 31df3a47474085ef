"""Process-tree helpers of the graph tests (from /proc): an orchestrator's nodes, found and checked."""
from __future__ import annotations

import re
import select
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO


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


def wait_line(stream: IO[str], found: Callable[[str], bool], timeout_s: float = 60.0) -> list[str]:
    """Read the text pipe ``stream`` line by line until ``found(line)``; the lines read (that one last).

    The event a test waits for (a node up, a run under way), instead of a sleep: each read waits at most what is
    left of ``timeout_s`` (select on the pipe), so a process that falls silent fails the test, not hangs it.
    """
    seen: list[str] = []
    end = time.monotonic() + timeout_s
    while (left := end - time.monotonic()) > 0:
        if not select.select([stream], [], [], left)[0]:
            break
        line = stream.readline()
        if not line:
            break
        seen.append(line)
        if found(line):
            return seen
    raise AssertionError(f"not seen within {timeout_s:g} s; read: {''.join(seen)[-2000:]}")


_PROGRESS = re.compile(r"^running .*: +([0-9.]+) %")


def wait_progress(stream: IO[str], percent: float, timeout_s: float = 90.0) -> list[str]:
    """Read the orchestrator's stderr (``stream``) until a progress line says the run is ``percent`` % through
    (``running stiff 0.1 s on domain 12:  50.0 %``, every 2 s; 0: the run is under way, START sent)."""
    def through(line: str) -> bool:
        m = _PROGRESS.match(line)
        return m is not None and float(m.group(1)) >= percent

    return wait_line(stream, through, timeout_s)


def wait_gone(pids: set[int], timeout_s: float = 10.0) -> set[int]:
    """Wait until none of ``pids`` runs one of our programs (:func:`alive`), at most ``timeout_s``; those still
    running (empty once all have ended)."""
    end = time.monotonic() + timeout_s
    while (left := alive(pids)) and time.monotonic() < end:
        time.sleep(0.05)
    return left
