"""The control-law interface: what a bilateral law declares, and how a scenario's law is built by name.

A law (``--arch``, :data:`pneu_sim.config.registry.ARCHITECTURES`) is a subclass of :class:`ControlLaw` in a
module of its own; one instance runs each side.  It declares:

* its master and slave commands (:meth:`ControlLaw.master_command`, :meth:`ControlLaw.slave_command`): the
  valve input (V, before the mode's limit) from the side's reading and the other side's latest sample, with
  the *coupling weight* ``w`` the supervisor hands it (:mod:`pneu_sim.control.safety`: 1 while running, less
  while a side fades the other side in or out, the remote position then taken ``w`` of the way from an
  anchor);
* its sample layout (:attr:`ControlLaw.layout`): what its samples carry beyond position, velocity and force,
  as extra joints of the ``JointState`` (:class:`SampleLayout`);
* its parameters: a section of ``control.yaml`` (the registry entry's ``params``), read with
  :meth:`pneu_sim.config.loader.Model.law_params`;
* its linearization for the stability studies (:meth:`ControlLaw.linear`): the general linear 4-channel law
  (:class:`pneu_sim.control.four_channel.FourChannelGains`) it is, or runs underneath (:attr:`ControlLaw.exact`).

The supervisor keeps the modes (running, safe hold, the fades, the gain ramp) and calls the law; the sides
(:mod:`pneu_sim.drivers.sides`) serialize what the layout says.  :func:`build_law` makes a side's law from its
registry name.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

from pneu_sim.config.loader import GainSet, Model
from pneu_sim.config.registry import ARCHITECTURES, Entry

ROLES = ("master", "slave")


class Remote(NamedTuple):
    """A state sample of the other side as received: stamp (ns), position (m), velocity (m/s), force (N), and
    the values its law adds (:attr:`ControlLaw.layout`, in the layout's order; empty for the 4-channel law)."""

    stamp_ns: int
    position_m: float
    velocity_m_per_s: float
    force_N: float
    extras: tuple[float, ...] = ()


@dataclass(frozen=True)
class ExtraJoint:
    """A joint a law adds to its side's ``JointState``: its name's suffix and the law values it carries in its
    position, velocity and effort (None: 0).

    Attributes
    ----------
    suffix : str
        The joint is named ``<role><suffix>`` (``slave_energy``).
    position, velocity, effort : str, optional
        Names of the law's values in that slot (J, ...), or None.
    """

    suffix: str
    position: str | None = None
    velocity: str | None = None
    effort: str | None = None

    @property
    def values(self) -> tuple[str, ...]:
        """The law values this joint carries, in slot order."""
        return tuple(v for v in (self.position, self.velocity, self.effort) if v is not None)


@dataclass(frozen=True)
class SampleLayout:
    """What a law's samples carry beyond the device's position, velocity and force: extra joints.

    The values are sent in the order of :attr:`values` (joint by joint, position, velocity, effort), which is
    the order of :attr:`Remote.extras`.
    """

    joints: tuple[ExtraJoint, ...] = ()

    @property
    def values(self) -> tuple[str, ...]:
        return tuple(v for j in self.joints for v in j.values)

    def names(self, role: str) -> tuple[str, ...]:
        """The ``JointState.name`` of ``role``'s samples."""
        return (role, *(role + j.suffix for j in self.joints))

    def slots(self) -> tuple[tuple[int | None, int | None, int | None], ...]:
        """For each extra joint, the index in :attr:`values` of its position, velocity and effort (None: 0)."""
        index = {name: i for i, name in enumerate(self.values)}
        return tuple(tuple(None if v is None else index[v] for v in (j.position, j.velocity, j.effort))  # type: ignore[misc]
                     for j in self.joints)


def clamp(u: float, limit: float) -> float:
    """``u`` limited to ``±limit``; 0 V (the valve's null) for a NaN or an infinity that got through."""
    if not math.isfinite(u):
        return 0.0
    return limit if u > limit else (-limit if u < -limit else u)


def blend(a: Any, b: Any, w: float) -> Any:
    """``(1 - w) a + w b`` field by field of two gain dataclasses of one law (``w`` in [0, 1]): a step of a
    gain ramp.  The float fields are mixed, but those the class lists in ``FIXED`` (the valve's rated input);
    those and every other field must be the same in both (a ValueError naming the field otherwise).  The ramp
    keeps every linear relation both ends share (``C_1 = C_s``, ``C_2 = C_3``, ``C_m = -C_4``), so a ramp
    between two gain sets of one law is a valid set at each step."""
    if type(a) is not type(b):
        raise ValueError("blend: the two gain sets are of different laws")
    if not 0.0 <= w <= 1.0:
        raise ValueError(f"blend: w must lie in [0, 1], got {w!r}")
    fixed = getattr(a, "FIXED", ())
    mixed = {}
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, float) and f.name not in fixed:
            mixed[f.name] = x + w * (y - x)
        elif x != y:
            raise ValueError(f"blend: the two gain sets differ in {f.name}")
        else:
            mixed[f.name] = x
    return b if w == 1.0 else type(a)(**mixed)


class ControlLaw:
    """One side's bilateral control law (module docstring).

    Parameters
    ----------
    role : str
        ``master`` or ``slave``.
    gains : object
        The law's gains (a frozen dataclass, :meth:`gains_for` makes them from a gain set).

    Attributes
    ----------
    layout : SampleLayout
        What the law's samples carry beyond position, velocity and force (class attribute).
    exact : bool
        :meth:`linear` is the law itself (False: the linear law it runs underneath, its nonlinear part left
        out; class attribute).
    underlying : str
        With :attr:`exact` False: the architecture whose linear law :meth:`linear` is (class attribute).
    """

    layout: ClassVar[SampleLayout] = SampleLayout()
    exact: ClassVar[bool] = True
    underlying: ClassVar[str] = ""

    def __init__(self, role: str, gains: Any, name: str) -> None:
        if role not in ROLES:
            raise ValueError(f"role must be one of {ROLES}, got {role!r}")
        self.role = role
        self.name = name
        self.gains = gains
        self.command = self.master_command if role == "master" else self.slave_command
        """``command(y, v, f, remote, w, anchor_m) -> V``: this side's command (its role's method)."""

    @classmethod
    def create(cls, setting: LawSetting, **options: Any) -> ControlLaw:
        """The law of ``setting`` with the registry entry's ``options`` (a preset)."""
        raise NotImplementedError

    def gains_for(self, gain_set: GainSet) -> Any:
        """This law's gains for another gain set (a live gain change, ramped in by the supervisor)."""
        raise NotImplementedError

    def check_gains(self, gains: Any) -> None:
        """Refuse (ValueError) gains this law or the supervisor's modes cannot run with."""

    @property
    def saturation_V(self) -> float:
        """The valve's rated input: commands are limited to ±this, V."""
        raise NotImplementedError

    @property
    def hold_gain_V_per_m(self) -> float:
        """The local position gain of the supervisor's safe hold (the slave holds where it is with it), V/m."""
        raise NotImplementedError

    def master_command(self, y: float, v: float, f: float, remote: Remote, w: float, anchor_m: float) -> float:
        """The master's valve input, V (the supervisor limits it).

        Parameters
        ----------
        y, v, f : float
            The master's position (m), velocity (m/s) and the operator's force on it (N).
        remote : Remote
            The slave's latest accepted sample.
        w : float
            Coupling weight in [0, 1]: 1 running; below, the slave's position is taken ``w`` of the way from
            ``anchor_m`` (here the master's own position) and its force ``w`` of the way from 0.
        anchor_m : float
            See ``w``, m.
        """
        raise NotImplementedError

    def slave_command(self, y: float, v: float, f: float, remote: Remote, w: float, anchor_m: float) -> float:
        """The slave's valve input, V (the supervisor limits it); as :meth:`master_command`, with the slave's
        reading (``f`` its force on the environment), the master's sample, and ``anchor_m`` the position the
        slave held (resuming from a safe hold)."""
        raise NotImplementedError

    def idle(self, v: float, remote: Remote) -> None:
        """A period in which the mode couples nothing (a safe hold): the law's state advances without power."""

    @property
    def dissipated_J(self) -> float | None:
        """Energy the law's passivity element has dissipated so far, J (None: the law has none)."""
        return None

    def outgoing(self) -> tuple[float, ...]:
        """The values the side's next sample carries (:attr:`layout`'s, in order)."""
        return ()

    def status_values(self) -> dict[str, str]:
        """Key/values the side's status adds (``tdpa_...``)."""
        return {}

    def record(self) -> dict[str, Any]:
        """What the ``/scenario`` record holds of the law (its gains as ``controller``, its own parameters)."""
        raise NotImplementedError

    def linear(self) -> Any:
        """The general linear 4-channel law (:class:`pneu_sim.control.four_channel.FourChannelGains`) this law
        is (:attr:`exact`) or runs underneath."""
        raise NotImplementedError


@dataclass(frozen=True)
class LawSetting:
    """What a side's law is built from.

    Attributes
    ----------
    role : str
        ``master`` or ``slave``.
    model : Model
    gain_set : GainSet
    entry : Entry
        The registry entry (its name, options and parameter section).
    period_s : float
        Control period, s.
    velocity_noise_m_per_s : float
        RMS noise of the side's velocity reading, m/s (0: exact).
    """

    role: str
    model: Model
    gain_set: GainSet
    entry: Entry
    period_s: float
    velocity_noise_m_per_s: float = 0.0

    def params(self, cls: type) -> Any:
        """The law's parameter section (the entry's ``params``) built as ``cls``."""
        if self.entry.params is None:
            raise ValueError(f"{self.entry.name}: the registry entry names no parameter section")
        return self.model.law_params(cls, self.entry.params)


def build_law(architecture: str, role: str, model: Model, gains: str | GainSet, *,
              velocity_noise_m_per_s: float = 0.0, flag: str = "--arch") -> ControlLaw:
    """The law ``architecture`` (a registry name) of side ``role``, with the gain set ``gains`` (its name in
    ``control.yaml``, or a :class:`~pneu_sim.config.loader.GainSet`).

    Raises
    ------
    ScenarioError
        An unknown architecture (naming ``flag``) or gain set (naming ``--gains``).
    ParameterError
        The law's parameter section is missing or wrong.
    """
    entry = ARCHITECTURES.entry(architecture, flag)
    gain_set = model.gain_set(gains) if isinstance(gains, str) else gains
    setting = LawSetting(role, model, gain_set, entry, model.period_ns / 1e9, velocity_noise_m_per_s)
    law: ControlLaw = entry.resolve().create(setting, **entry.options)
    return law


def law_class(architecture: str) -> type[ControlLaw]:
    """The class of the law ``architecture`` (a registry name; a ScenarioError naming ``--arch`` otherwise)."""
    cls: type[ControlLaw] = ARCHITECTURES.entry(architecture).resolve()
    return cls


def linear_name(architecture: str) -> str:
    """The architecture whose linear law ``architecture`` is: itself for a linear law (:attr:`ControlLaw.exact`),
    the one it runs underneath otherwise (:attr:`ControlLaw.underlying`: ``4ch`` for ``tdpa``)."""
    cls = law_class(architecture)
    return architecture if cls.exact else cls.underlying


def linear_gains(model: Model, architecture: str, gains: str | GainSet) -> Any:
    """The linear 4-channel gains (:class:`~pneu_sim.control.four_channel.FourChannelGains`) of ``architecture``
    with the gain set ``gains``: the law's own or, for a law that is not linear, the one it runs underneath
    (:meth:`ControlLaw.linear`).  Raises a ScenarioError for an unknown architecture or gain set."""
    return build_law(architecture, "master", model, gains).linear()


def law_record(model: Model, architecture: str, gains: str) -> dict[str, Any]:
    """What the ``/scenario`` record holds of a scenario's law (:meth:`ControlLaw.record`: its gains as
    ``controller``, its own parameter section), checking the architecture and gain set on the way (the commands
    call it before anything starts; :func:`pneu_sim.config.record.scenario_yaml`'s ``law``)."""
    return build_law(architecture, "master", model, gains).record()
