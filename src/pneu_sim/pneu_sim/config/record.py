"""The record of a run: the scenario and every parameter it ran with, as published on ``/scenario``."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict
from typing import Any

import yaml

from pneu_sim.config.loader import Model
from pneu_sim.config.scenario import Scenario
from pneu_sim.model.rig import ROLES, hoses


def scenario_yaml(scenario: Scenario, model: Model, parts: Mapping[str, Any]) -> str:
    """The scenario and every parameter, as the YAML published on ``/scenario``.

    ``parts`` is what the scenario's control law and plant record of themselves, merged into ``model``
    (:meth:`pneu_sim.control.law.ControlLaw.record`: its gains as ``controller`` and its own parameter section;
    :meth:`pneu_sim.drivers.plants.Plant.record`: the rig's parameters): :func:`pneu_sim.drivers.sides.run_record`.
    """
    cylinder, valve = model.plant_parts(scenario.supply_Pa)
    doc: dict[str, Any] = {
        "scenario": asdict(scenario),
        "model": {
            "plant": asdict(cylinder),
            "valve_fit": {**asdict(valve), "coefficients": list(valve.coefficients)},
            "hand": asdict(model.hand),
            "environment": asdict(model.environments[scenario.environment]),
            "rate_Hz": model.rate_Hz,
            "substeps": model.substeps,
            "safety": asdict(model.safety),
            "lines": {role: asdict(hoses(model.lines, scenario.side_hose_m(role))) for role in ROLES},
            **parts,
        },
    }
    return yaml.safe_dump(doc, sort_keys=True)
