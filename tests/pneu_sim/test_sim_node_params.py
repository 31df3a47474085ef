"""One map from a scenario to the nodes' parameters: the orchestrator's command lines and the launch file agree.

``launch`` and ``launch_ros`` are not on PyPI, so the launch file runs here against stand-ins of the few
classes it uses; what is compared is what it hands to each ``Node`` against what the orchestrator puts on
each node's command line, read back as rcl reads ``-p name:=value`` (YAML).
"""
from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import pytest
import yaml

from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.node_params import NODES, node_parameters, scenario_from_launch, scenario_params
from pneu_sim.config.scenario import Scenario
from pneu_sim.tools.orchestrate import node_commands

LAUNCH_FILE = Path(__file__).resolve().parents[2] / "src" / "pneu_sim" / "launch" / "teleop.launch.py"


class _Sub:
    """A substitution: ``perform(context)`` gives its text."""

    def __init__(self, fn):
        self._fn = fn

    def perform(self, context) -> str:
        return self._fn(context)


def _text(value, context) -> str:
    return value.perform(context) if isinstance(value, _Sub) else str(value)


def _stubs() -> dict[str, types.ModuleType]:
    mods = {name: types.ModuleType(name) for name in (
        "launch", "launch.actions", "launch.conditions", "launch.substitutions", "launch_ros", "launch_ros.actions",
        "launch_ros.parameter_descriptions", "launch_ros.substitutions")}

    class LaunchDescription(list):
        pass

    class DeclareLaunchArgument:
        def __init__(self, name, default_value=None, description="", **_kw):
            self.name, self.default = name, default_value

    class Action:
        def __init__(self, *args, **kw):
            self.args, self.kw = args, kw

    def LaunchConfiguration(name):  # noqa: N802 - the launch API's name
        return _Sub(lambda ctx: ctx[name])

    def PathJoinSubstitution(parts):  # noqa: N802
        return _Sub(lambda ctx: "/".join(_text(p, ctx) for p in parts))

    def PythonExpression(parts):  # noqa: N802
        return _Sub(lambda ctx: "expr")

    class ParameterValue:
        def __init__(self, value, value_type=None):
            self.value, self.value_type = value, value_type

    mods["launch"].LaunchDescription = LaunchDescription
    mods["launch.actions"].DeclareLaunchArgument = DeclareLaunchArgument
    mods["launch.actions"].ExecuteProcess = Action
    mods["launch.actions"].OpaqueFunction = Action
    mods["launch.actions"].Shutdown = Action
    mods["launch.conditions"].IfCondition = Action
    mods["launch.substitutions"].LaunchConfiguration = LaunchConfiguration
    mods["launch.substitutions"].PathJoinSubstitution = PathJoinSubstitution
    mods["launch.substitutions"].PythonExpression = PythonExpression
    mods["launch_ros.actions"].Node = Action
    mods["launch_ros.parameter_descriptions"].ParameterValue = ParameterValue
    mods["launch_ros.substitutions"].FindPackageShare = lambda pkg: "/share/" + pkg
    return mods


def _launch(monkeypatch, overrides: dict[str, str]) -> dict[str, dict]:
    """Run the launch file with ``overrides`` of its arguments: each node's parameters (typed values)."""
    for name, mod in _stubs().items():
        monkeypatch.setitem(sys.modules, name, mod)
    spec = importlib.util.spec_from_file_location("teleop_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    ld = module.generate_launch_description()
    declared = {a.name: a.default for a in ld if hasattr(a, "default")}
    context: dict[str, str] = {}

    class Context(dict):
        def __missing__(self, key):
            value = overrides[key] if key in overrides else _text(declared[key], self)
            self[key] = value
            return value

    context = Context()
    opaque = next(a for a in ld if getattr(a, "kw", {}).get("function") is not None)
    out = {}
    for node in opaque.kw["function"](context):
        if "parameters" not in node.kw:  # the recording
            out["record"] = node.kw["cmd"]
            continue
        file_params, params = node.kw["parameters"]
        out[f"{node.kw['name']} on_exit"] = node.kw.get("on_exit")
        out[node.kw["name"]] = {k: (v.value if hasattr(v, "value_type") else v) for k, v in params.items()}
        assert all(isinstance(v.value, str) for v in params.values() if hasattr(v, "value_type"))
    return out


def _orchestrated(scenario: Scenario, session: str, tmp_path: Path) -> dict[str, dict]:
    """Each node's ``-p`` values on the orchestrator's command lines, as rcl reads them (YAML)."""
    out = {}
    for child in node_commands(scenario, "/params", tmp_path / "bag", tmp_path / "scenario.json", session=session,
                               start="lifecycle"):
        if child.name not in NODES:
            continue
        argv = child.argv if hasattr(child, "argv") else child.cmd
        values = {}
        for flag, item in zip(argv, argv[1:]):
            if flag == "-p":
                name, text = item.split(":=", 1)
                values[name] = yaml.safe_load(text)
        out[child.name] = values
    return out


ORCHESTRATOR_ONLY = {"start", "rt_priority", "driver", "driver_timeout_s", "duration_s@pneu_channel"}
"""What each sets its own way: the start (the orchestrator's lifecycle, the launch file's auto), the priority
and the driver (their own defaults), the driver's deadline (the orchestrator's), the channel's duration (the
orchestrator shuts it down; a launched one ends two seconds after the sides)."""


@pytest.mark.parametrize("overrides, scenario", [
    ({}, Scenario("stiff", 0.1, duration_s=10.0)),
    ({"environment": "soft", "delay_s": "0.2", "jitter_s": "0.01", "loss": "0.05", "seed": "7", "gains": "exp",
      "architecture": "tdpa-er", "plant": "rig", "hose_slave_m": "5.0", "hose_master_m": "0.0", "supply_Pa": "3e5",
      "duration_s": "12.0", "session": "0123456789", "outage": "2.0:0.5", "order": "latest", "motion": "press-hold"},
     Scenario("soft", 0.2, jitter_s=0.01, loss=0.05, seed=7, gains="exp", architecture="tdpa-er", plant="rig",
              hose_master_m=0.0, hose_slave_m=5.0, supply_Pa=3e5, duration_s=12.0, outage=(2.0, 0.5),
              order="latest", motion="press-hold")),
])
def test_launch_file_and_orchestrator_give_the_same_parameters(monkeypatch, tmp_path, overrides, scenario) -> None:
    session = overrides.get("session", "")
    launched = _launch(monkeypatch, {"params_dir": "/params", **overrides})
    orchestrated = _orchestrated(scenario, session, tmp_path)
    assert set(NODES) <= set(launched) and set(orchestrated) == set(NODES)
    for node in NODES:
        lp, op = launched[node], orchestrated[node]

        def same(d: dict, node: str = node) -> dict:
            return {k: v for k, v in d.items() if k not in ORCHESTRATOR_ONLY and f"{k}@{node}" not in ORCHESTRATOR_ONLY
                    and k != "session"}

        assert same(op) == same(lp), node
        assert lp["start"] == "auto" and op["start"] == "lifecycle"
    # What drifted before: the expected delay (nominal + 4 jitter deviations) and the session's type.
    for side in ("pneu_master", "pneu_slave"):
        assert launched[side]["expected_delay_s"] == pytest.approx(scenario.expected_delay_ns / 1e9)
        assert orchestrated[side]["session"] == session and isinstance(orchestrated[side]["session"], str)
        assert launched[side]["session"] == (session or launched["pneu_slave"]["session"])  # '': a new one


RUN_KEYS = {"pneu_channel": {"start", "rt_priority"},
            "pneu_slave": {"params_dir", "session", "start", "rt_priority", "driver"},
            "pneu_master": {"params_dir", "session", "start", "rt_priority", "driver"}}
"""What the launch file gives each node besides the scenario's parameters: the run's own."""
EXPECTED_KEYS = {node: {p.name for _f, _o, p in scenario_params(node)} | RUN_KEYS[node] for node in NODES}
"""What the launch file gives each node: every scenario parameter the table sends it, and the run's own."""


def test_launch_gives_each_node_its_parameters_and_runs_until_stopped_with_duration_0(monkeypatch) -> None:
    launched = _launch(monkeypatch, {"params_dir": "/params"})
    assert {k: set(v) for k, v in launched.items() if k in NODES} == EXPECTED_KEYS
    assert launched["pneu_slave"]["duration_s"] == 10.0 and launched["pneu_master"]["hose_m"] == -1.0
    assert launched["pneu_channel"]["duration_s"] == 12.0  # it outlives the sides; a side's end ends the launch
    assert launched["pneu_channel"]["rt_priority"] == 22 and launched["pneu_slave"]["rt_priority"] == 20
    assert launched["pneu_master on_exit"] and launched["pneu_slave on_exit"] and not launched["pneu_channel on_exit"]
    assert launched["pneu_slave"]["driver"] == "sim"
    # a typed session of its own when none is given, the same on both sides; a new bag directory each launch
    session = launched["pneu_slave"]["session"]
    assert isinstance(session, str) and len(session) == 16 and launched["pneu_master"]["session"] == session
    again = _launch(monkeypatch, {"params_dir": "/params"})
    assert again["pneu_slave"]["session"] != session
    bag = launched["record"][launched["record"].index("-o") + 1]
    assert bag.startswith("bags/launch_stiff_0.1_") and bag.endswith("Z")
    assert launched["record"][:4] == ["ros2", "bag", "record", "-s"]
    assert "record" not in _launch(monkeypatch, {"params_dir": "/params", "record": "false"})
    forever = _launch(monkeypatch, {"params_dir": "/params", "duration_s": "0.0"})
    assert forever["pneu_slave"]["duration_s"] == forever["pneu_master"]["duration_s"] == 0.0
    assert forever["pneu_channel"]["duration_s"] == 0.0
    assert launched["pneu_channel"]["outage_length_s"] == 0.0
    cut = _launch(monkeypatch, {"params_dir": "/params", "outage": "1.0:0.2"})
    assert (cut["pneu_channel"]["outage_start_s"], cut["pneu_channel"]["outage_length_s"]) == (1.0, 0.2)


def test_launch_arguments_are_checked_like_the_command_line() -> None:
    base = {"environment": "stiff", "delay_s": "0.1", "jitter_s": "0", "loss": "0", "order": "fifo", "seed": "0",
            "gains": "sim", "architecture": "4ch", "plant": "paper", "hose_m": "", "hose_master_m": "",
            "hose_slave_m": "", "supply_Pa": "", "duration_s": "10", "outage": ""}
    sc = scenario_from_launch(base)
    assert sc.side_hose_m("master") is None and sc.supply_Pa is None and sc.outage is None
    with pytest.raises(ScenarioError, match="delay_s"):
        scenario_from_launch({**base, "delay_s": "fast"})
    with pytest.raises(ScenarioError, match="^argument loss: must be in"):
        scenario_from_launch({**base, "loss": "1.5"})
    params = node_parameters(scenario_from_launch({**base, "hose_m": "5"}), params_dir="/p")
    assert params["pneu_master"]["hose_m"] == params["pneu_slave"]["hose_m"] == 5.0
    assert "driver" not in params["pneu_master"] and "rt_priority" not in params["pneu_slave"]
