"""The compiled kernel's on-disk cache is keyed on every module numba compiles.

Numba keys a cached function on its own file only; ``kernel.rhs`` inlines ``lines.line_rhs`` and the
friction functions, so :mod:`pneu_sim.base.jit` names the cache directory after a hash of all of them.  A module
with compiled functions missing from ``COMPILED_MODULES`` would let a stale kernel survive a change to it.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from pneu_sim.base import jit

PACKAGE = Path(jit.__file__).resolve().parents[1]
"""The package's folder: :data:`~pneu_sim.base.jit.COMPILED_MODULES` are paths below it."""


def _uses_jit(path: Path) -> bool:
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for dec in node.decorator_list:
                if isinstance(dec, ast.Name) and dec.id == "_jit":
                    return True
    return False


def test_every_module_with_compiled_functions_is_in_the_cache_key() -> None:
    compiled = sorted(p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py") if _uses_jit(p))
    assert compiled, "no compiled module found"
    assert set(compiled) <= set(jit.COMPILED_MODULES), compiled
    assert "base/jit.py" in jit.COMPILED_MODULES


def test_the_key_follows_the_sources(monkeypatch, tmp_path) -> None:
    """Same sources, same key; one byte changed in one compiled module, another key."""
    for name in jit.COMPILED_MODULES:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_bytes((PACKAGE / name).read_bytes())
    monkeypatch.setattr(jit, "__file__", str(tmp_path / "base" / "jit.py"))
    before = jit.source_key()
    assert before == jit.source_key() and len(before) == 16
    lines = tmp_path / "model" / "lines.py"
    lines.write_bytes(lines.read_bytes() + b"\n")
    assert jit.source_key() != before


@pytest.mark.skipif(not jit.JIT, reason="numba not active")
def test_numba_caches_under_the_key() -> None:
    import numba

    assert Path(numba.config.CACHE_DIR).name.endswith(jit.source_key())
