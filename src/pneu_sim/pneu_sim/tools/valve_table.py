"""Write the stand-in characterization table ``(u, P, q)`` of the servovalve.

``python -m pneu_sim.valve_table [--out FILE.csv] [--points-u N] [--points-p M] [--supply P_PA]``

Samples :func:`pneu_sim.model.valve.physical_flow` with the parameters of
``params/valve.yaml`` and the supply/exhaust pressures of
``params/plant.yaml`` on a regular grid covering the rated input and
``[P_e, P_s]``, like the paper's global characterization (Fig. 2).  The
result is the input of :mod:`pneu_sim.tools.fit_valve`; a measured table of a real
valve, in the same CSV columns, replaces it.  ``--supply`` samples the same
valve at another supply pressure (the simulator's ``--supply`` refits in
memory the same way, :meth:`pneu_sim.config.loader.Model.plant_parts`).
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from pneu_sim.base.cli import run_command, write_atomic
from pneu_sim.base.errors import ScenarioError
from pneu_sim.model.params import load, params_dir
from pneu_sim.model.plant import CylinderParams
from pneu_sim.model.valve import POINTS_P, POINTS_U, ValveParams, characterization_table

HEADER = "u_V,P_Pa,q_kg_per_s"


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.valve_table", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=params_dir() / "valve_table.csv")
    parser.add_argument("--points-u", type=int, default=POINTS_U)
    parser.add_argument("--points-p", type=int, default=POINTS_P)
    parser.add_argument("--supply", default=None, metavar="P_PA",
                        help="supply pressure, Pa absolute (default: params/plant.yaml's)")
    args = parser.parse_args(argv)
    if args.points_u < 4 or args.points_p < 4:
        raise ScenarioError("--points-u/--points-p", "need at least 4 points each")
    base = params_dir()
    valve = load(ValveParams, base / "valve.yaml", "valve")
    plant = load(CylinderParams, base / "plant.yaml", "plant")
    if args.supply is not None:
        try:
            supply = float(args.supply)
        except ValueError:
            raise ScenarioError("--supply", f"not a number: {args.supply!r}") from None
        if not supply > plant.exhaust_pressure_Pa:
            raise ScenarioError("--supply", f"must exceed the exhaust pressure {plant.exhaust_pressure_Pa:g} Pa")
        plant = dataclasses.replace(plant, supply_pressure_Pa=supply)
    rows = characterization_table(valve, plant, args.points_u, args.points_p)
    text = HEADER + "\n" + "".join(f"{u:.6g},{p:.8g},{q:.10e}\n" for u, p, q in rows)
    write_atomic(args.out, text)
    print(f"wrote {len(rows)} samples to {args.out}")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
