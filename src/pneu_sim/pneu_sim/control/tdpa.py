"""Time-domain passivity (TDPA) for the delayed 4-channel teleoperator with pneumatic actuators.

The passivity observer / passivity controller pair of Hannaford and Ryu
("Time-domain passivity control of haptic interfaces", IEEE Trans. Robotics
and Automation 18(1), 1-10, 2002), applied to the delayed communication
channel as a two-port by Ryu, Kwon and Hannaford ("Stable teleoperation with
time-domain passivity control", IEEE TRA 20(2), 365-373, 2004), in the
*time delay power network* form of Ryu, Artigas and Preusche ("A passive
bilateral control scheme for a teleoperator with time-varying communication
delay", Mechatronics 20(7), 812-823, 2010; Artigas, Ryu, Preusche, Hirzinger,
"Network representation and passivity of delayed teleoperation systems",
IEEE/RSJ IROS 2011, 177-183): each side observes the energy leaving the
network at its own port against the energy that entered at the other port,
sent with the samples, so no round trip is needed and jitter and loss do not
break the accounting (the energies are cumulative: a lost sample only delays
the credit).  For the 4-channel architecture the two-port is the channel with
both sides' coupling terms, one observer and one controller per side, as in
Rebelo and Schiele ("Time domain passivity controller for 4-channel
time-delay bilateral teleoperation", IEEE Trans. Haptics 8(1), 79-89, 2015).

The law in force-reference form
-------------------------------
In the position-force 4-channel law (:mod:`pneu_sim.control.four_channel`, ``C_1 = C_s =
C_m = -C_4 = C_y``, ``C_2 = C_3 = C_f``) each side is a *local force loop* on
its own force sensor, tracking a force reference that the channel delivers::

    slave:  u_s =  C_f (F_s - f_e) + f_e / K_F,   F_s = f_h(t - T) + K_c (y_m(t - T) - y_s)
    master: u_m = -C_f (F_m - f_h) - f_h / K_F,   F_m = f_e(t - T) + K_c (y_m - y_s(t - T))

with the coupling stiffness ``K_c = C_y / C_f`` (1000 N/m with the
experimental gains).  The controller acts on these references (``F_s -
alpha v_s``, ``F_m + alpha v_m``): a valve-driven cylinder is no force source
(its force follows the valve input through the chamber pressures and the
hoses, tens of milliseconds later), so the damping it asks for reaches the
port through the local loop.

The port power
--------------
Artigas et al. (2011) draw the delayed teleoperator as a network of
conjugate pairs: a port is where a force and a velocity meet, and the
network's energy is what enters at its ports less what leaves.  In a
4-channel law the force channels carry *measured* forces: the slave's
reference ``F_s`` contains the hand's force ``f_h``, while the master's
reference ``F_m`` absorbs only the coupling's ``K_c (y_m - y_s)`` in free
motion.  Between the two references, then, the channel is no network of
conjugate pairs: the power ``F_s v_s`` it delivers comes from the master's
local loop (its force feedforward ``C_6 f_h``), not from the master port.
The local loops belong to the network, as the transparent 4-channel
teleoperator is the whole two-port between the operator and the environment
(Lawrence, IEEE TRA 9(5), 1993; Ryu, Kwon and Hannaford 2004 put the
observers on the ports of the two-port they make passive).  Its ports are the
physical interactions, where the side's sensors measure a force and a
velocity::

    P_m = -f_h v_m   leaving the network at the master (the hand pushes with f_h at v_m),
    P_s =  f_e v_s   leaving it at the slave (the slave pushes the environment),

and it is passive when what leaves at one side is covered by what entered at
the other, delayed (``E_out,s <= E_in,m``, ``E_out,m <= E_in,s``: the time
delay power network of Ryu, Artigas and Preusche 2010), or, with ``tdpa-er``,
at the same side a moment before (the reflection below).  In free motion ``f_e = 0``: the
slave port books nothing and the controller cannot act there; the energy the
compressed air gives the pistons in free motion is the local loops' own, and
is judged only where it reaches the operator or the environment.

Observer and controller (per side, at every control period ``T``)::

    P = port power (above: f_e v_s, -f_h v_m);  E_out += P T if P > 0,  E_in += -P T if P < 0
    W = E_sent,other(received) + E_reflected - E_out       (the passivity observer)
    if W < 0 (tdpa-er only): reflect own input kept back (E_reflected += min(reservoir, -W))
    alpha* = min(-W / (T v^2), F_max / |v|) if W < 0 and |v| >= v_min, else 0
    alpha follows alpha* with the time constant tau_a     (variable damper, N s/m)
    reference += alpha v against the motion (F_s - alpha v_s, F_m + alpha v_m),
    i.e. u -= C_f alpha v;  E_out -= alpha v^2 T (the controller's dissipation)
    E_sent += (1 - exp(-T / tau_r)) * reservoir      (own input released: all of it at once with tdpa)

``tdpa`` is the network as published: every joule in is released at once
(``E_sent = E_in``), nothing is reflected.  ``tdpa-er`` adds energy
reflection; both add a damper that rises with the actuator.  Both keep the
network passive (what leaves is never more than what entered:
``E_out,m + E_out,s <= E_in,m + E_in,s``):

* *energy reflection* (``tdpa-er``; the idea of Panzirsch, Ryu and Ferre,
  "Reducing the conservatism of the time domain passivity approach through
  consideration of energy reflection in delayed coupled network systems",
  Mechatronics 58, 2019, in our own formulation): a side's own input energy
  is kept for a while (``tau_r``) before it is released to the other side;
  meanwhile it covers output at the same port.  The local force loops ring with the hoses (15-30 Hz) and with a
  loose grip: energy goes in and out of the same port every cycle.  Booked
  the textbook way, each cycle's input would be credited to the other side
  and each cycle's output would need the other side's energy: the controller
  would damp that ringing, out of phase (the force comes through the
  pressure lag), and sustain it; that is what ``tdpa`` does.
* *a damper that rises with the actuator*: the textbook alpha = -W / (T v^2)
  dissipates the whole deficit in one period, a force step the chamber
  pressures cannot make (the valve saturates for a period and the force
  arrives tens of ms later); alpha instead follows it with ``tau_a``, and only
  what is applied is booked.  W can then stay negative for a while; after
  ``CATCH_UP_TAU`` (5) ``tau_a`` of periods in which the controller could act
  and W stayed negative, alpha steps to the whole deficit, as the textbook
  controller does, so no deficit outlives that (the passivity property test,
  ``tests/pneu_sim/test_sim_tdpa.py``, on randomized scenarios).

``F_max`` is the largest static force the law can command, ``K_F`` times the
valve's rated input (a damper the valve cannot realize dissipates nothing more); below ``v_min`` the velocity
estimate is noise and ``alpha v^2`` meaningless: the deficit waits for motion.
The velocity is what the side's sensors give (on the rig: filtered
differentiation of the LVDT), so the booked energy is the estimate's.

The positions are not modified (impedance-type controllers on both sides):
the coupling spring keeps pulling master and slave together, so no position
drift builds up, unlike admittance-type controllers that alter the
transmitted velocity.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

from pneu_sim.control.four_channel import FourChannel, FourChannelGains
from pneu_sim.control.law import ExtraJoint, LawSetting, Remote, SampleLayout
from pneu_sim.model.params import positive

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model

PARAMS_SECTION = "passivity"
"""The section of ``control.yaml`` the passivity controller reads (:class:`PassivityParams`)."""

CATCH_UP_TAU = 5.0
"""After this many tau_a of a deficit the damper could act on, it steps to the whole of it."""


@dataclass(frozen=True)
class PassivityParams:
    """Limits of the passivity controller (``params/control.yaml``, ``passivity``).

    Attributes
    ----------
    min_speed_m_per_s : float
        The least v_min, m/s: a numerical floor for a side whose velocity is
        exact (the paper plant's ideal sensors).
    velocity_noise_multiple : float
        v_min is this many times the velocity estimate's RMS noise (or
        ``min_speed_m_per_s``, if larger): below it the estimate is too
        noisy for the damper's force ``alpha v`` and its booked dissipation
        ``alpha v^2 T`` to be the real ones.
    reflection_time_s : float
        tau_r, ``tdpa-er`` only (``tdpa`` releases every input at once): time
        constant with which a side's own input energy is released to the other
        side; until then it can cover output at the same port (energy
        reflected by the local loops), s.
    damping_time_constant_s : float
        tau_a: the controller's damping follows the value the observer asks
        for through a first-order lag of this time constant (the actuator can
        only realize a force through its pressure dynamics), s.
    """

    min_speed_m_per_s: float
    velocity_noise_multiple: float
    reflection_time_s: float
    damping_time_constant_s: float

    def __post_init__(self) -> None:
        positive(self, "min_speed_m_per_s", "velocity_noise_multiple", "reflection_time_s", "damping_time_constant_s")


def passivity_params(model: Model) -> PassivityParams:
    """The passivity controller's limits of ``model`` (``control.yaml``, :data:`PARAMS_SECTION`).

    Raises
    ------
    ParameterError
        The section is missing or holds a bad value (naming the file and the key).
    """
    return model.law_params(PassivityParams, PARAMS_SECTION)


class PassivityPort:
    """Passivity observer and controller of one side's port (module docstring).

    Parameters
    ----------
    params : PassivityParams
    period_s : float
        Control period T, s.
    max_force_N : float
        F_max, the largest damping force asked of the actuator, N: the
        supervisor gives ``K_F`` times the valve's rated input, the largest
        static force its law can command.
    velocity_noise_m_per_s : float, optional
        RMS noise of the side's velocity estimate, m/s (0: exact), which
        sets ``min_speed_m_per_s`` (:class:`PassivityParams`).
    energy_reflection : bool, optional
        ``tdpa-er``: own input energy is kept for ``reflection_time_s`` and
        covers output at this same port meanwhile (the module's "Energy
        reflection").  Without it (``tdpa``, the default) every joule that
        enters is released to the other side in the same period, and output
        here is covered only by what the other side sent.

    Attributes
    ----------
    energy_in_J : float
        Energy that entered the network at this port, J.
    energy_sent_J : float
        The part of it released to the other side (sent with each sample), J.
    energy_reflected_J : float
        The part of it spent on output at this same port, J.
    energy_out_J : float
        Energy that left the network at this port, net of what the controller
        dissipated, J.
    observer_J : float
        W after the last step, J (negative while the damper is still rising,
        or below v_min).
    dissipated_J : float
        Energy the controller has dissipated, J.
    active_periods : int
        Periods in which the controller acted.
    limited_periods : int
        Periods in which W stayed negative (speed below v_min or force limit).
    """

    def __init__(self, params: PassivityParams, period_s: float, max_force_N: float,
                 velocity_noise_m_per_s: float = 0.0, *, energy_reflection: bool = False) -> None:
        if not (period_s > 0.0 and max_force_N > 0.0):
            raise ValueError("period_s and max_force_N must be > 0")
        if not (math.isfinite(velocity_noise_m_per_s) and velocity_noise_m_per_s >= 0.0):
            raise ValueError(f"velocity_noise_m_per_s must be finite and >= 0, got {velocity_noise_m_per_s!r}")
        self.params = params
        self.energy_reflection = bool(energy_reflection)
        """Own input may cover output at this port (``tdpa-er``); else it is all the other side's at once."""
        self.min_speed_m_per_s = max(params.min_speed_m_per_s, params.velocity_noise_multiple * velocity_noise_m_per_s)
        """v_min, m/s: the controller acts only above it."""
        self.period_s = float(period_s)
        self.max_force_N = float(max_force_N)
        self._release = (1.0 - math.exp(-self.period_s / params.reflection_time_s)) if energy_reflection else 1.0
        self._follow = 1.0 - math.exp(-self.period_s / params.damping_time_constant_s)
        self.damping_Ns_per_m = 0.0
        """The damping alpha of the last period, N s/m."""
        self._wanted = 0.0
        self._short = 0  # consecutive periods with W < 0 in which the controller could act
        self._catch_up = max(1, int(round(CATCH_UP_TAU * params.damping_time_constant_s / self.period_s)))
        self.energy_in_J = 0.0
        self.energy_sent_J = 0.0
        self.energy_reflected_J = 0.0
        self.energy_out_J = 0.0
        self.observer_J = 0.0
        self.dissipated_J = 0.0
        self.active_periods = 0
        self.limited_periods = 0

    @property
    def energy_debit_J(self) -> float:
        """Output not covered by this port's own input: ``E_out - E_reflected``, J.

        The observer is ``W = E_sent,other - energy_debit_J``; each sample
        carries it, so a bag holds W at every period.
        """
        return self.energy_out_J - self.energy_reflected_J

    @property
    def reservoir_J(self) -> float:
        """Own input energy neither sent nor reflected yet, J (``>= 0``)."""
        return max(0.0, self.energy_in_J - self.energy_sent_J - self.energy_reflected_J)

    def step(self, power_W: float, velocity_m_per_s: float, remote_energy_J: float) -> float:
        """Observe one period and return the controller's damping ``alpha`` (N s/m, >= 0).

        Parameters
        ----------
        power_W : float
            Power leaving the network at this port, W: the measured
            interaction's (``f_e v_s`` at the slave, ``-f_h v_m`` at the
            master; the module's "The port power").
        velocity_m_per_s : float
            The port's velocity (the side's velocity reading), m/s.
        remote_energy_J : float
            The other side's :attr:`energy_sent_J` in the latest accepted sample, J.
        """
        t = self.period_s
        if power_W > 0.0:
            self.energy_out_J += power_W * t
        elif power_W < 0.0:
            self.energy_in_J -= power_W * t
        w = remote_energy_J + self.energy_reflected_J - self.energy_out_J
        if w < 0.0 and self.energy_reflection:  # first the own input kept back: energy given and taken back here
            take = min(self.reservoir_J, -w)
            self.energy_reflected_J += take
            w += take
        v = abs(velocity_m_per_s)
        fast = v >= self.min_speed_m_per_s
        wanted = min(-w / (t * v * v), self.max_force_N / v) if (w < 0.0 and fast) else 0.0
        self._wanted += self._follow * (wanted - self._wanted)
        self._short = self._short + 1 if (w < 0.0 and fast) else 0
        if self._short >= self._catch_up:  # a deficit the lagging damper has not removed: the textbook step
            self._wanted = wanted
        alpha = self._wanted if fast else 0.0
        if alpha > 0.0:
            dissipated = alpha * v * v * t
            self.energy_out_J -= dissipated
            self.dissipated_J += dissipated
            w += dissipated
            self.active_periods += 1
        if w < 0.0:
            self.limited_periods += 1
        self.damping_Ns_per_m = alpha
        if self.energy_reflection:
            self.energy_sent_J += self._release * self.reservoir_J
        else:  # the published network: all of it, exactly
            self.energy_sent_J = self.energy_in_J
        self.observer_J = w
        return alpha

    def status_values(self) -> dict[str, str]:
        """Key/values for the side's status (``tdpa_...``)."""
        return {"tdpa_energy_in_J": f"{self.energy_in_J:.9g}", "tdpa_energy_sent_J": f"{self.energy_sent_J:.9g}",
                "tdpa_energy_reflected_J": f"{self.energy_reflected_J:.9g}",
                "tdpa_energy_out_J": f"{self.energy_out_J:.9g}",
                "tdpa_observer_J": f"{self.observer_J:.9g}", "tdpa_dissipated_J": f"{self.dissipated_J:.9g}",
                "tdpa_damping_Ns_per_m": f"{self.damping_Ns_per_m:.6g}",
                "tdpa_active_periods": str(self.active_periods),
                "tdpa_limited_periods": str(self.limited_periods)}


class Tdpa(FourChannel):
    """The ``4ch`` law with a passivity observer and controller on this side's port (module docstring):
    ``tdpa``, with ``energy_reflection`` ``tdpa-er``.

    Its samples carry a second joint, ``<role>_energy`` (:attr:`layout`): in its position the energy this side
    released to the other from what entered at its port (``E_sent``, J), in its effort the output at its port not
    covered by its own input (``E_out - E_reflected``, J).  The other side's observer is ``W = E_sent(received) -
    its own effort value``.  Each command is written ``u = -+C_f F + local`` with ``F`` the force reference (the
    remote terms over ``C_f = C_2 = C_3``); the port books ``P = f_e v_s`` (slave) or ``-f_h v_m`` (master) and
    the controller's ``alpha`` turns ``F`` into ``F -+ alpha v``.  Where the supervisor couples nothing (the
    slave's safe hold, the master's own fault: :meth:`idle`) the port sees no power.  Identical to ``4ch`` while
    the controller does not act.  A non-finite velocity or received energy counts as no power and no credit
    (``v = 0``, ``W = 0``).
    """

    layout = SampleLayout((ExtraJoint("_energy", position="energy_in_J", effort="energy_out_J"),))
    exact = False
    underlying = "4ch"

    def __init__(self, role: str, gains: FourChannelGains, name: str, port: PassivityPort,
                 force_gain_N_per_V: float) -> None:
        super().__init__(role, gains, name, self.underlying, force_gain_N_per_V)
        self.port = port

    @classmethod
    def create(cls, setting: LawSetting, **options: Any) -> Tdpa:
        model = setting.model
        gains = FourChannelGains.preset(cls.underlying, setting.gain_set, model.valve.rated_input_V,
                                        model.force_gain_N_per_V)
        port = PassivityPort(setting.params(PassivityParams), setting.period_s,
                             model.force_gain_N_per_V * gains.saturation_V, setting.velocity_noise_m_per_s,
                             energy_reflection=bool(options.get("energy_reflection", False)))
        return cls(setting.role, gains, setting.entry.name, port, model.force_gain_N_per_V)

    def check_gains(self, gains: FourChannelGains) -> None:
        super().check_gains(gains)
        if not (gains.c2 == gains.c3 > 0.0 and gains.cm == -gains.c4 == gains.c1):
            raise ValueError("tdpa needs the 4-channel position-force gains (C_2 = C_3 > 0, C_m = -C_4 = C_1)")

    def _inputs(self, v: float, remote: Remote) -> tuple[float, float]:
        """The velocity and the other side's released energy the port books (a bad reading: none, no credit)."""
        e_r = remote.extras[0] if remote.extras else 0.0
        if not (math.isfinite(v) and math.isfinite(e_r)):
            return 0.0, self.port.energy_debit_J
        return v, e_r

    def master_command(self, y: float, v: float, f: float, remote: Remote, w: float, anchor_m: float) -> float:
        g = self.gains
        v, e_r = self._inputs(v, remote)
        y_r, f_r = remote.position_m, remote.force_N
        y_s = y_r if w >= 1.0 else anchor_m + w * (y_r - anchor_m)
        force_ref = (g.cm * y + g.c4 * y_s) / g.c3 + (f_r if w >= 1.0 else w * f_r)
        alpha = self.port.step(-f * v, v, e_r)
        return -g.c3 * (force_ref + alpha * v) + g.c6 * f

    def slave_command(self, y: float, v: float, f: float, remote: Remote, w: float, anchor_m: float) -> float:
        g = self.gains
        v, e_r = self._inputs(v, remote)
        y_r = remote.position_m
        ref = y_r if w >= 1.0 else anchor_m + w * (y_r - anchor_m)
        force_ref = (g.c1 * ref - g.cs * y) / g.c3 + w * remote.force_N
        alpha = self.port.step(f * v, v, e_r)
        return g.c3 * (force_ref - alpha * v) - w * g.c5 * f

    def idle(self, v: float, remote: Remote) -> None:
        v, e_r = self._inputs(v, remote)
        self.port.step(0.0, v, e_r)

    @property
    def dissipated_J(self) -> float:
        return float(self.port.dissipated_J)

    def outgoing(self) -> tuple[float, ...]:
        return (self.port.energy_sent_J, self.port.energy_debit_J)

    def status_values(self) -> dict[str, str]:
        return self.port.status_values()

    def record(self) -> dict[str, Any]:
        return {"controller": {**asdict(self.gains), "passivity": True,
                               "energy_reflection": self.port.energy_reflection},
                "passivity": asdict(self.port.params)}
