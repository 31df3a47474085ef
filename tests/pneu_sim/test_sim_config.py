"""The scenario table is the one source: every artefact generated from it agrees with it.

Compared with the table (:class:`pneu_sim.config.scenario.Scenario`'s declared options): ``params/teleop.yaml``
and the docs' options table (``python -m pneu_sim.generate --check``), the parameters each node declares, the
launch file's arguments, the command lines of ``simulate``, ``orchestrate`` and ``host``, the registries'
choices, and the checks (a bad value of each option is refused once, naming its flag).
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib
import importlib.util
import sys

import pytest
import yaml
from test_sim_node_params import LAUNCH_FILE, _stubs

from pneu_sim.base.cli import run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.node_params import (
    NODES,
    OWN,
    declarations,
    launch_arguments,
    node_parameters,
    scenario_params,
    side_scenario,
    teleop_yaml,
)
from pneu_sim.config.options import options
from pneu_sim.config.registry import ARCHITECTURES, PLANTS
from pneu_sim.config.scenario import Scenario, add_arguments, scenario_from_texts
from pneu_sim.tools import generate


def test_generated_files_match_the_table() -> None:
    """``params/teleop.yaml`` and the docs' options table are what ``python -m pneu_sim.generate`` writes."""
    assert generate.command(["--check"]) == 0


def test_generate_check_names_a_stale_file(tmp_path, capsys) -> None:
    (tmp_path / "params").mkdir()
    (tmp_path / "docs").mkdir()
    (tmp_path / "params" / "teleop.yaml").write_text("stale\n")
    (tmp_path / generate.DOCS_FILE).write_text(f"# x\n{generate.BEGIN}\nold\n{generate.END}\n")
    assert generate.command(["--check", "--root", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "teleop.yaml: differs" in err and "reproducing-the-paper.md: differs" in err
    assert generate.command(["--root", str(tmp_path)]) == 0
    assert generate.command(["--check", "--root", str(tmp_path)]) == 0
    assert (tmp_path / "params" / "teleop.yaml").read_text() == teleop_yaml()
    (tmp_path / generate.DOCS_FILE).write_text("# no markers\n")
    assert run_command(generate.command, ["--check", "--root", str(tmp_path)]) == 2
    assert "no lines" in capsys.readouterr().err


def test_teleop_yaml_holds_every_declared_parameter_with_its_default_and_type() -> None:
    from pneu_sim.model.params import params_dir

    doc = yaml.safe_load((params_dir() / "teleop.yaml").read_text())
    for node in (*NODES, "pneu_recorder"):
        specs = declarations(node)
        values = doc[node]["ros__parameters"]
        assert list(values) == [s.name for s in specs], node
        for spec in specs:  # rcl types a parameter by its text: 0.0 stays a double, 0 an integer
            assert values[spec.name] == spec.default and type(values[spec.name]) is type(spec.default), spec.name


def test_each_node_declares_the_parameters_the_table_sends_it() -> None:
    for f, opt in options(Scenario):
        for param in opt.params:
            for node in param.nodes:
                spec = next(s for s in declarations(node) if s.name == param.name)
                assert spec == param.spec, (f.name, node)
    for node in NODES:
        names = [s.name for s in declarations(node)]
        assert len(names) == len(set(names)), f"{node} declares a parameter twice"
        given = node_parameters(Scenario("stiff", 0.1), params_dir="/p")[node]
        assert set(given) <= set(names), node
        own = {s.name for s in OWN[node] if s is not None}
        assert {p.name for _f, _o, p in scenario_params(node)} | own == set(names)


def test_launch_arguments_are_the_table_and_the_file_declares_them(monkeypatch) -> None:
    args = launch_arguments()
    assert [a.name for a in args] == [f.name for f, opt in options(Scenario) if opt.launch]
    by_name = {a.name: a for a in args}
    assert by_name["architecture"].choices == ARCHITECTURES.names and by_name["plant"].choices == PLANTS.names
    for name, mod in _stubs().items():
        monkeypatch.setitem(sys.modules, name, mod)
    spec = importlib.util.spec_from_file_location("teleop_launch_table", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    declared = {a.name: a.default for a in module.generate_launch_description() if hasattr(a, "default")}
    for arg in args:
        assert declared[arg.name] == arg.default, arg.name


@pytest.mark.parametrize("module", ["pneu_sim.studies.simulate", "pneu_sim.tools.orchestrate", "pneu_sim.tools.host"])
def test_the_command_lines_take_the_table_s_options(module, capsys) -> None:
    """Each command's ``--help`` names every option of the table (the help text itself is compared byte for byte
    with the commit before the table by ``bench/outputs_check.py``)."""
    with pytest.raises(SystemExit) as info:
        importlib.import_module(module).command(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for _f, opt in options(Scenario):
        assert (f" {opt.flag} " in out or f"{opt.flag}\n" in out), (module, opt.flag)
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    actions = {a.dest: a for a in parser._actions}
    for f, opt in options(Scenario):
        assert actions[f.name].default == (None if opt.positional else opt.text_default), f.name


def test_registries_give_the_choices_and_resolve_nothing_at_import() -> None:
    assert "tdpa-er" in ARCHITECTURES and ARCHITECTURES.names[0] == "4ch" and PLANTS.names == ("paper", "rig")
    with pytest.raises(ScenarioError, match="--arch: unknown architecture 'wave'; choose one of 4ch, "):
        ARCHITECTURES.entry("wave")
    with pytest.raises(ScenarioError, match="--plant: unknown plant"):
        Scenario("stiff", 0.1, plant="bench")


BAD = {"environment": "mud", "delay_s": 11.0, "jitter_s": -1.0, "loss": 1.0, "gains": None, "architecture": "wave",
       "duration_s": 0.0, "seed": -1, "order": "lifo", "outage": (1.0, 0.0), "enable_at": None, "plant": "bench",
       "hose_m": 51.0, "hose_master_m": -2.0, "hose_slave_m": 99.0, "supply_Pa": 1.0, "motion": "wave",
       "sensor_noise": -0.5}
"""A refused value of each field (None: checked elsewhere: a gain set by the model, re-enables by the duration)."""


@pytest.mark.parametrize("field", [f.name for f, _opt in options(Scenario)])
def test_a_bad_value_is_refused_once_naming_its_flag(field) -> None:
    opt = dict((f.name, o) for f, o in options(Scenario))[field]
    bad = BAD[field]
    if bad is None:
        pytest.skip("checked by the model (a gain set) or against another field (re-enable times)")
    base = {"environment": "stiff", "delay_s": 0.1}
    with pytest.raises(ScenarioError) as info:
        Scenario(**{**base, field: bad})
    assert info.value.argument == opt.flag


def test_texts_and_node_parameters_round_trip_to_the_scenario() -> None:
    sc = scenario_from_texts({"environment": "soft", "delay_s": "0.2", "architecture": "tdpa", "plant": "rig",
                              "hose_slave_m": "5", "hose_master_m": "0", "supply_Pa": "3e5", "seed": "4",
                              "motion": "press-hold", "gains": "exp", "outage": "1:0.5"})
    assert sc == Scenario("soft", 0.2, architecture="tdpa", plant="rig", hose_master_m=0.0, hose_slave_m=5.0,
                          supply_Pa=3e5, seed=4, motion="press-hold", gains="exp", outage=(1.0, 0.5))
    params = node_parameters(sc, params_dir="/p")
    for role in ("master", "slave"):
        node = f"pneu_{role}"
        values = {s.name: s.default for s in declarations(node)} | params[node]
        side = side_scenario(values, role)
        assert side.side_hose_m(role) == sc.side_hose_m(role)
        same = {"environment", "gains", "architecture", "seed", "plant", "supply_Pa", "motion"}
        assert {k: getattr(side, k) for k in same} == {k: getattr(sc, k) for k in same}
    with pytest.raises(ScenarioError, match="argument hose_m: "):
        side_scenario({**values, "hose_m": -0.5}, "slave")


def test_scenario_fields_are_unchanged_for_the_record() -> None:
    """The bag's ``/scenario`` record is ``asdict(scenario)``: the table keeps the fields' names and order."""
    assert [f.name for f in dataclasses.fields(Scenario)] == [
        "environment", "delay_s", "jitter_s", "loss", "gains", "architecture", "duration_s", "seed", "order",
        "outage", "enable_at", "plant", "hose_m", "hose_master_m", "hose_slave_m", "supply_Pa", "motion",
        "sensor_noise"]
