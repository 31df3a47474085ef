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

Each is a :class:`FourChannel` law (:mod:`pneu_sim.control.law`) with its preset, named in
:data:`pneu_sim.config.registry.ARCHITECTURES`; ``tdpa`` and ``tdpa-er``
(:mod:`pneu_sim.control.tdpa`) run the ``4ch`` gains with a passivity
controller on top.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from pneu_sim.config.loader import GainSet
from pneu_sim.config.registry import ARCHITECTURES as _REGISTRY
from pneu_sim.control.law import ControlLaw, LawSetting, Remote, clamp
from pneu_sim.model.params import InvalidField, finite, positive

ARCHITECTURES = _REGISTRY.names
"""Architecture names known to the scenarios and the command lines (:data:`pneu_sim.config.registry.ARCHITECTURES`)."""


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

    FIXED = ("saturation_V",)
    """What a gain ramp (:func:`pneu_sim.control.law.blend`) keeps: the valve's rated input."""

    def __post_init__(self) -> None:
        finite(self, "c1", "c2", "c3", "c4", "c5", "c6", "cm", "cs")
        positive(self, "saturation_V")

    @classmethod
    def preset(cls, architecture: str, gains: GainSet, saturation_V: float,
               force_gain_N_per_V: float) -> FourChannelGains:
        """Gains of the preset ``architecture`` (:data:`PRESETS`) from a gain set.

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
        if architecture not in PRESETS:
            raise InvalidField("architecture", f"unknown {architecture!r}; choose one of {tuple(PRESETS)}")
        cy, cf = gains.position_gain_V_per_m, gains.force_gain_V_per_N
        return cls(*PRESETS[architecture](cy, cf, 1.0 / force_gain_N_per_V), saturation_V)


Gains8 = tuple[float, float, float, float, float, float, float, float]
PRESETS: dict[str, Callable[[float, float, float], Gains8]] = {
    "4ch": lambda cy, cf, unit: (cy, cf, cf, -cy, cf - unit, cf - unit, cy, cy),
    "4ch-literal": lambda cy, cf, unit: (cy, cf, cf, -cy, cf - 1.0, cf - 1.0, cy, cy),
    "peb": lambda cy, cf, unit: (cy, 0.0, 0.0, -cy, 0.0, 0.0, cy, cy),
    "dfr": lambda cy, cf, unit: (cy, cf, 0.0, 0.0, 0.0, cf - unit, 0.0, cy),
}
"""Each preset's ``(C_1, C_2, C_3, C_4, C_5, C_6, C_m, C_s)`` from ``C_y`` (V/m), ``C_f`` (V/N) and ``1/K_F``
(V/N; module docstring)."""


def _master_u(g: FourChannelGains, y_m: float, f_h: float, y_s_remote: float, f_e_remote: float) -> float:
    return -g.cm * y_m - g.c4 * y_s_remote - g.c2 * f_e_remote + g.c6 * f_h


def _slave_u(g: FourChannelGains, y_s: float, f_e: float, y_m_remote: float, f_h_remote: float) -> float:
    return -g.cs * y_s + g.c1 * y_m_remote + g.c3 * f_h_remote - g.c5 * f_e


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
    return clamp(_master_u(g, y_m, f_h, y_s_remote, f_e_remote), g.saturation_V)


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
    return clamp(_slave_u(g, y_s, f_e, y_m_remote, f_h_remote), g.saturation_V)


class FourChannel(ControlLaw):
    """The 4-channel law of one preset (``4ch``, ``4ch-literal``, ``peb``, ``dfr``): Eq. (12) with static gains.

    Below a coupling weight of 1 (the supervisor's fades and resume ramp) the other side's position is taken
    that far from the anchor and its force that fraction of itself; on the slave, its own force term too (the
    force terms fade in together: the resume ramp).
    """

    gains: FourChannelGains

    def __init__(self, role: str, gains: FourChannelGains, name: str, preset: str,
                 force_gain_N_per_V: float | None = None) -> None:
        self.check_gains(gains)
        super().__init__(role, gains, name)
        self.preset = preset
        self._force_gain_N_per_V = force_gain_N_per_V

    @classmethod
    def create(cls, setting: LawSetting, **options: Any) -> FourChannel:
        preset = options.get("preset", setting.entry.name)
        model = setting.model
        gains = FourChannelGains.preset(preset, setting.gain_set, model.valve.rated_input_V, model.force_gain_N_per_V)
        return cls(setting.role, gains, setting.entry.name, preset, model.force_gain_N_per_V)

    def gains_for(self, gain_set: GainSet) -> FourChannelGains:
        if self._force_gain_N_per_V is None:
            raise ValueError("gains_for: a law built from its registry entry (create) knows its K_F")
        return FourChannelGains.preset(self.preset, gain_set, self.gains.saturation_V, self._force_gain_N_per_V)

    def check_gains(self, gains: FourChannelGains) -> None:
        if gains.c1 != gains.cs:  # the resume ramp is jump-free only then (every preset has it)
            raise ValueError("the supervisor's resume ramp needs C_1 == C_s")

    @property
    def saturation_V(self) -> float:
        return float(self.gains.saturation_V)

    @property
    def hold_gain_V_per_m(self) -> float:
        return float(self.gains.cs)

    def master_command(self, y: float, v: float, f: float, remote: Remote, w: float, anchor_m: float) -> float:
        g, y_r, f_r = self.gains, remote.position_m, remote.force_N
        if w >= 1.0:
            return _master_u(g, y, f, y_r, f_r)
        return _master_u(g, y, f, anchor_m + w * (y_r - anchor_m), w * f_r)

    def slave_command(self, y: float, v: float, f: float, remote: Remote, w: float, anchor_m: float) -> float:
        g, y_r, f_r = self.gains, remote.position_m, remote.force_N
        if w >= 1.0:
            return _slave_u(g, y, f, y_r, f_r)
        ref = anchor_m + w * (y_r - anchor_m)
        return -g.cs * y + g.c1 * ref + w * (g.c3 * f_r - g.c5 * f)

    def record(self) -> dict[str, Any]:
        # the record's format: the flags the gains once carried, kept so that a bag reads as before
        return {"controller": {**asdict(self.gains), "passivity": False, "energy_reflection": False}}

    def linear(self) -> FourChannelGains:
        return self.gains


__all__ = ["ARCHITECTURES", "PRESETS", "FourChannel", "FourChannelGains", "master_command", "slave_command"]
