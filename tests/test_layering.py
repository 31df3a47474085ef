"""The code map: every module of ``src/`` in one layer, imports only downwards, no import cycle.

``LAYERS`` below is the one place the layering is written down.  It is
ordered from the bottom up; a module may import modules of its own layer or
of a lower one, and within a layer the imports must not form a cycle.  Read
bottom up:

* ``base``: the package itself, errors, the command-line plumbing, the numba
  switch and the SciPy-free root finder; used by everything.
* ``model``: the physics: parameters, cylinder, valve and its equilibria,
  friction, leakage, lines, the integration kernel, hand, environment, rig.
* ``control``: the 4-channel law, TDPA, the delay line, fault behaviour, and
  the scenario/model loader that puts model and control parameters together.
* ``messages``: the ROS-free message mirrors, CDR, the topic contract and
  rosbag2 I/O (:mod:`pneu_msgs_py` without the middleware); it imports nothing
  of :mod:`pneu_sim`, and the sides serialize their samples with it.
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
* ``tools``: the command-line tools nothing else imports: the orchestrator,
  the report, analysis of a bag, replay, live view, valve fit and table, and
  the ``ros2 launch`` file.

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

#: The layers, bottom first: (name, modules).
LAYERS: list[tuple[str, list[str]]] = [
    ("base", [
        "pneu_sim",
        "pneu_sim.cli",
        "pneu_sim.errors",
        "pneu_sim.jit",
        "pneu_sim.parallel",
        "pneu_sim.roots",
    ]),
    ("model", [
        "pneu_sim.environment",
        "pneu_sim.equilibrium",
        "pneu_sim.friction",
        "pneu_sim.hand",
        "pneu_sim.kernel",
        "pneu_sim.leakage",
        "pneu_sim.line_exact",
        "pneu_sim.lines",
        "pneu_sim.params",
        "pneu_sim.plant",
        "pneu_sim.rig",
        "pneu_sim.rig_sensors",
        "pneu_sim.spool",
        "pneu_sim.substeps",
        "pneu_sim.valve",
    ]),
    ("control", [
        "pneu_sim.control",
        "pneu_sim.delay",
        "pneu_sim.node_params",
        "pneu_sim.safety",
        "pneu_sim.scenario",
        "pneu_sim.tdpa",
    ]),
    ("messages", [
        "pneu_msgs_py",
        "pneu_msgs_py.bag",
        "pneu_msgs_py.cdr",
        "pneu_msgs_py.msg",
        "pneu_msgs_py.recover",
        "pneu_msgs_py.topics",
    ]),
    ("drivers", [
        "pneu_sim.driver",
        "pneu_sim.sides",
        "pneu_sim.sim_board",
        "pneu_sim.sim_plant",
    ]),
    ("middleware", [
        "pneu_msgs_py.fastdds",
        "pneu_msgs_py.middleware",
        "pneu_msgs_py.node_runtime",
    ]),
    ("nodes", [
        "pneu_channel",
        "pneu_channel.node",
        "pneu_master",
        "pneu_master.node",
        "pneu_msgs_py.recorder",
        "pneu_sim.side_node",
        "pneu_slave",
        "pneu_slave.node",
    ]),
    ("analysis", [
        "pneu_sim.bagdata",
        "pneu_sim.diagnose",
        "pneu_sim.linearize",
        "pneu_sim.metrics",
        "pneu_sim.oscillation",
        "pneu_sim.plots",
    ]),
    ("studies", [
        "pneu_sim.displayed",
        "pneu_sim.rig_study",
        "pneu_sim.simulate",
        "pneu_sim.stability",
        "pneu_sim.transparency",
        "pneu_sim.tuning",
    ]),
    ("tools", [
        "pneu_sim.analyze",
        "pneu_sim.fit_valve",
        "pneu_sim.live",
        "pneu_sim.orchestrate",
        "pneu_sim.replay",
        "pneu_sim.report",
        "pneu_sim.valve_table",
        "pneu_sim/launch/teleop.launch.py",
    ]),
]

LAYER_OF: dict[str, str] = {m: name for name, mods in LAYERS for m in mods}
RANK: dict[str, int] = {name: i for i, (name, _) in enumerate(LAYERS)}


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


def test_layer_table_is_well_formed() -> None:
    names = [m for _, mods in LAYERS for m in mods]
    twice = sorted({m for m in names if names.count(m) > 1})
    assert not twice, f"modules in more than one layer: {twice}"
    assert len(RANK) == len(LAYERS), "two layers share a name"


def test_every_module_has_a_layer() -> None:
    files, _ = _graph()
    missing = sorted(set(files) - set(LAYER_OF))
    stale = sorted(set(LAYER_OF) - set(files))
    assert not missing, ("modules of src/ without a layer (add each to LAYERS in tests/test_layering.py): "
                         + ", ".join(missing))
    assert not stale, "LAYERS names modules that are not in src/: " + ", ".join(stale)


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
