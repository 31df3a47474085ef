"""The extension points: which control laws and which plants a scenario may name, declared as data.

A registry maps a name (``--arch tdpa``, ``--plant rig``) to an :class:`Entry`: a one-line summary and where
its implementation lives (``"package.module:Name"``), with the keyword arguments it is built with (a preset).
This layer only declares them; the layer that runs them resolves the target (:meth:`Entry.resolve`):
:mod:`pneu_sim.control.law` the laws, :mod:`pneu_sim.drivers.plants` the plants.  So every list of choices
(the command lines, the launch file, the node parameters, the studies, the sweep) comes from here, and a new
law or plant is its module plus one line below (docs/development.md, "Adding a control law").  The model is
pluginlib's, which ros2_control's controllers are loaded with: a plugin is named in a declaration and loaded
by that name.
"""
from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from pneu_sim.base.errors import ScenarioError


@dataclass(frozen=True)
class Entry:
    """One registered implementation.

    Attributes
    ----------
    name : str
        What a scenario calls it (``4ch``, ``rig``).
    summary : str
        One line: what it is (the docs' tables, ``--help``).
    target : str
        ``"package.module:Name"``: the implementation, imported when :meth:`resolve` is called.
    options : mapping
        Keyword arguments the implementation is built with (a preset of a law: ``{"preset": "peb"}``).
    params : str, optional
        The section of ``params/control.yaml`` the implementation reads its parameters from
        (``passivity``); None: none.  The ``/scenario`` record holds that section.
    """

    name: str
    summary: str
    target: str
    options: Mapping[str, Any] = field(default_factory=dict)
    params: str | None = None

    def __post_init__(self) -> None:
        module, sep, attr = self.target.partition(":")
        if not (module and sep and attr):
            raise ValueError(f"registry entry {self.name!r}: target must be 'package.module:Name', got {self.target!r}")
        object.__setattr__(self, "options", MappingProxyType(dict(self.options)))

    def resolve(self) -> Any:
        """The implementation (the target's module imported, its attribute)."""
        module, _, attr = self.target.partition(":")
        return getattr(importlib.import_module(module), attr)


class Registry(Mapping[str, Entry]):
    """Named entries of one kind, in their declaration order (the order of ``--help`` and the docs).

    Parameters
    ----------
    kind : str
        What the entries are (``architecture``, ``plant``), for messages.
    flag : str
        The command-line option that names one (``--arch``): a bad name is a
        :class:`~pneu_sim.base.errors.ScenarioError` naming it.
    entries : Entry...
    """

    def __init__(self, kind: str, flag: str, *entries: Entry) -> None:
        self.kind, self.flag = kind, flag
        self._entries = {e.name: e for e in entries}
        if len(self._entries) != len(entries):
            raise ValueError(f"{kind}: a name twice")

    def __getitem__(self, name: str) -> Entry:
        return self._entries[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    @property
    def names(self) -> tuple[str, ...]:
        """Every name, in declaration order."""
        return tuple(self._entries)

    def problem(self, name: object) -> str | None:
        """Why ``name`` names no entry (None: it does)."""
        if isinstance(name, str) and name in self._entries:
            return None
        return f"unknown {self.kind} {name!r}; choose one of {', '.join(self._entries)}"

    def entry(self, name: str, flag: str | None = None) -> Entry:
        """The entry of ``name``; a ScenarioError naming ``flag`` (default :attr:`flag`) if there is none."""
        problem = self.problem(name)
        if problem is not None:
            raise ScenarioError(flag or self.flag, problem)
        return self._entries[name]


ARCHITECTURES = Registry(
    "architecture", "--arch",
    Entry("4ch", "the paper's transparent 4-channel law (Eq. 11-13), C_5 = C_6 = C_f - 1/K_F",
          "pneu_sim.control.four_channel:FourChannel", {"preset": "4ch"}),
    Entry("4ch-literal", "the 4-channel law with the paper's printed C_5 = C_6 = C_f - 1 (1 read as 1 V/N)",
          "pneu_sim.control.four_channel:FourChannel", {"preset": "4ch-literal"}),
    Entry("peb", "position error based: the position channels only", "pneu_sim.control.four_channel:FourChannel",
          {"preset": "peb"}),
    Entry("dfr", "direct force reflection: the slave tracks the master's position, the master the force error",
          "pneu_sim.control.four_channel:FourChannel", {"preset": "dfr"}),
    Entry("tdpa", "4ch with time-domain passivity control on the channel", "pneu_sim.control.tdpa:Tdpa",
          {"energy_reflection": False}, params="passivity"),
    Entry("tdpa-er", "tdpa with energy reflection", "pneu_sim.control.tdpa:Tdpa", {"energy_reflection": True},
          params="passivity"),
)
"""The control laws (:class:`pneu_sim.control.law.ControlLaw`) a scenario may name (``--arch``)."""

PLANTS = Registry(
    "plant", "--plant",
    Entry("paper", "the paper's model (Eq. 1-4): viscous friction only, no leakage, exact sensors",
          "pneu_sim.drivers.plants:PaperPlant"),
    Entry("rig", "the real rig: the paper's model with the friction, leakage, sensors and spool lag of "
          "`params/rig.yaml`", "pneu_sim.drivers.plants:RigPlant"),
)
"""The simulated plants (:class:`pneu_sim.drivers.plants.Plant`) a scenario may name (``--plant``)."""
