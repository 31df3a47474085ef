"""One map from a scenario to each node's parameters: the orchestrator and the launch file both use it.

:func:`node_parameters` gives, for the channel, the slave and the master, the typed parameter values a
:class:`pneu_sim.control.scenario.Scenario` asks of them (on top of ``teleop.yaml``, which each node reads first).
``python -m pneu_sim.orchestrate`` turns them into ``-p name:=value`` arguments
(:func:`pneu_msgs_py.node_runtime.param_arg`), ``teleop.launch.py`` into the nodes' parameter
dictionaries, after :func:`scenario_from_launch` has read its launch arguments (text) into a scenario
with the same checks as the command line.  So the expected delay (the nominal one plus four jitter
deviations), the hoses per side and the session id's type cannot differ between the two.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pneu_sim.base.errors import ScenarioError
from pneu_sim.control.scenario import Scenario

NODES = ("pneu_channel", "pneu_slave", "pneu_master")
"""The nodes a scenario parameterizes, in start order (the recorder takes only its output)."""
UNSET = -1.0
"""A node's value for "the parameter file's" (hose length, supply pressure)."""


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
        Driver per side.
    driver_timeout_s : float, optional
        The sides' driver deadline, s.

    What is not given (None, a side missing from ``drivers``) is left to the parameter files.
    """
    drivers = drivers or {}

    def hose(role: str) -> float:
        length = scenario.side_hose_m(role)
        return UNSET if length is None else float(length)

    common: dict[str, Any] = {
        "params_dir": str(params_dir), "gains": scenario.gains, "arch": scenario.architecture,
        "duration_s": float(scenario.duration_s), "expected_delay_s": scenario.expected_delay_ns / 1e9,
        "session": str(session), "start": start, "plant": scenario.plant, "seed": int(scenario.seed),
        "supply_Pa": UNSET if scenario.supply_Pa is None else float(scenario.supply_Pa),
        "motion": scenario.motion, "environment": scenario.environment}
    if driver_timeout_s is not None:
        common["driver_timeout_s"] = float(driver_timeout_s)
    if rt_priority is not None:
        common["rt_priority"] = int(rt_priority)

    def driver(role: str) -> dict[str, str]:
        return {"driver": drivers[role]} if role in drivers else {}

    channel: dict[str, Any] = {"delay_s": float(scenario.delay_s), "jitter_s": float(scenario.jitter_s),
                               "loss": float(scenario.loss), "order": scenario.order, "seed": int(scenario.seed),
                               "start": start}
    if scenario.outage is not None:
        channel.update(outage_start_s=float(scenario.outage[0]), outage_length_s=float(scenario.outage[1]))
    return {"pneu_channel": channel,
            "pneu_slave": {**common, "hose_m": hose("slave"), **driver("slave")},
            "pneu_master": {**common, "hose_m": hose("master"), **driver("master")}}


def _number(args: Mapping[str, str], name: str, kind=float):
    text = str(args[name]).strip()
    try:
        return kind(text)
    except ValueError:
        raise ScenarioError(name, f"expected {'a number' if kind is float else 'an integer'}, got {text!r}") from None


UNTIL_STOPPED_CHECK_S = 3600.0
"""The duration a launch's ``duration_s:=0`` (run until stopped) is checked with: the longest a scenario has."""


def scenario_from_launch(args: Mapping[str, str]) -> Scenario:
    """The scenario of ``teleop.launch.py``'s launch arguments (text, as ``name:=value`` gives them).

    ``hose_master_m``/``hose_slave_m`` (default: ``hose_m``) and ``supply_Pa`` take ``-1`` for the
    parameter files' values; an outage of length 0 is none; ``duration_s`` 0 (until stopped) is checked
    as :data:`UNTIL_STOPPED_CHECK_S` (:func:`launch_parameters` gives the nodes the 0).  The command
    line's checks apply (a delay up to 10 s).  Raises :class:`ScenarioError` naming the argument.
    """
    def length(name: str) -> float | None:
        v = _number(args, name)
        return None if v < 0 else v

    hose = length("hose_m")
    master = length("hose_master_m") if args.get("hose_master_m", "") != "" else hose
    slave = length("hose_slave_m") if args.get("hose_slave_m", "") != "" else hose
    supply = _number(args, "supply_Pa")
    outage_len = _number(args, "outage_length_s")
    duration = _number(args, "duration_s")
    return Scenario(str(args["environment"]), _number(args, "delay_s"), jitter_s=_number(args, "jitter_s"),
                    loss=_number(args, "loss"), gains=str(args["gains"]), architecture=str(args["arch"]),
                    duration_s=UNTIL_STOPPED_CHECK_S if duration == 0.0 else duration,
                    seed=_number(args, "seed", int),
                    order=str(args["order"]), plant=str(args["plant"]),
                    outage=(_number(args, "outage_start_s"), outage_len) if outage_len > 0 else None,
                    hose_master_m=master, hose_slave_m=slave, supply_Pa=None if supply < 0 else supply,
                    motion=str(args.get("motion", "cycle")))


CHANNEL_OVERRUN_S = 2.0
"""A launched channel runs this much longer than the sides (each node starts once its peers are matched, the
channel first): the sides' last samples still cross it; the launch ends when a side ends."""


def launch_parameters(args: Mapping[str, str], *, params_dir: str, session: str = "", rt_priority: int | None = None,
                      drivers: Mapping[str, str] | None = None) -> dict[str, dict[str, Any]]:
    """Each node's parameters for ``teleop.launch.py``'s arguments: :func:`node_parameters` of
    :func:`scenario_from_launch`, started when matched (``start: auto``), the channel's duration
    :data:`CHANNEL_OVERRUN_S` beyond the sides', ``duration_s:=0`` kept as 0 (every node runs until stopped)."""
    params = node_parameters(scenario_from_launch(args), params_dir=params_dir, session=session, start="auto",
                             rt_priority=rt_priority, drivers=drivers)
    duration = _number(args, "duration_s")
    for node in params.values():
        if "duration_s" in node and duration == 0.0:
            node["duration_s"] = 0.0
    params["pneu_channel"]["duration_s"] = 0.0 if duration == 0.0 else float(duration) + CHANNEL_OVERRUN_S
    if rt_priority is not None:  # the channel two above the sides (the orchestrator's ladder)
        params["pneu_channel"]["rt_priority"] = int(rt_priority) + 2 if rt_priority > 0 else 0
    return params
