"""Analyse a recorded run: the metrics of :mod:`pneu_sim.analysis.metrics` and the paper-style figure.

``python -m pneu_sim.analyze BAG [--json] [--plot FILE.png]``

BAG is any rosbag2 MCAP directory of the topic contract: one written by
``simulate``, by ``orchestrate``, or by ``ros2 bag record -s mcap``.  The
metrics are computed by the same code as the runs print, from the same
series, so they are the figures the run itself printed.  Published counts
come from the nodes' last ``/…/status`` (mode ``stopped``) when the bag has
them, else they equal the recorded ones (the in-process simulator records
everything it publishes).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from pneu_sim.analysis import metrics as M
from pneu_sim.analysis.bagdata import run_data_from_bag
from pneu_sim.base.cli import check_writable, run_command


def analyze(bag: Path, plot: Path | None = None) -> dict:
    """Metrics of a bag (and its figure when ``plot`` is given)."""
    data = run_data_from_bag(bag)
    result = M.compute(data)
    if plot is not None:
        from pneu_sim.analysis.plots import plot_run

        plot_run(data, plot, f"{bag.name}")
    result["bag"] = str(bag)
    return result


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.analyze", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", type=Path, metavar="BAG", help="rosbag2 directory")
    parser.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    parser.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                        help="positions, forces, contact, operator force and the experienced-delay histogram")
    args = parser.parse_args(argv)
    if args.plot is not None:
        check_writable("--plot", args.plot, ".png")
    result = analyze(args.bag, args.plot)
    if args.json:
        print(json.dumps(result, sort_keys=True))
        return 0
    print(f"bag {args.bag}")
    print(M.summary(result))
    if args.plot is not None:
        print(f"plot {args.plot}")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
