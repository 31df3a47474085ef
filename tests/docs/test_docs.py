"""The docs stay honest: the README's first block, every relative link, every command option they name."""
from __future__ import annotations

import functools
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", ROOT / "BENCHMARKS.md", *sorted((ROOT / "docs").glob("*.md"))]
FIRST_BLOCK = "bash scripts/dev.sh run stiff 0.1\nbash scripts/dev.sh test"

_CODE = re.compile(r"```[a-z]*\n(.*?)```", re.S)
_INLINE = re.compile(r"`([^`\n]+)`")
_LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)|!\[[^\]]*\]\(([^)\s]+)\)")
_CMD = re.compile(r"(?:python3?|pneu_\w+|scripts/dev\.sh python)\s+(-m\s+[\w.]+|bench/\w+\.py)([^|;&\n]*)")
_OPTION = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)")
SCRIPTS = {"pneu_simulate": "pneu_sim.simulate", "pneu_orchestrate": "pneu_sim.orchestrate",
           "pneu_analyze": "pneu_sim.analyze", "pneu_replay": "pneu_sim.replay", "pneu_live": "pneu_sim.live",
           "pneu_stability": "pneu_sim.stability"}


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation but ``-`` and ``_`` dropped, spaces to hyphens
    (the headings here use no ``_`` emphasis, so an underscore is always text, as in ``L_M``)."""
    text = re.sub(r"[`*]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    return {_slug(m.group(1)) for m in re.finditer(r"^#+\s+(.*)$", path.read_text(), re.M)}


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(doc: Path) -> None:
    text = _CODE.sub("", doc.read_text())
    bad = []
    for m in _LINK.finditer(text):
        target = m.group(1) or m.group(2)
        if re.match(r"[a-z]+://|mailto:", target):
            continue
        path, _, anchor = target.partition("#")
        dest = (doc.parent / path).resolve() if path else doc
        if not dest.exists():
            bad.append(target)
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            bad.append(target)
    assert not bad, bad


def test_readme_first_code_block_is_the_two_commands() -> None:
    first = _CODE.search((ROOT / "README.md").read_text())
    assert first is not None and first.group(1).strip() == FIRST_BLOCK


@functools.cache
def _help(target: str) -> str:
    if target.startswith("bench/"):
        cmd = [sys.executable, str(ROOT / target), "--help"]
    else:
        cmd = [sys.executable, "-m", target.split()[-1], "--help"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert res.returncode == 0, (target, res.stderr[-500:])
    return res.stdout


def _commands(text: str) -> list[tuple[str, set[str]]]:
    """``(module or bench script, options)`` of every command the text names, in code."""
    spans = [b for b in _CODE.findall(text)] + _INLINE.findall(text)
    out = []
    for span in spans:
        for line in span.splitlines():
            for name, module in SCRIPTS.items():
                line = re.sub(rf"(?<![\w/]){name}\b", f"python -m {module}", line)
            for m in _CMD.finditer(line):
                target = m.group(1).replace("-m ", "").strip()
                if target.startswith(("pneu_master", "pneu_slave", "pneu_channel", "pneu_msgs_py.recorder")):
                    continue  # nodes take --ros-args only (rclpy parses them)
                opts = set(_OPTION.findall(m.group(2))) - {"--ros-args", "--help"}
                out.append((target, opts))
    return out


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_command_option_exists(doc: Path) -> None:
    missing = []
    for target, opts in _commands(doc.read_text()):
        if not (target.startswith("bench/") or target.startswith(("pneu_sim.", "pneu_msgs_py."))):
            continue
        text = _help(target)
        missing += [(target, o) for o in sorted(opts) if o not in text]
    assert not missing, missing


GUIDES = ["reproducing-the-paper.md", "model-and-control.md", "node-graph.md", "deployment.md", "development.md"]
README_LIMIT_CHARS = 12_000


def test_readme_is_an_entry_page_and_the_guides_exist() -> None:
    text = (ROOT / "README.md").read_text()
    assert len(text) <= README_LIMIT_CHARS, f"README.md has {len(text)} characters (at most {README_LIMIT_CHARS})"
    missing = [g for g in GUIDES if not (ROOT / "docs" / g).is_file()]
    assert not missing, missing
    linked = set(re.findall(r"\]\(docs/([\w-]+\.md)", text))
    assert set(GUIDES) <= linked, set(GUIDES) - linked


def test_readme_topic_table_is_the_contract() -> None:
    """Every topic of ``pneu_msgs_py.topics`` is in the README's table with its type, and nothing else."""
    from pneu_msgs_py import topics as T

    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Topics"):]
    section = section[:section.index("\n## ", 1)]
    table: dict[str, str] = {}
    for row in re.findall(r"^\| (`/.*?) \| `([\w/]+)` \|", section, re.M):
        for name in re.findall(r"`(/[\w/]+)`", row[0]):
            table[name] = row[1]
    assert table == {name: spec.ros_type for name, spec in T.TOPICS.items()}


def test_every_figure_is_shown_and_its_command_named() -> None:
    """Each PNG under docs/figures is shown by a guide, each shown figure exists (the link test), and every
    guide that shows one names the script that regenerates them all."""
    figures = {p.name for p in (ROOT / "docs" / "figures").glob("*.png")}
    assert figures, "no figures in docs/figures"
    shown: set[str] = set()
    for guide in (ROOT / "docs").glob("*.md"):
        text = guide.read_text()
        here = set(re.findall(r"!\[[^\]]*\]\(figures/([\w.-]+\.png)\)", text))
        if here:
            assert "scripts/docs_figures.sh" in text, f"{guide.name} shows figures but not how to regenerate them"
        shown |= here
    assert figures <= shown, figures - shown
    script = (ROOT / "scripts" / "docs_figures.sh").read_text()
    assert all(f in script for f in figures), [f for f in figures if f not in script]


def test_development_guide_shows_the_layers_of_the_layering_test() -> None:
    """docs/development.md's layer table names every module of ``tests/test_layering.py``'s map in its row."""
    sys.path.insert(0, str(ROOT / "tests"))
    try:
        from test_layering import LAYERS
    finally:
        sys.path.remove(str(ROOT / "tests"))
    text = (ROOT / "docs" / "development.md").read_text()
    rows = {m.group(1): m.group(0) for m in re.finditer(r"^\| (\w+) \|.*$", text, re.M)}
    assert [name for name, _ in LAYERS] == [n for n in rows if n in dict(LAYERS)], list(rows)
    missing = []
    for name, modules in LAYERS:
        for module in modules:
            short = module.split("/", 1)[1] if "/" in module else module
            short = short.rsplit(".", 1)[-1] if short.startswith("pneu_sim.") else short  # a folder's module
            short = short.removeprefix("pneu_msgs_py.") if short.startswith("pneu_msgs_py.") else short
            if short not in rows[name]:
                missing.append((name, module))
    assert not missing, missing


def test_no_reference_outside_the_repository() -> None:
    """Code, parameter files, benchmarks, tests and docs cite nothing a user of the repository cannot open:
    no design notes kept outside it, no issue numbers of the tracker (history goes to CHANGELOG.md)."""
    root = ROOT
    pattern = re.compile(r"DESIGN\.md|\bissues? #?\d+\b|\(issue[ :]", re.IGNORECASE)
    hits = []
    for folder in ("src", "params", "docs", "bench", "scripts", "tests"):
        for path in (root / folder).rglob("*"):
            if path.is_file() and path.suffix in (".py", ".md", ".yaml", ".sh", ".xml", ".cfg", ".txt"):
                for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                    if pattern.search(line) and path != Path(__file__).resolve():
                        hits.append(f"{path.relative_to(root)}:{n}: {line.strip()[:80]}")
    for name in ("README.md", "BENCHMARKS.md"):
        for n, line in enumerate((root / name).read_text().splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{name}:{n}: {line.strip()[:80]}")
    assert not hits, "\n".join(hits)
