"""The nodes' parameters: declared once, from the scenario table and the nodes' own, and one map from a scenario.

Each node declares :func:`declarations` of its name: its own parameters (:data:`OWN`: where the parameter
files are, how it starts, its priority, driver and live gains) and the scenario's that reach it (each
:class:`~pneu_sim.config.options.NodeParam` of :class:`~pneu_sim.config.scenario.Scenario`'s options).
From the same table come:

* :func:`node_parameters`: the values a scenario gives each node; ``python -m pneu_sim.orchestrate`` turns
  them into ``-p name:=value`` arguments, ``teleop.launch.py`` into the nodes' parameter dictionaries;
* :func:`launch_arguments` and :func:`scenario_from_launch`: the launch file's arguments (one per scenario
  field, its text parsed as on the command line) and the scenario they make;
* :func:`side_scenario`: a side node's scenario, read back from its parameters (what it builds its side
  from, so an option that reaches the sides needs no code in the node);
* :func:`teleop_yaml`: ``params/teleop.yaml``, every parameter with its default and description
  (``python -m pneu_sim.generate`` writes it; a test compares).
"""
from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from typing import Any

from pneu_msgs_py.parameters import RECORDER_PARAMETERS, START_AT_PARAMETER, START_PARAMETER, ParamSpec
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.options import NodeParam, Option, options, parse_number
from pneu_sim.config.scenario import CHANNEL, MAX_DURATION_S, SIDES, Scenario, scenario_from_texts

NODES = ("pneu_channel", "pneu_slave", "pneu_master")
"""The nodes a scenario parameterizes, in start order (the recorder takes only its output)."""
ROLE_OF = {"pneu_master": "master", "pneu_slave": "slave", "pneu_channel": "channel"}
"""Each node's side, as a NodeParam's ``of`` is given it."""
MAX_POSITION_GAIN = 1e4
"""Largest C_y a node accepts, V/m (12x the paper's 800)."""
MAX_FORCE_GAIN = 100.0
"""Largest C_f a node accepts, V/N (25x the paper's 4)."""
SCENARIO = None
"""In :data:`OWN`: where the scenario's parameters go in a node's declaration order."""

_SIDE_OWN: tuple[ParamSpec | None, ...] = (
    ParamSpec("params_dir", "", "model parameter directory ('' = the project's params/)"),
    SCENARIO,
    START_PARAMETER,
    START_AT_PARAMETER,
    ParamSpec("rt_priority", 0, "SCHED_FIFO priority of the loop (middleware threads one above; 0: normal "
              "scheduler)", low=0, high=98),
    ParamSpec("session", "", "the run's id (header.frame_id); samples of another session are rejected"),
    ParamSpec("driver", "sim", "sim (the simulated cylinder) or serial:PORT (an analog I/O board)"),
    ParamSpec("driver_timeout_s", 0.005, "longest wait for the board's reply, s; beyond it: driver fault, safe hold",
              low=1e-4, high=1.0),
    ParamSpec("position_gain_V_per_m", -1.0, f"C_y, V/m, > 0 and at most {MAX_POSITION_GAIN:g} (-1: the gain set's); "
              "changes while running, ramped in over gain_ramp_s; set it on both sides", read_only=False,
              low=-1.0, high=MAX_POSITION_GAIN),
    ParamSpec("force_gain_V_per_N", -1.0, f"C_f, V/N, > 0 and at most {MAX_FORCE_GAIN:g} (-1: the gain set's); changes "
              "while running, ramped in over gain_ramp_s; set it on both sides", read_only=False,
              low=-1.0, high=MAX_FORCE_GAIN),
    ParamSpec("gain_ramp_s", 0.5, "a gain change moves linearly from the old value to the new over this time, s "
              "(bumpless: the command moves by dC * error spread over it)", low=0.0, high=10.0),
)
OWN: dict[str, tuple[ParamSpec | None, ...]] = {
    "pneu_master": _SIDE_OWN,
    "pneu_slave": _SIDE_OWN,
    "pneu_channel": (
        SCENARIO,
        START_PARAMETER,
        START_AT_PARAMETER,
        ParamSpec("rt_priority", 0, "SCHED_FIFO priority of the relay thread (middleware threads one above; "
                  "0: normal scheduler)", low=0, high=98),
    ),
    "pneu_recorder": RECORDER_PARAMETERS,
}
"""Each node's own parameters, in its declaration order (:data:`SCENARIO`: the scenario's there)."""


def scenario_params(node: str) -> list[tuple[str, Option, NodeParam]]:
    """``(field name, option, node parameter)`` of every scenario parameter ``node`` declares, in field order."""
    return [(f.name, opt, p) for f, opt in options(Scenario) for p in opt.params if node in p.nodes]


def declarations(node: str) -> tuple[ParamSpec, ...]:
    """Every parameter ``node`` declares, in order: its own, the scenario's where :data:`OWN` puts them."""
    out: list[ParamSpec] = []
    for spec in OWN[node]:
        out.extend(p.spec for _f, _o, p in scenario_params(node)) if spec is SCENARIO else out.append(spec)
    return tuple(out)


def node_parameters(scenario: Scenario, *, params_dir: str, session: str = "", start: str = "stdin",
                    rt_priority: int | None = None, drivers: Mapping[str, str] | None = None,
                    driver_timeout_s: float | None = None) -> dict[str, dict[str, Any]]:
    """The parameters each node of ``scenario`` takes, by node name (:data:`NODES`).

    Parameters
    ----------
    scenario : Scenario
    params_dir : str
        The parameter directory the sides load their model from.
    session : str
        The run's id (``header.frame_id``): always a string, also when it is all digits.
    start : str
        ``stdin`` (the orchestrator releases the nodes), ``lifecycle`` (a lifecycle client activates them:
        ``pneu_sim.host``) or ``auto`` (they start once matched).
    rt_priority : int, optional
        The sides' real-time priority (0: none).
    drivers : mapping, optional
        Driver per side (``master``, ``slave``).
    driver_timeout_s : float, optional
        The sides' driver deadline, s.

    What is not given (None, a side missing from ``drivers``) is left to the parameter files.
    """
    drivers = drivers or {}
    out: dict[str, dict[str, Any]] = {}
    for node in NODES:
        role = ROLE_OF[node]
        values = {p.name: p.of(scenario, role) for _f, _o, p in scenario_params(node) if p.of is not None}
        values["start"] = start
        if node in SIDES:
            values.update(params_dir=str(params_dir), session=str(session))
            if driver_timeout_s is not None:
                values["driver_timeout_s"] = float(driver_timeout_s)
            if rt_priority is not None:
                values["rt_priority"] = int(rt_priority)
            if role in drivers:
                values["driver"] = drivers[role]
        out[node] = values
    return out


def side_scenario(values: Mapping[str, Any], role: str) -> Scenario:
    """The scenario a side node's parameters ``values`` (name -> value) describe, as far as the side needs it.

    Each scenario parameter of the side that maps back to its field (``NodeParam.back``) gives that field; the
    others keep their defaults (the delay the side expects, its run's length and its hoses per side are the
    node's own: ``expected_delay_s``, ``duration_s``, ``hose_m``).  Raises :class:`ScenarioError` naming the
    node parameter.
    """
    node = f"pneu_{role}"
    fields: dict[str, Any] = {}
    flags: dict[str, str] = {}
    for name, opt, p in scenario_params(node):
        if p.back is not None:
            fields[name] = p.back(values[p.name])
            flags[opt.flag] = p.name
    try:
        return Scenario(delay_s=0.0, **fields)
    except ScenarioError as exc:
        raise ScenarioError(flags.get(exc.argument, exc.argument), exc.reason) from None


def on_both_hosts() -> tuple[str, ...]:
    """The side parameters two hosts running one scenario must agree on (``pneu_sim.host`` checks the master's
    against the slave host's): every scenario parameter of the sides but the per-side ones, and the session."""
    return (*(p.name for _f, _o, p in scenario_params(SIDES[0]) if not p.per_side), "session")


LAUNCH_DEFAULTS = {"environment": "stiff", "delay_s": "0.1"}
"""The launch file's defaults of the scenario's required fields."""


@dataclasses.dataclass(frozen=True)
class LaunchArgument:
    """One argument of ``teleop.launch.py``: its name, default text, description and choices."""

    name: str
    default: str
    description: str
    choices: tuple[str, ...] = ()


def launch_arguments() -> tuple[LaunchArgument, ...]:
    """The scenario's launch arguments: one per field (but the orchestrator's ``enable_at``), named after it, its
    text read as the command line reads its flag's; an empty default is the field's (the parameter files')."""
    out = []
    for f, opt in options(Scenario):
        if not opt.launch:
            continue
        default = LAUNCH_DEFAULTS.get(f.name, opt.text_default or "")
        extra = " (0: until stopped)" if f.name == "duration_s" else ""
        out.append(LaunchArgument(f.name, default, f"{opt.help}{extra} [{opt.flag}]", opt.choices))
    return tuple(out)


def scenario_from_launch(args: Mapping[str, str]) -> Scenario:
    """The scenario of ``teleop.launch.py``'s arguments (text, as ``name:=value`` gives them).

    Each text is read as its command-line flag's (an empty one: the field's default); ``duration_s`` 0 (until
    stopped) is checked as :data:`~pneu_sim.config.scenario.MAX_DURATION_S` (:func:`launch_parameters` gives
    the nodes the 0).  Raises :class:`ScenarioError` naming the launch argument.
    """
    texts: dict[str, str | None] = {}
    for arg in launch_arguments():
        text = str(args.get(arg.name, arg.default)).strip()
        texts[arg.name] = text if text != "" else None
    flags = {opt.flag: f.name for f, opt in options(Scenario)}
    try:
        if _until_stopped(args):
            texts["duration_s"] = repr(MAX_DURATION_S)
        return scenario_from_texts(texts)
    except ScenarioError as exc:
        raise ScenarioError(flags.get(exc.argument, exc.argument), exc.reason) from None


def _until_stopped(args: Mapping[str, str]) -> bool:
    """``duration_s:=0``: every node runs until stopped."""
    text = str(args.get("duration_s", "")).strip()
    return text != "" and parse_number("--duration", text) == 0.0


CHANNEL_OVERRUN_S = 2.0
"""A launched channel runs this much longer than the sides (each node starts once its peers are matched, the
channel first): the sides' last samples still cross it; the launch ends when a side ends."""


def launch_parameters(args: Mapping[str, str], *, params_dir: str, session: str = "", rt_priority: int | None = None,
                      drivers: Mapping[str, str] | None = None) -> dict[str, dict[str, Any]]:
    """Each node's parameters for ``teleop.launch.py``'s arguments: :func:`node_parameters` of
    :func:`scenario_from_launch`, started when matched (``start: auto``), the channel's duration
    :data:`CHANNEL_OVERRUN_S` beyond the sides', ``duration_s:=0`` kept as 0 (every node runs until stopped)."""
    scenario = scenario_from_launch(args)
    params = node_parameters(scenario, params_dir=params_dir, session=session, start="auto",
                             rt_priority=rt_priority, drivers=drivers)
    forever = _until_stopped(args)
    for node in params.values():
        if forever:
            node["duration_s"] = 0.0
    params[CHANNEL[0]]["duration_s"] = 0.0 if forever else float(scenario.duration_s) + CHANNEL_OVERRUN_S
    if rt_priority is not None:  # the channel two above the sides (the orchestrator's ladder)
        params[CHANNEL[0]]["rt_priority"] = int(rt_priority) + 2 if rt_priority > 0 else 0
    return params


def _yaml_value(value: bool | int | float | str) -> str:
    """A default as a ROS 2 parameter file writes it (a double always with a dot: rcl types it by the text)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    return json.dumps(value) if (value == "" or not value.replace("-", "").replace("_", "").isalnum()) else value


TELEOP_HEADER = """\
# Node parameters of the teleoperation graph (ROS 2 parameter-file form): every parameter each node declares,
# with its default and what it is. Generated from the scenario table (pneu_sim/config/scenario.py) and the
# nodes' own parameters (pneu_sim/config/node_params.py) by `python -m pneu_sim.generate`; a test checks it.
# `python -m pneu_sim.orchestrate` passes this file to every node first and the scenario's values after it
# (-p name:=value); `ros2 launch pneu_sim teleop.launch.py` passes the launch arguments. Model parameters
# (plant, valve, hand, environments, gains) are in the other files of this directory, read through `params_dir`.
"""


def teleop_yaml() -> str:
    """``params/teleop.yaml``: each node's section, every parameter with its default, its description above."""
    lines = [TELEOP_HEADER.rstrip("\n")]
    for node in ("pneu_master", "pneu_slave", "pneu_channel", "pneu_recorder"):
        lines += [f"{node}:", "  ros__parameters:"]
        for spec in declarations(node):
            lines.append(f"    # {spec.description}")
            lines.append(f"    {spec.name}: {_yaml_value(spec.default)}")
    return "\n".join(lines) + "\n"
