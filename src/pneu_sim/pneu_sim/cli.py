"""Shared command-line plumbing: domain errors become one line and exit code 2."""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path
from typing import Callable

from .errors import PneuError


def run_command(command: Callable[[list[str] | None], int], argv: list[str] | None) -> int:
    """Run ``command(argv)``; a :class:`PneuError` prints one line and returns 2."""
    try:
        return command(argv)
    except PneuError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and rename (no partial output)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name + ".")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
