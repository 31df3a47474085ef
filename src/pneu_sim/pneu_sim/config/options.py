"""Declared options: one declaration per scenario field, from which the command lines, the nodes' parameters,
the launch file's arguments, ``params/teleop.yaml`` and the docs' options table are made.

An :class:`Option` sits in the metadata of a field of :class:`pneu_sim.config.scenario.Scenario`
(:func:`option`); the dataclass gives the field's name, type and default, the option the rest: its command-line
flag, its help and docs line, its unit, the check of a value, how a text becomes a value, and the node
parameters it becomes (:class:`NodeParam`).  :func:`options` lists them in field order; every tool reads them
from there (generated, not copied: ``tests/pneu_sim/config/test_config_options.py`` compares every artefact
with the table).

The text parsers take ``(flag, text)`` and raise :class:`~pneu_sim.base.errors.ScenarioError` naming the flag,
so a bad value is one line and exit code 2 wherever it was typed (a command line, a launch argument).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from pneu_msgs_py.parameters import ParamSpec
from pneu_sim.base.errors import ScenarioError

Parse = Callable[[str, str], Any]
"""``parse(flag, text) -> value``: a text as typed into a field's value; a ScenarioError naming ``flag``."""
Check = Callable[[Any], "str | None"]
"""``check(value) -> problem``: why a value is refused (None: accepted)."""


def parse_text(_flag: str, text: str) -> str:
    """A text as it is."""
    return str(text)


def parse_number(flag: str, text: str) -> float:
    """A float; ``not a number: 'x'`` otherwise."""
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ScenarioError(flag, f"not a number: {text!r}") from None


def parse_integer(flag: str, text: str) -> int:
    """An int; ``not an integer: 'x'`` otherwise."""
    try:
        return int(text)
    except (TypeError, ValueError):
        raise ScenarioError(flag, f"not an integer: {text!r}") from None


def parse_optional_number(flag: str, text: str) -> float | None:
    """A float, or None for an empty text (the parameter files' value)."""
    return None if str(text).strip() == "" else parse_number(flag, text)


def parse_interval(flag: str, text: str) -> tuple[float, float] | None:
    """``"START:LENGTH"`` (s) as a tuple; an empty text: None."""
    if str(text).strip() == "":
        return None
    parts = str(text).split(":")
    if len(parts) != 2:
        raise ScenarioError(flag, f"expected START:LENGTH in seconds, got {text!r}")
    return parse_number(flag, parts[0]), parse_number(flag, parts[1])


def parse_times(flag: str, text: str) -> tuple[float, ...]:
    """``"S[,S...]"`` (s) as a tuple; an empty text: ``()``."""
    return tuple(parse_number(flag, x) for x in str(text).split(",")) if str(text).strip() else ()


@dataclass(frozen=True)
class NodeParam:
    """A node parameter that a scenario sets (or one of a node's own, with ``of`` None).

    Attributes
    ----------
    spec : ParamSpec
        Its declaration: name, default (whose type is the parameter's), description, range, choices.
    nodes : tuple of str
        The nodes that declare it (``pneu_master``, ``pneu_slave``, ``pneu_channel``).
    of : callable, optional
        ``of(scenario, role) -> value``: what a scenario gives it on the side ``role`` (``master``, ``slave``,
        ``channel``); None: a node's own parameter, not the scenario's.
    back : callable, optional
        ``back(value) -> field value``: the node's value as the scenario field's (the inverse of ``of`` on one
        side: -1 back to None); None: the value as it is.
    per_side : bool
        The sides may differ in it (a hose length); False: two hosts running one scenario must give both sides
        the same value (``pneu_sim.host`` checks it).
    """

    spec: ParamSpec
    nodes: tuple[str, ...]
    of: Callable[[Any, str], Any] | None = None
    back: Callable[[Any], Any] | None = None
    per_side: bool = False

    @property
    def name(self) -> str:
        return self.spec.name


@dataclass(frozen=True)
class Option:
    """How a scenario field is typed, checked, documented and handed to the nodes.

    Attributes
    ----------
    flag : str
        The command-line flag (``--jitter``), or the metavar of a positional argument (``ENV``).
    help : str
        The ``--help`` line.
    doc : str
        The docs' line (Markdown; the options table of docs/reproducing-the-paper.md).
    metavar : str, optional
        The value's name in ``--help`` (``S``); a positional's is its flag.
    text_default : str, optional
        The command line's default as text (None: the field's default without a text, as ``--outage``).
    parse : callable
        ``parse(flag, text) -> value`` (:data:`Parse`).
    check : callable, optional
        ``check(value) -> problem or None`` (:data:`Check`), run when a scenario is built.
    unit : str
        The value's unit (``s``, ``m``, ``Pa``; empty for none).
    choices : tuple of str
        The values it may take, for the docs and the launch file (the registries' names, ...).
    params : tuple of NodeParam
        The node parameters it sets.
    launch : bool
        A launch argument of ``teleop.launch.py`` (named after the field; its text parsed by ``parse``).
    reaches : tuple of str
        The sides it reaches through another field's node parameter (a side's hose: ``hose_m``), for the docs;
        empty: the nodes of ``params``.
    """

    flag: str
    help: str
    doc: str
    metavar: str | None = None
    text_default: str | None = None
    parse: Parse = parse_number
    check: Check | None = None
    unit: str = ""
    choices: tuple[str, ...] = ()
    params: tuple[NodeParam, ...] = ()
    launch: bool = True
    reaches: tuple[str, ...] = ()

    @property
    def positional(self) -> bool:
        return not self.flag.startswith("-")


OPTION_KEY = "pneu_option"
"""The metadata key of a field's :class:`Option`."""


def option(default: Any = dataclasses.MISSING, **kw: Any) -> Any:
    """A dataclass field with an :class:`Option` (``kw``) and ``default`` (none: a required field)."""
    meta = {OPTION_KEY: Option(**kw)}
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def options(cls: type) -> list[tuple[dataclasses.Field, Option]]:
    """``(field, option)`` of every declared field of dataclass ``cls``, in field order."""
    return [(f, f.metadata[OPTION_KEY]) for f in dataclasses.fields(cls) if OPTION_KEY in f.metadata]


def choice_of(names: Sequence[str], kind: str) -> Check:
    """The check ``unknown <kind> 'x'; choose one of a, b`` for a value outside ``names``."""
    def check(value: Any) -> str | None:
        return None if value in names else f"unknown {kind} {value!r}; choose one of {', '.join(names)}"
    return check


def finite_seconds(value: Any) -> str | None:
    """A finite number of seconds >= 0."""
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            and value >= 0.0):
        return f"must be a finite number of seconds >= 0, got {value!r}"
    return None


def sentinel(value: float | None, unset: float = -1.0) -> float:
    """A node's value of an optional number: ``unset`` for None (the parameter file's)."""
    return unset if value is None else float(value)


def unsentinel(value: float, unset: float = -1.0) -> float | None:
    """The inverse of :func:`sentinel`."""
    return None if value == unset else float(value)


def markdown_table(cls: type) -> str:
    """The docs' table of ``cls``'s options: the argument (its values), its default, what it is, where it goes.

    ``reaches``: the nodes whose parameters it sets (``master``, ``slave``, ``channel``); ``orchestrator``: the
    command that runs the scenario carries it out itself (a re-enable), no node parameter.
    """
    rows = ["| argument | default | meaning | reaches |", "| --- | --- | --- | --- |"]
    for f, opt in options(cls):
        if opt.positional:
            name = opt.flag
        elif opt.choices:
            name = f"{opt.flag} {'|'.join(opt.choices)}"
        else:
            name = f"{opt.flag} {opt.metavar}" if opt.metavar else opt.flag
        if f.default is dataclasses.MISSING:
            default = "required"
        else:
            default = f"`{opt.text_default}`" if opt.text_default is not None else "-"
        nodes = opt.reaches or tuple(n.removeprefix("pneu_") for n in ("pneu_master", "pneu_slave", "pneu_channel")
                                     if any(n in prm.nodes for prm in opt.params))
        reaches = ", ".join(nodes) if nodes else "orchestrator"
        cell = f"`{name}`".replace("|", "\\|")
        rows.append(f"| {cell} | {default} | {opt.doc} | {reaches} |")
    return "\n".join(rows) + "\n"
