"""Parameter files: every bad value is refused with the file and the dotted key."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from pneu_sim.base.errors import ParameterError
from pneu_sim.config.loader import load_model


def _edit(path: Path, pattern: str, repl: str) -> None:
    text = path.read_text()
    new, n = re.subn(pattern, repl, text, count=1, flags=re.M)
    assert n == 1, pattern
    path.write_text(new)


@pytest.mark.parametrize("file, pattern, repl, key", [
    ("plant.yaml", r"^\s*mass_kg: .*$", "      mass_kg: -0.5", "plant.mass_kg"),
    ("plant.yaml", r"^\s*piston_area_m2: .*$", "      piston_area_m2: 0.0", "plant.piston_area_m2"),
    ("plant.yaml", r"^\s*stroke_m: .*\n", "", "plant.stroke_m"),
    ("plant.yaml", r"^\s*supply_pressure_Pa: .*$", "      supply_pressure_Pa: 5.0e+4", "plant.supply_pressure_Pa"),
    ("plant.yaml", r"^\s*temperature_K: .*$", "      temperature_K: hot", "plant.temperature_K"),
    ("plant.yaml", r"^\s*mass_kg: .*$", "      mass_kg: 0.5\n      mas_kg: 0.5", "plant.mas_kg"),
    ("hand.yaml", r"^\s*stiffness_N_per_m: .*$", "      stiffness_N_per_m: -1.0", "hand.stiffness_N_per_m"),
    ("environment.yaml", r"^(\s*)mass_kg: 1000.0$", r"\1mass_kg: .nan", "environment.stiff.mass_kg"),
    ("control.yaml", r"^\s*rate_Hz: .*$", "      rate_Hz: 0.0", "control.rate_Hz"),
    ("control.yaml", r"^(\s*)force_gain_V_per_N: 4.0.*$", r"\1force_gain_V_per_N: -4.0", "gains.sim.force_gain_V_per_N"),
    ("valve_fit.yaml", r"^\s*coefficients: .*$", "      coefficients: [1.0, 2.0]", "valve_fit.coefficients"),
])
def test_bad_value_names_file_and_key(params_copy: Path, file: str, pattern: str, repl: str, key: str) -> None:
    _edit(params_copy / file, pattern, repl)
    with pytest.raises(ParameterError) as info:
        load_model(params_copy)
    assert info.value.key == key
    assert info.value.source.endswith(file)
    assert "\n" not in str(info.value)


def test_missing_file(params_copy: Path) -> None:
    (params_copy / "hand.yaml").unlink()
    with pytest.raises(ParameterError, match="hand.yaml: cannot read file"):
        load_model(params_copy)


def test_not_yaml(params_copy: Path) -> None:
    (params_copy / "plant.yaml").write_text("/**:\n  ros__parameters: [unclosed\n")
    with pytest.raises(ParameterError, match="not valid YAML"):
        load_model(params_copy)


def test_number_as_text_gets_a_hint(params_copy: Path) -> None:
    _edit(params_copy / "plant.yaml", r"^\s*supply_pressure_Pa: .*$", "      supply_pressure_Pa: 5.2e5")
    with pytest.raises(ParameterError, match=r"write exponents with a dot and a sign"):
        load_model(params_copy)


def test_node_section_overrides_wildcard(tmp_path: Path) -> None:
    from pneu_sim.model.params import read_parameter_file

    f = tmp_path / "p.yaml"
    f.write_text("/**:\n  ros__parameters:\n    a: {x: 1.0, y: 2.0}\n"
                 "pneu_slave:\n  ros__parameters:\n    a: {y: 3.0}\n")
    assert read_parameter_file(f, "pneu_slave") == {"a": {"x": 1.0, "y": 3.0}}
    assert read_parameter_file(f) == {"a": {"x": 1.0, "y": 2.0}}


def test_a_parameter_overlay_replaces_a_files_value_and_only_where_the_file_has_the_key() -> None:
    """What a node's command line gives over the model files (parameter_overlay): the key's value, validated
    as the file's would be; a key no file has changes nothing."""
    from pneu_sim.base.errors import ParameterError
    from pneu_sim.config.loader import load_model
    from pneu_sim.model.params import parameter_overlay

    base = load_model()
    with parameter_overlay({"safety.timeout_s": 0.25, "safety.nothing_s": 1.0, "nowhere.x": 2.0}):
        m = load_model()
    assert m.safety.timeout_s == 0.25 and m.safety.fade_s == base.safety.fade_s
    assert load_model().safety.timeout_s == base.safety.timeout_s  # only within the block
    with pytest.raises(ParameterError, match=r"safety\.yaml.*safety\.timeout_s"):
        with parameter_overlay({"safety.timeout_s": -1.0}):
            load_model()
