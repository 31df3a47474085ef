"""General 4-channel bilateral controller (paper Fig. 7, Eq. 11-13), position-force form.

With static gains and outputs in volts (docs/model-and-control.md, "Control")::

    u_m = -C_m y_m - C_4 y_s(t - T_d) - C_2 f_e(t - T_d) + C_6 f_h
    u_s = -C_s y_s + C_1 y_m(t - T_d) + C_3 f_h(t - T_d) - C_5 f_e

both saturated at the valve's rated input.  ``f_h`` is the force the hand
applies to the master along +y, ``f_e`` the force the slave applies to the
environment along +y; ``(t - T_d)`` marks the latest sample received from the
other side.

Architectures (all special cases of the same law, from a position gain C_y in
V/m and a force gain C_f in V/N):

* ``4ch``: the paper's transparent choice (Eq. 11-13), C_1 = C_s = C_m = C_y,
  C_4 = -C_y, C_2 = C_3 = C_f, C_5 = C_6 = C_f - 1/K_F.  The "1" of the
  transparency conditions C_2 = 1 + C_6, C_3 = 1 + C_5 (Eq. 11) is the unit
  feed-through of the measured force on the device, in force units; with
  controller outputs in volts it becomes 1/K_F, K_F (N/V) being the static
  force per volt of the blocked actuator, computed from the linearized model
  (:attr:`pneu_sim.analysis.linearize.LinearModel.static_force_gain_N_per_V`).
* ``4ch-literal``: the same with the paper's printed C_5 = C_6 = C_f - 1,
  the 1 read as 1 V/N.  Kept to reproduce that reading: with this valve model
  (K_F of about 10 N/V) it makes the operator feel a negative stiffness in
  contact (docs/model-and-control.md, "Deviation, and why").
* ``peb``: position error based, C_1 = C_s = C_m = C_y, C_4 = -C_y, no force
  channel.
* ``dfr``: direct force reflection, the slave tracks the master's position
  (C_1 = C_s = C_y), the master is driven by the force error (C_2 = C_f,
  C_6 = C_f - 1/K_F), no position feedback on the master.
* ``tdpa``: the ``4ch`` gains with the time-domain passivity observer and
  controller on the channel at each side (:mod:`pneu_sim.control.tdpa`); the law
  above plus a variable damping ``-C_f alpha v`` that the controller switches
  on only when its observer finds the channel generating energy.  The
  textbook time delay power network: what enters at a port is the other
  side's to spend.
* ``tdpa-er``: ``tdpa`` with energy reflection (Panzirsch, Ryu and Ferre,
  Mechatronics 58, 2019): energy that enters at a port and comes back out of
  the same port is not charged to the other side.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pneu_sim.config.loader import GainSet
from pneu_sim.config.registry import ARCHITECTURES as _REGISTRY
from pneu_sim.model.params import InvalidField, finite, positive

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model

ARCHITECTURES = _REGISTRY.names
"""Architecture names known to the scenarios and the command lines (:data:`pneu_sim.config.registry.ARCHITECTURES`)."""

PASSIVITY_ARCHITECTURES = ("tdpa", "tdpa-er")
"""The architectures with the passivity observer and controller (:mod:`pneu_sim.control.tdpa`): the ``4ch`` law
underneath (the linear models and the undamped comparisons use it)."""


def law_of(architecture: str) -> str:
    """The architecture whose linear law ``architecture`` runs: ``4ch`` for the passivity-controlled ones."""
    return "4ch" if architecture in PASSIVITY_ARCHITECTURES else architecture


@dataclass(frozen=True)
class FourChannelGains:
    """Gains of the 4-channel law; V/m for positions, V/N for forces.

    Attributes
    ----------
    c1, c2, c3, c4, c5, c6 : float
        Channel gains of Fig. 7 (V/m for C_1, C_4; V/N for the others).
    cm, cs : float
        Local position gains of master and slave, V/m.
    saturation_V : float
        Valve rated input; commands are clipped to +-this, V.
    passivity : bool
        Time-domain passivity control on the channel (``tdpa``, :mod:`pneu_sim.control.tdpa`).
    energy_reflection : bool
        With ``passivity``: a port's own input energy may cover output at the same port
        (``tdpa-er``, :mod:`pneu_sim.control.tdpa`).
    """

    c1: float
    c2: float
    c3: float
    c4: float
    c5: float
    c6: float
    cm: float
    cs: float
    saturation_V: float
    passivity: bool = False
    energy_reflection: bool = False

    def __post_init__(self) -> None:
        finite(self, "c1", "c2", "c3", "c4", "c5", "c6", "cm", "cs")
        positive(self, "saturation_V")
        if self.energy_reflection and not self.passivity:
            raise InvalidField("energy_reflection", "needs passivity")

    @classmethod
    def preset(cls, architecture: str, gains: GainSet, saturation_V: float,
               force_gain_N_per_V: float) -> FourChannelGains:
        """Gains of ``architecture`` (:data:`ARCHITECTURES`) from a gain set.

        Parameters
        ----------
        architecture : str
        gains : GainSet
        saturation_V : float
            Valve rated input, V.
        force_gain_N_per_V : float
            K_F, static force per volt of the blocked actuator, N/V.
        """
        if not force_gain_N_per_V > 0.0:
            raise InvalidField("force_gain_N_per_V", "must be > 0")
        cy, cf = gains.position_gain_V_per_m, gains.force_gain_V_per_N
        unit = 1.0 / force_gain_N_per_V
        if architecture == "4ch":
            return cls(cy, cf, cf, -cy, cf - unit, cf - unit, cy, cy, saturation_V)
        if architecture in PASSIVITY_ARCHITECTURES:
            return cls(cy, cf, cf, -cy, cf - unit, cf - unit, cy, cy, saturation_V, passivity=True,
                       energy_reflection=architecture == "tdpa-er")
        if architecture == "4ch-literal":
            return cls(cy, cf, cf, -cy, cf - 1.0, cf - 1.0, cy, cy, saturation_V)
        if architecture == "peb":
            return cls(cy, 0.0, 0.0, -cy, 0.0, 0.0, cy, cy, saturation_V)
        if architecture == "dfr":
            return cls(cy, cf, 0.0, 0.0, 0.0, cf - unit, 0.0, cy, saturation_V)
        raise InvalidField("architecture", f"unknown {architecture!r}; choose one of {ARCHITECTURES}")


def blend_gains(a: FourChannelGains, b: FourChannelGains, w: float) -> FourChannelGains:
    """``(1 - w) a + w b`` channel by channel (``w`` in [0, 1]): a step of a gain ramp.

    The ramp keeps every linear relation both ends share (``C_1 = C_s``, ``C_2 = C_3``, ``C_m = -C_4``), so a
    ramp between two presets of one architecture is a valid set at each step.  ``a`` and ``b`` must have the
    same saturation and flags.
    """
    if (a.saturation_V, a.passivity, a.energy_reflection) != (b.saturation_V, b.passivity, b.energy_reflection):
        raise ValueError("blend_gains: the two sets differ in saturation or architecture")
    if not 0.0 <= w <= 1.0:
        raise ValueError(f"blend_gains: w must lie in [0, 1], got {w!r}")
    if w == 1.0:
        return b

    def mix(x: float, y: float) -> float:
        return x + w * (y - x)

    return FourChannelGains(mix(a.c1, b.c1), mix(a.c2, b.c2), mix(a.c3, b.c3), mix(a.c4, b.c4), mix(a.c5, b.c5),
                            mix(a.c6, b.c6), mix(a.cm, b.cm), mix(a.cs, b.cs), a.saturation_V, a.passivity,
                            a.energy_reflection)


def _clip(u: float, limit: float) -> float:
    """``u`` limited to ``±limit``; a non-finite ``u`` (a NaN or an infinity got through) gives 0 V, the null."""
    if not math.isfinite(u):
        return 0.0
    return limit if u > limit else (-limit if u < -limit else u)


def master_command(g: FourChannelGains, y_m: float, f_h: float, y_s_remote: float,
                   f_e_remote: float) -> float:
    """Master valve input, V, saturated.

    Parameters
    ----------
    g : FourChannelGains
    y_m : float
        Master position, m.
    f_h : float
        Operator force on the master, N.
    y_s_remote, f_e_remote : float
        Latest slave position (m) and environment force (N) received.
    """
    u = -g.cm * y_m - g.c4 * y_s_remote - g.c2 * f_e_remote + g.c6 * f_h
    return _clip(u, g.saturation_V)


def slave_command(g: FourChannelGains, y_s: float, f_e: float, y_m_remote: float,
                  f_h_remote: float) -> float:
    """Slave valve input, V, saturated.

    Parameters
    ----------
    g : FourChannelGains
    y_s : float
        Slave position, m.
    f_e : float
        Force of the slave on the environment, N.
    y_m_remote, f_h_remote : float
        Latest master position (m) and operator force (N) received.
    """
    u = -g.cs * y_s + g.c1 * y_m_remote + g.c3 * f_h_remote - g.c5 * f_e
    return _clip(u, g.saturation_V)


def controller_gains(model: Model, architecture: str, gains: str) -> FourChannelGains:
    """The gains of ``architecture`` with the gain set ``gains`` of ``model`` (its valve's rated input, its K_F).

    Raises
    ------
    ScenarioError
        An unknown gain set (naming ``--gains``) or architecture (naming ``--arch``).
    """
    _REGISTRY.entry(architecture)
    return FourChannelGains.preset(architecture, model.gain_set(gains), model.valve.rated_input_V,
                                   model.force_gain_N_per_V)


def law_record(model: Model, architecture: str, gains: str) -> dict[str, Any]:
    """What the ``/scenario`` record holds of a scenario's law: its gains as ``controller`` and, with the
    passivity controller, its ``passivity`` section (:func:`pneu_sim.config.record.scenario_yaml`'s ``law``)."""
    from dataclasses import asdict

    from pneu_sim.control.tdpa import passivity_params

    record: dict[str, Any] = {"controller": asdict(controller_gains(model, architecture, gains))}
    if architecture in PASSIVITY_ARCHITECTURES:
        record["passivity"] = asdict(passivity_params(model))
    return record
