"""The one switch between numba-compiled and pure-Python kernel functions.

Every hot-loop function (:mod:`pneu_sim.model.kernel`, and the rig's
:mod:`pneu_sim.model.lines`, :mod:`pneu_sim.model.friction`, :mod:`pneu_sim.model.leakage`, :mod:`pneu_sim.model.spool`) is
plain Python on floats and float64 arrays, decorated with :func:`_jit`: numba
compiles it when installed, unless ``PNEU_NO_JIT=1`` asks for the pure-Python
path (same numbers; a test checks it).

Compiled functions are cached on disk (``cache=True``).  Numba keys a
function's cache on its own file only, so a kernel function that inlines one
of another module (``kernel.rhs`` calls ``lines.line_rhs``) would keep a
stale compilation when only that other module changes.  The cache directory
is therefore keyed on a hash of every module with compiled functions
(:data:`COMPILED_MODULES`): ``$NUMBA_CACHE_DIR/<hash>`` if the variable is set,
else ``__pycache__/numba-<hash>`` beside this file when it is writable, else
numba's own default (not keyed).
"""
from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])

COMPILED_MODULES = ("model/friction.py", "base/jit.py", "model/kernel.py", "model/leakage.py", "model/lines.py",
                    "model/spool.py")
"""The files whose functions numba compiles (and this one), relative to the package."""


def source_key() -> str:
    """A hash of :data:`COMPILED_MODULES`' sources: the compiled cache's directory name."""
    h = hashlib.sha256()
    here = Path(__file__).resolve().parents[1]
    for name in COMPILED_MODULES:
        h.update(name.encode())
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]


def _cache_dir() -> str | None:
    base = os.environ.get("NUMBA_CACHE_DIR")
    if base:
        return os.path.join(base, source_key())
    pycache = Path(__file__).resolve().parent / "__pycache__"
    try:
        pycache.mkdir(exist_ok=True)
    except OSError:
        return None
    return str(pycache / f"numba-{source_key()}") if os.access(pycache, os.W_OK) else None


if os.environ.get("PNEU_NO_JIT", "") not in ("", "0"):
    JIT = False
else:
    try:
        import numba as _numba

        JIT = True
    except ImportError:  # pragma: no cover - numba is a pinned dependency
        JIT = False
    if JIT:
        _dir = _cache_dir()
        if _dir is not None:
            _numba.config.CACHE_DIR = _dir  # type: ignore[attr-defined]


def _jit(func: F) -> F:
    """``func`` compiled by numba (nopython, cached, GIL released), or ``func`` itself without numba."""
    if JIT:
        return cast(F, _numba.njit(cache=True, nogil=True)(func))
    return func
