"""The code map: every module of ``src/`` in one layer, imports only downwards, no import cycle.

The folders are the map.  A module of :mod:`pneu_sim` is in the layer its
folder names (``pneu_sim/model/plant.py``: ``model``); the package itself is
``base``; the modules at its top are the command-line entry points
(``python -m pneu_sim.simulate``), the ``entry`` layer, each only importing
its command's ``main``.  :mod:`pneu_msgs_py` and the three node packages are
small flat distributions: :data:`FLAT` gives their modules' layers.
``LAYERS`` is derived from both.  It is ordered from the bottom up; a module
may import modules of its own layer or of a lower one, and within a layer the
imports must not form a cycle.  Read bottom up:

* ``base``: the package itself, errors, the command-line plumbing, the numba
  switch, work on all cores and the SciPy-free root finder; used by everything.
* ``messages``: the ROS-free message mirrors, CDR, the topic contract, the
  parameter declarations' type and rosbag2 I/O (:mod:`pneu_msgs_py` without
  the middleware); it imports nothing of :mod:`pneu_sim`, and the sides
  serialize their samples with it.
* ``model``: the physics: parameters, cylinder, valve and its equilibria,
  friction, leakage, lines, valve dynamics, the integration kernel, hand,
  environment, rig.
* ``config``: the scenario table, the registries of control laws and plants,
  the model loaded from ``params/`` and the nodes' parameters generated from
  them: below every layer that is built from a scenario.
* ``control``: the 4-channel law, TDPA, the delay line, fault behaviour.
* ``drivers``: the simulated cylinder, the hardware driver and its simulated
  board, and one side of the teleoperator (driver + half of the law).
* ``middleware``: rclpy (the one module that imports it), the Fast DDS
  profile, the node processes' plumbing.
* ``nodes``: the master, slave, channel and recorder nodes and what the side
  nodes share.
* ``analysis``: metrics, a bag read back as a run, the figures, the tangent
  linearization.
* ``studies``: the in-process simulator and what is computed with it: the
  hybrid matrix, stability, the rig study.
* ``tools``: the command-line tools: the orchestrator, the report, analysis of
  a bag, replay, live view, valve fit and table, and the ``ros2 launch`` file.
* ``entry``: ``python -m pneu_sim.<command>``, one thin module per command.

How imports are counted: the files are parsed with :mod:`ast` (nothing is
imported, so this runs without ROS 2 and in well under a second), and every
``import`` and ``from ... import`` statement anywhere in a file counts:
at module level, inside functions, under ``if TYPE_CHECKING:`` (no exemption),
relative or absolute.  ``from X import y`` is an edge to ``X`` and, when
``X.y`` is a module of ``src/``, to ``X.y`` as well; ``import X.y`` is an
edge to ``X.y``.  Imports of third-party modules are not edges.

A module is a ``.py`` file inside a package directory (one with
``__init__.py``) of ``src/<distribution>/``, named by its dotted path; the
``ros2 launch`` files (``src/<distribution>/launch/*.launch.py``) are named by
their path below ``src/``.  The distributions' ``setup.py`` files are
packaging, not code of the graph, and are left out.  A new module fails
:func:`test_every_module_has_a_layer` until it is added to ``LAYERS``.
"""
from __future__ import annotations

import ast
import functools
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

#: The layers, bottom first.  The folders of :mod:`pneu_sim` are named after them.
LAYER_NAMES = ["base", "messages", "model", "config", "control", "drivers", "middleware", "nodes", "analysis", "studies",
               "tools", "entry"]

#: The layers of the modules outside :mod:`pneu_sim`'s folders.
FLAT: dict[str, str] = {
    "pneu_msgs_py": "messages",
    "pneu_msgs_py.bag": "messages",
    "pneu_msgs_py.cdr": "messages",
    "pneu_msgs_py.msg": "messages",
    "pneu_msgs_py.parameters": "messages",
    "pneu_msgs_py.recover": "messages",
    "pneu_msgs_py.topics": "messages",
    "pneu_msgs_py.fastdds": "middleware",
    "pneu_msgs_py.middleware": "middleware",
    "pneu_msgs_py.node_runtime": "middleware",
    "pneu_msgs_py.rclpy_internals": "middleware",
    "pneu_msgs_py.sros2": "middleware",
    "pneu_msgs_py.recorder": "nodes",
    "pneu_channel": "nodes",
    "pneu_channel.node": "nodes",
    "pneu_master": "nodes",
    "pneu_master.node": "nodes",
    "pneu_slave": "nodes",
    "pneu_slave.node": "nodes",
    "pneu_sim/launch/teleop.launch.py": "tools",
}


def layer_of(module: str) -> str | None:
    """The layer of ``module``: its folder's in :mod:`pneu_sim`, :data:`FLAT`'s elsewhere; None if it has none."""
    parts = module.split(".")
    if parts[0] != "pneu_sim" or "/" in module:
        return FLAT.get(module)
    if len(parts) == 1:
        return "base"
    if parts[1] in LAYER_NAMES and parts[1] != "entry":
        return parts[1] if len(parts) <= 3 else None  # no deeper folders
    return "entry" if len(parts) == 2 else None


RANK: dict[str, int] = {name: i for i, name in enumerate(LAYER_NAMES)}


def _module_files() -> dict[str, Path]:
    """Every module of ``src/`` by name (see the module docstring for what counts)."""
    out: dict[str, Path] = {}
    for dist in sorted(p for p in SRC.iterdir() if p.is_dir()):
        for pkg in sorted(p for p in dist.iterdir() if (p / "__init__.py").is_file()):
            for path in sorted(pkg.rglob("*.py")):
                parts = path.relative_to(dist).with_suffix("").parts
                if parts[-1] == "__init__":
                    parts = parts[:-1]
                out[".".join(parts)] = path
        for path in sorted(dist.glob("launch/*.launch.py")):
            out[path.relative_to(SRC).as_posix()] = path
    return out


LAYER_OF: dict[str, str] = {m: layer for m in _module_files() if (layer := layer_of(m)) is not None}
#: The layers, bottom first: (name, modules), as the folders and :data:`FLAT` give them.
LAYERS: list[tuple[str, list[str]]] = [(name, sorted(m for m, n in LAYER_OF.items() if n == name))
                                       for name in LAYER_NAMES]


@functools.cache
def _graph() -> tuple[dict[str, Path], dict[str, dict[str, int]]]:
    """(modules, edges): ``edges[m][n]`` is the first line of ``m`` that imports ``n``."""
    files = _module_files()
    edges: dict[str, dict[str, int]] = {m: {} for m in files}
    for mod, path in files.items():
        is_pkg = path.name == "__init__.py"
        parts = mod.split(".")
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = parts[:len(parts) - node.level + (1 if is_pkg else 0)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                targets = [target] + [f"{target}.{a.name}" for a in node.names]
            else:
                continue
            for t in targets:
                if t in files and t != mod:
                    edges[mod].setdefault(t, node.lineno)
    return files, edges


def _where(files: dict[str, Path], mod: str, line: int) -> str:
    return f"{files[mod].relative_to(SRC.parent).as_posix()}:{line}"


def _cycles(edges: dict[str, dict[str, int]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(edges[w]))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def test_every_module_has_a_layer() -> None:
    """Every module sits in a layer's folder of :mod:`pneu_sim` (or at its top, an entry point) or in :data:`FLAT`."""
    files, _ = _graph()
    missing = sorted(set(files) - set(LAYER_OF))
    stale = sorted(set(FLAT) - set(files))
    assert not missing, ("modules of src/ without a layer (put each in a layer's folder of pneu_sim, or, outside "
                         "pneu_sim, in FLAT of tests/test_layering.py): " + ", ".join(missing))
    assert not stale, "FLAT names modules that are not in src/: " + ", ".join(stale)
    folders = {p.name for p in (SRC / "pneu_sim" / "pneu_sim").iterdir() if (p / "__init__.py").is_file()}
    assert folders <= set(LAYER_NAMES), f"folders of pneu_sim that are not layers: {sorted(folders - set(LAYER_NAMES))}"


def test_entry_points_are_thin() -> None:
    """Each module at the top of :mod:`pneu_sim` imports one command's ``main`` and runs it: nothing else."""
    files, _ = _graph()
    for mod in (m for m, layer in LAYER_OF.items() if layer == "entry"):
        tree = ast.parse(files[mod].read_text())
        body = [n for n in tree.body if not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant))]
        imports = [n for n in body if isinstance(n, ast.ImportFrom)]
        assert len(body) == 2 and len(imports) == 1 and [a.name for a in imports[0].names] == ["main"], mod
        assert isinstance(body[1], ast.If), mod


def test_no_import_goes_up() -> None:
    files, edges = _graph()
    bad = [f"{m} (layer {LAYER_OF[m]}) imports {n} (layer {LAYER_OF[n]}) [{_where(files, m, line)}]"
           for m in sorted(edges) if m in LAYER_OF
           for n, line in sorted(edges[m].items()) if n in LAYER_OF and RANK[LAYER_OF[n]] > RANK[LAYER_OF[m]]]
    assert not bad, "imports from a higher layer:\n" + "\n".join(bad)


def _shortest_loop(edges: dict[str, dict[str, int]], comp: list[str]) -> list[str]:
    """A shortest closed path of imports inside the component ``comp``: [a, b, ..., a]."""
    members = set(comp)
    best: list[str] = []
    for start in comp:
        prev = {start: ""}
        frontier = [start]
        found = ""
        while frontier and not found:
            nxt = []
            for v in frontier:
                for w in sorted(edges[v]):
                    if w == start:
                        found = v
                        break
                    if w in members and w not in prev:
                        prev[w] = v
                        nxt.append(w)
                if found:
                    break
            frontier = nxt
        path = [start]
        v = found
        while v and v != start:
            path.append(v)
            v = prev[v]
        loop = [start] + path[:0:-1] + [start]
        if found and (not best or len(loop) < len(best)):
            best = loop
    return best


def test_no_import_cycle() -> None:
    files, edges = _graph()
    cycles = _cycles(edges)
    lines = []
    for comp in cycles:
        loop = _shortest_loop(edges, comp)
        lines.append(f"cycle of {len(comp)} modules: {', '.join(comp)}")
        lines.append("  shortest loop: " + " -> ".join(loop))
        lines += [f"    {a} imports {b} [{_where(files, a, edges[a][b])}]" for a, b in zip(loop, loop[1:])]
    assert not cycles, "import cycles in src/:\n" + "\n".join(lines)
