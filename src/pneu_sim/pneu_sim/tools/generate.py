"""Write the files generated from the scenario table: ``params/teleop.yaml`` and the docs' options table.

``python -m pneu_sim.generate [--check] [--root DIR]``

The scenario table (:class:`pneu_sim.config.scenario.Scenario`, one declared option per field) and the nodes'
own parameters (:mod:`pneu_sim.config.node_params`) are the one source of each option's flag, default, range,
choices, description and the nodes it reaches.  This writes what a user reads of them outside the code:

* ``params/teleop.yaml``: every parameter each node declares, with its default and description
  (:func:`pneu_sim.config.node_params.teleop_yaml`);
* the options table of ``docs/reproducing-the-paper.md``, between the lines :data:`BEGIN` and :data:`END`
  (:func:`pneu_sim.config.options.markdown_table`).

``--check`` writes nothing: it names every file that differs from what it would write and exits 1 (0 if none
does); a test runs it.  ``--root`` is the checkout (default: the one holding ``params/``).  Exit code 2, one
line, for a checkout without the files.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pneu_sim.base.cli import run_command, write_atomic
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.node_params import teleop_yaml
from pneu_sim.config.options import markdown_table
from pneu_sim.config.scenario import Scenario
from pneu_sim.model.params import params_dir

DOCS_FILE = Path("docs") / "reproducing-the-paper.md"
TELEOP_FILE = Path("params") / "teleop.yaml"
BEGIN = "<!-- options: generated from the scenario table by `python -m pneu_sim.generate`; edit the table -->"
END = "<!-- /options -->"


def with_table(text: str, table: str, where: str) -> str:
    """``text`` with the lines between :data:`BEGIN` and :data:`END` replaced by ``table``.

    Raises
    ------
    ScenarioError
        ``text`` lacks either line (naming ``where``).
    """
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise ScenarioError(where, f"no lines {BEGIN!r} ... {END!r} around the options table")
    return text[:start + len(BEGIN)] + "\n" + table + text[end:]


def generated(root: Path) -> dict[Path, str]:
    """Each generated file under ``root`` and the text it should hold."""
    docs = root / DOCS_FILE
    if not docs.is_file():
        raise ScenarioError("--root", f"{docs} not found (a checkout of the project?)")
    return {root / TELEOP_FILE: teleop_yaml(),
            docs: with_table(docs.read_text(encoding="utf-8"), markdown_table(Scenario), str(docs))}


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.generate", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 naming each stale file")
    parser.add_argument("--root", type=Path, default=None, metavar="DIR",
                        help="the checkout (default: the one holding params/)")
    args = parser.parse_args(argv)
    root = args.root if args.root is not None else params_dir().parent
    files = generated(root)
    stale = [path for path, text in files.items()
             if not path.is_file() or path.read_text(encoding="utf-8") != text]
    if args.check:
        for path in stale:
            print(f"{path}: differs from the scenario table (python -m pneu_sim.generate writes it)", file=sys.stderr)
        return 1 if stale else 0
    for path in stale:
        write_atomic(path, files[path].encode("utf-8"))
        print(f"wrote {path}", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
