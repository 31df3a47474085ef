"""Fault behaviour: checks on every received sample, the watchdog, safe hold and its re-enable.

Every sample from the other side passes :func:`check_sample` (and, in the
nodes, :func:`remote_from_joint_state` first) before the controller may use
it.  Rejected samples are counted by reason (:data:`REJECT_REASONS`) and never
reach a valve:

* ``malformed`` - bytes that do not decode as the topic's type;
* ``wrong_length`` - a JointState whose name, position, velocity or effort
  does not have one element per joint of the law's layout (one, the
  device's; with ``tdpa`` two, the device's and its energy joint: see
  :func:`remote_from_joint_state`);
* ``wrong_peer`` - a sample from another device or another session: the
  joint name must be the peer's role (``master`` or ``slave``) and
  ``header.frame_id`` the session id the orchestrator gave both nodes (a
  second master on the same domain, or a run of another scenario, has
  another one);
* ``not_finite`` - NaN or infinity in position, velocity or force;
* ``out_of_range`` - position outside the stroke by more than
  ``position_margin_m``, speed above ``max_speed_m_per_s``, |force| above
  ``max_force_N``;
* ``future`` - stamped later than the local clock plus ``future_tolerance_s``;
* ``stale`` - older than the expected one-way delay plus ``stale_margin_s``;
* ``out_of_order`` - not newer than the sample in use (a replay, a reordering).

The sample in use ages between arrivals; if its stamp gets older than the
expected delay plus ``stale_margin_s`` plus ``timeout_s`` (the most the
watchdog allows) the slave holds at once, whatever the arrival times say.

Watchdog and modes (one supervisor per side: :class:`SlaveSupervisor`, :class:`MasterSupervisor`,
on what they share in :class:`Supervisor`; :func:`supervisor_for` picks one by the role's name):

* slave: ``running`` -> ``safe_hold`` when no accepted sample has arrived for
  ``timeout_s`` (a stale sample does not count as one), or the driver reports a
  fault.  In safe hold the slave holds the position where it entered, with the
  valve input limited to ``hold_force_limit_N / K_F``: the actuator cannot push
  harder than that limit on whatever it touches.  Chosen for a patient inside
  an MRI bore: the tool neither drifts (as it would with the valves vented
  and the chambers at ambient pressure, free to be pushed by tissue or
  gravity) nor presses beyond a set force (it yields above it).  It leaves
  safe hold only on an explicit re-enable (``/slave/enable``), accepted
  while fresh samples arrive, then ``resuming``: over ``resume_s`` the
  reference moves from the hold position to the master's and the force
  terms fade in, so the command does not jump; then ``running``.
* master: ``running`` -> ``remote_lost`` after ``timeout_s`` without a slave
  sample: the force feedback and the position coupling fade to zero over
  ``fade_s``, leaving the operator a free master; when samples return they fade
  back in over ``fade_s`` (``resuming``) with no action needed.  A fault of
  the master's own driver puts it in ``safe_hold`` with its valve at 0 V
  (null) until the node is restarted.

All times are integer nanoseconds on the node's clock (the in-process
simulator's: simulated time).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

from pneu_sim.config.loader import SafetyParams
from pneu_sim.control.law import ControlLaw, Remote, SampleLayout, blend, clamp

REJECT_REASONS = ("malformed", "wrong_length", "wrong_peer", "not_finite", "out_of_range", "future", "stale",
                  "out_of_order")
SLAVE_MODES = ("running", "safe_hold", "resuming")
MASTER_MODES = ("running", "remote_lost", "resuming", "safe_hold")
NS_PER_S = 1_000_000_000
DEACTIVATED = "deactivated"
"""The reason of an operator's hold (:meth:`Supervisor.hold`: a managed node deactivated)."""


def check_sample(position_m: float, velocity_m_per_s: float, force_N: float, stamp_ns: int, now_ns: int,
                 limits: SafetyParams, stroke_m: float, expected_delay_ns: int) -> str | None:
    """Reason to reject one sample of the other side, or None to accept it."""
    if not (math.isfinite(position_m) and math.isfinite(velocity_m_per_s) and math.isfinite(force_N)):
        return "not_finite"
    margin = limits.position_margin_m
    if not (-margin <= position_m <= stroke_m + margin) or abs(velocity_m_per_s) > limits.max_speed_m_per_s \
            or abs(force_N) > limits.max_force_N:
        return "out_of_range"
    if stamp_ns - now_ns > limits.future_tolerance_s * NS_PER_S:
        return "future"
    if now_ns - stamp_ns > expected_delay_ns + limits.stale_margin_s * NS_PER_S:
        return "stale"
    return None


DEVICE_ONLY = SampleLayout()
"""The layout of a law whose samples carry the device's joint only (the 4-channel law's)."""


def remote_from_joint_state(msg: Any, peer: str, session: str, layout: SampleLayout = DEVICE_ONLY) -> Remote | str:
    """The sample of a JointState from ``peer``, or a reason to reject it.

    ``msg`` is a :class:`pneu_msgs_py.msg.JointState`, read by its fields (this layer sits below the messages').
    Its joints must be the law's (``layout``, :class:`pneu_sim.control.law.SampleLayout`): named
    ``layout.names(peer)`` (``[peer]`` for the 4-channel law, ``[peer, peer + "_energy"]`` for ``tdpa``), each
    array that long; the first joint is the device's sample, the others carry the law's values
    (:attr:`Remote.extras`).  Any other length is ``"wrong_length"``; another joint name or session
    ``"wrong_peer"``.
    """
    names = layout.names(peer)
    joints = len(names)
    if not (len(msg.name) == len(msg.position) == len(msg.velocity) == len(msg.effort) == joints):
        return "wrong_length"
    if tuple(msg.name) != names or msg.header.frame_id != session:  # names[0] is the peer's role
        return "wrong_peer"
    extras = [0.0] * len(layout.values)
    for k, slots in enumerate(layout.slots(), start=1):
        for array, index in zip((msg.position, msg.velocity, msg.effort), slots):
            if index is not None:
                extras[index] = float(array[k])
    return Remote(msg.header.stamp.to_ns(), float(msg.position[0]), float(msg.velocity[0]), float(msg.effort[0]),
                  tuple(extras))


@dataclass
class SupervisorState:
    """What a side's supervisor reports on status."""

    mode: str = "running"
    reason: str = ""
    entered_ns: int = 0
    transitions: int = 0
    rejected: dict[str, int] = field(default_factory=lambda: {r: 0 for r in REJECT_REASONS})
    enable_requests: int = 0
    enable_refused: int = 0


class Supervisor:
    """Watchdog and modes of one side: what both roles share; the law (:class:`pneu_sim.control.law.ControlLaw`)
    computes the command in each mode from the coupling weight the mode gives it.

    Use a role's class, :class:`SlaveSupervisor` or :class:`MasterSupervisor` (or :func:`supervisor_for` with the
    role's name); each writes its own modes in :meth:`_command`.

    Parameters
    ----------
    law : ControlLaw
        The side's law (of this role).
    limits : SafetyParams
    stroke_m : float
        Cylinder stroke (for the position check), m.
    force_gain_N_per_V : float
        K_F: static actuator force per volt, N/V (for the hold's force limit).
    expected_delay_ns : int
        One-way delay the channel is configured for, ns: the stale limit, and
        the grace after the start before the first sample must have arrived.
    """

    role: ClassVar[str] = ""
    """``master`` or ``slave``: the joint name of this side's samples."""

    def __init__(self, law: ControlLaw, limits: SafetyParams, stroke_m: float, force_gain_N_per_V: float,
                 expected_delay_ns: int = 0) -> None:
        if not self.role:
            raise TypeError("Supervisor is the roles' base: use SlaveSupervisor, MasterSupervisor or supervisor_for")
        if law.role != self.role:
            raise ValueError(f"the {self.role}'s supervisor needs the {self.role}'s law, got the {law.role}'s")
        if expected_delay_ns < 0:
            raise ValueError("expected_delay_ns must be >= 0")
        law.check_gains(law.gains)
        self.law = law
        self.limits = limits
        self.stroke_m = stroke_m
        self.expected_delay_ns = int(expected_delay_ns)
        self.hold_limit_V = min(law.saturation_V, limits.hold_force_limit_N / force_gain_N_per_V)
        self.state = SupervisorState()
        self._timeout_ns = int(round(limits.timeout_s * NS_PER_S))
        self._last_fresh_ns: int | None = None  # written by the receiving thread only
        self._last_stamp_ns: int | None = None
        self._armed_ns: int | None = None       # first command: start of the start-up grace
        self._last_fault_ns: int | None = None
        self._hold_m = 0.0
        self._ramp: tuple[Any, Any, int, int] | None = None

    @property
    def gains(self) -> Any:
        """The law's gains in use (during a ramp, the ramp's current ones)."""
        return self.law.gains

    def set_gains(self, gains: Any, now_ns: int, ramp_ns: int) -> None:
        """Change the law's gains while running, bumpless: from ``now_ns`` they move linearly from those in use to
        ``gains`` over ``ramp_ns`` (:func:`pneu_sim.control.law.blend`), so a gain change moves the command by at
        most ``|dC_y| |e_y| + |dC_f| |e_f|`` (the position and force errors the changed gains multiply) spread
        over ``ramp_ns / period`` periods instead of in one.  A change during a ramp starts from where that
        ramp is.

        Raises
        ------
        ValueError
            ``gains`` of another law or saturation, or that the law or the modes cannot run with
            (:meth:`pneu_sim.control.law.ControlLaw.check_gains`: C_1 = C_s; with tdpa C_2 = C_3 > 0,
            C_m = -C_4 = C_1).
        """
        self.law.check_gains(gains)
        blend(self.law.gains, gains, 1.0)  # the same law, the same saturation
        if ramp_ns < 0:
            raise ValueError("ramp_ns must be >= 0")
        self._ramp = (self.law.gains, gains, int(now_ns), int(ramp_ns))
        self._ramped(now_ns)

    def _ramped(self, now_ns: int) -> None:
        old, new, t0, n = self._ramp  # type: ignore[misc]
        w = 1.0 if n == 0 else min(1.0, max(0.0, (now_ns - t0) / n))
        self.law.gains = blend(old, new, w)
        if w >= 1.0:
            self._ramp = None

    @property
    def mode(self) -> str:
        return self.state.mode

    @property
    def ramping(self) -> bool:
        """A gain change (:meth:`set_gains`) is still being ramped in."""
        return self._ramp is not None

    def status_values(self) -> dict[str, str]:
        """Key/values for ``/{master,slave}/status``: ``mode`` first, then the reason and the counters, then the
        law's own (:meth:`pneu_sim.control.law.ControlLaw.status_values`; ``tdpa``: the passivity observer's
        energies ``tdpa_energy_in_J``, ... and the controller's counts)."""
        s = self.state
        values = {"mode": s.mode, "mode_reason": s.reason, "mode_since_ns": str(s.entered_ns),
                  "mode_changes": str(s.transitions),
                  **{f"rejected_{k}": str(v) for k, v in s.rejected.items()},
                  "enable_requests": str(s.enable_requests), "enable_refused": str(s.enable_refused)}
        values.update(self.law.status_values())
        return values

    def _enter(self, mode: str, now_ns: int, reason: str = "") -> None:
        s = self.state
        if s.mode != mode:
            s.mode, s.reason, s.entered_ns = mode, reason, now_ns
            s.transitions += 1

    def accept(self, position_m: float, velocity_m_per_s: float, force_N: float, stamp_ns: int,
               now_ns: int) -> bool:
        """Check a received sample; count it if rejected.  True: the controller may use it."""
        why = check_sample(position_m, velocity_m_per_s, force_N, stamp_ns, now_ns, self.limits, self.stroke_m,
                           self.expected_delay_ns)
        if why is None and self._last_stamp_ns is not None and stamp_ns <= self._last_stamp_ns:
            why = "out_of_order"
        if why is not None:
            self.reject(why)
            return False
        self._last_stamp_ns = stamp_ns
        self._last_fresh_ns = now_ns
        return True

    def reject(self, reason: str) -> None:
        """Count a sample rejected before :meth:`accept` (decoding, peer, length)."""
        self.state.rejected[reason] += 1

    def request_enable(self, now_ns: int) -> bool:
        """Ask to leave safe hold: counted, and refused (only the slave has a re-enable)."""
        self.state.enable_requests += 1
        self.state.enable_refused += 1
        return False

    def fault(self, now_ns: int, position_m: float, reason: str) -> None:
        """The driver failed: safe hold (the slave at ``position_m``, the master with its valve at null).

        Also drops a re-enable not yet carried out: the operator must ask again once the driver works.
        """
        self._last_fault_ns = now_ns
        self._fault_drops_enable()
        if self.mode != "safe_hold":
            if math.isfinite(position_m):
                self._hold_m = position_m
            self._enter("safe_hold", now_ns, reason)
        elif self.state.reason == DEACTIVATED:  # a fault during an operator's hold: the hold is now the fault's
            self.state.reason = reason

    def _fault_drops_enable(self) -> None:
        """What a driver fault cancels besides the mode (the slave's pending re-enable)."""

    def hold(self, now_ns: int, position_m: float, reason: str = DEACTIVATED) -> None:
        """An operator's hold (a managed node deactivated): ``safe_hold`` as on a driver fault (the slave at
        ``position_m``, the master's valve at null), with ``reason``, but no fault: :meth:`release` ends it."""
        self._fault_drops_enable()
        if self.mode != "safe_hold":
            if math.isfinite(position_m):
                self._hold_m = position_m
            self._enter("safe_hold", now_ns, reason)

    def release(self, now_ns: int) -> bool:
        """End an operator's hold (:meth:`hold`); True when accepted (nothing to end counts as accepted)."""
        return self.mode != "safe_hold"

    def _fresh(self, now_ns: int) -> bool:
        """An accepted sample within ``timeout_s``; before the first one, the start-up grace (a delay more)."""
        if self._armed_ns is None:
            self._armed_ns = now_ns
        last = self._last_fresh_ns
        if last is None:
            return now_ns - self._armed_ns <= self.expected_delay_ns + self._timeout_ns
        if self._last_stamp_ns is not None and now_ns - self._last_stamp_ns > (
                self.expected_delay_ns + self.limits.stale_margin_s * NS_PER_S + self._timeout_ns):
            return False  # the sample in use is too old, whatever the arrival times say
        return now_ns - last <= self._timeout_ns

    def command(self, now_ns: int, position_m: float, force_N: float, remote: Remote,
                velocity_m_per_s: float = 0.0) -> float:
        """Valve input (V, limited) in the current mode, after the watchdog's check at ``now_ns``: the law's
        command from the side's reading (position, force, velocity) and the other side's latest accepted
        sample ``remote``, with the mode's coupling weight, limited by the mode."""
        if self._ramp is not None:
            self._ramped(now_ns)
        return self._command(now_ns, self._fresh(now_ns), position_m, velocity_m_per_s, force_N, remote)

    def _command(self, now_ns: int, fresh: bool, y: float, v: float, f: float, remote: Remote) -> float:
        """:meth:`command` in the role's modes."""
        raise NotImplementedError


class SlaveSupervisor(Supervisor):
    """The slave's modes: ``running`` -> ``safe_hold`` (timeout or driver fault) -> re-enable -> ``resuming``
    (the reference and the force terms ramp in over ``resume_s``) -> ``running`` (module docstring)."""

    role = "slave"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._enable_pending = False

    def request_enable(self, now_ns: int) -> bool:
        """Ask to leave safe hold.

        Accepted only in safe hold, with real samples arriving (not the start-up
        grace) and no driver fault for ``timeout_s``; a refused request is not kept.
        """
        self.state.enable_requests += 1
        last = self._last_fresh_ns
        driver_ok = self._last_fault_ns is None or now_ns - self._last_fault_ns > self._timeout_ns
        if self.mode == "safe_hold" and last is not None and now_ns - last <= self._timeout_ns and driver_ok:
            self._enable_pending = True
            return True
        self.state.enable_refused += 1
        return False

    def _fault_drops_enable(self) -> None:
        self._enable_pending = False

    def release(self, now_ns: int) -> bool:
        """As a re-enable (:meth:`request_enable`): the hold ends through ``resuming`` once fresh samples
        arrive; refused without them."""
        return self.mode != "safe_hold" or self.request_enable(now_ns)

    def _update_mode(self, now_ns: int, fresh: bool, position_m: float) -> None:
        """Hold on a timeout (where the rod is); leave the hold for ``resuming`` on a re-enable with fresh samples."""
        if not fresh and self.mode != "safe_hold":
            self._hold_m = position_m if math.isfinite(position_m) else self._hold_m
            self._enable_pending = False
            self._enter("safe_hold", now_ns, "timeout")
        if self.mode == "safe_hold" and self._enable_pending and fresh:
            self._enable_pending = False
            self._enter("resuming", now_ns, "enabled")

    def _resume_fraction(self, now_ns: int) -> float:
        """How far ``resuming`` has come, 0..1; at 1 the slave is ``running`` again."""
        beta = min(1.0, (now_ns - self.state.entered_ns) / (self.limits.resume_s * NS_PER_S))
        if beta >= 1.0:
            self._enter("running", now_ns, "resumed")
        return beta

    def _command(self, now_ns: int, fresh: bool, y: float, v: float, f: float, remote: Remote) -> float:
        """Safe hold: the law idles and the slave holds where it entered (``-C_s (y - y_hold)``, limited to the
        hold's force); resuming: the law with the weight ``beta`` (the master's position taken ``beta`` of the
        way from the hold position, the force terms ``beta`` of themselves), limited by a ramp from the hold's
        limit to the valve's; running: the law, at the valve's rated input."""
        law = self.law
        self._update_mode(now_ns, fresh, y)
        if self.mode == "safe_hold":
            law.idle(v, remote)
            return clamp(-law.hold_gain_V_per_m * (y - self._hold_m), self.hold_limit_V)
        if self.mode == "resuming":
            beta = self._resume_fraction(now_ns)
            if beta < 1.0:
                limit = self.hold_limit_V + beta * (law.saturation_V - self.hold_limit_V)
                return clamp(law.command(y, v, f, remote, beta, self._hold_m), limit)
        return clamp(law.command(y, v, f, remote, 1.0, self._hold_m), law.saturation_V)


class MasterSupervisor(Supervisor):
    """The master's modes: ``running`` -> ``remote_lost`` (the coupling fades out over ``fade_s``) ->
    ``resuming`` (fades back in) -> ``running``; ``safe_hold`` (valve at null) on its own driver's fault."""

    role = "master"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._alpha = 1.0          # coupling weight, 0..1
        self._alpha_t_ns: int | None = None  # when alpha was last updated

    def _fade(self, now_ns: int, fresh: bool) -> float:
        """The coupling weight in [0, 1]: it fades out over ``fade_s`` while the slave's samples are
        missing (``remote_lost``) and back in when they return (``resuming``, then ``running``)."""
        rate = 1.0 / (self.limits.fade_s * NS_PER_S)
        dt = 0 if self._alpha_t_ns is None else max(0, now_ns - self._alpha_t_ns)
        self._alpha_t_ns = now_ns
        if fresh:
            self._alpha = min(1.0, self._alpha + rate * dt)
            if self.mode == "remote_lost":
                self._enter("resuming", now_ns, "samples back")
            if self.mode == "resuming" and self._alpha >= 1.0:
                self._enter("running", now_ns, "resumed")
        else:
            self._alpha = max(0.0, self._alpha - rate * dt)
            self._enter("remote_lost", now_ns, "timeout")
        return self._alpha

    def release(self, now_ns: int) -> bool:
        """An operator's hold ends: the coupling fades in from zero over ``fade_s`` (``resuming``; without
        fresh slave samples ``remote_lost``).  A hold on the master's own driver fault is not released."""
        if self.mode != "safe_hold":
            return True
        if self.state.reason != DEACTIVATED or self._last_fault_ns is not None:
            return False
        self._alpha, self._alpha_t_ns = 0.0, now_ns
        self._enter("resuming", now_ns, "activated")
        return True

    def _command(self, now_ns: int, fresh: bool, y: float, v: float, f: float, remote: Remote) -> float:
        """Safe hold (its own driver failed, or an operator's hold): the law idles, the valve at null; else the
        law with the fade's weight (the slave's position taken that far from the master's own, its force that
        fraction of itself), at the valve's rated input."""
        law = self.law
        if self.mode == "safe_hold":
            law.idle(v, remote)
            return 0.0
        return clamp(law.command(y, v, f, remote, self._fade(now_ns, fresh), y), law.saturation_V)


SUPERVISORS: dict[str, type[Supervisor]] = {"master": MasterSupervisor, "slave": SlaveSupervisor}
"""Each role's supervisor class, by the role's name."""


def supervisor_for(role: str, *args: Any, **kwargs: Any) -> Supervisor:
    """The supervisor of ``role`` (``master`` or ``slave``), with :class:`Supervisor`'s parameters."""
    try:
        cls = SUPERVISORS[role]
    except KeyError:
        raise ValueError("role must be master or slave") from None
    return cls(*args, **kwargs)
