"""One side of the teleoperator: its driver and its half of the 4-channel law.

Used unchanged by the in-process simulator and by the master and slave nodes,
so both run the same model and controller code.  A *driver* is anything with
``read(t_ns) -> Sensors``, ``write(u_V) -> applied_V`` and, for simulated
plants, ``advance(t0_ns, t1_ns)`` (:class:`~pneu_sim.sim_plant.SimulatedCylinder`).
"""
from __future__ import annotations

from dataclasses import dataclass

from .control import FourChannelGains, master_command, slave_command
from .hand import IntendedMotion
from .scenario import Model
from .sim_plant import Sensors, SimulatedCylinder

ROLES = ("master", "slave")


@dataclass(frozen=True)
class Remote:
    """A state sample of the other side as received: stamp (ns), position (m), velocity (m/s), force (N)."""

    stamp_ns: int
    position_m: float
    velocity_m_per_s: float
    force_N: float


class ControlSide:
    """Latest sample from the other side, and the local valve command.

    Parameters
    ----------
    role : str
        ``master`` or ``slave``.
    gains : FourChannelGains
    rest_position_m : float
        Until the first sample arrives the other side is taken at rest there
        (both devices start at rest at the same position).
    """

    def __init__(self, role: str, gains: FourChannelGains, rest_position_m: float) -> None:
        if role not in ROLES:
            raise ValueError(f"role must be one of {ROLES}")
        self.role = role
        self.gains = gains
        self.remote = Remote(0, rest_position_m, 0.0, 0.0)
        self.received = 0

    def receive(self, remote: Remote) -> None:
        """Take a sample from the other side (the newest wins)."""
        self.remote = remote
        self.received += 1

    def command(self, local: Sensors) -> float:
        """Valve input (V, saturated) from the local sensors and the latest remote sample."""
        r = self.remote
        if self.role == "master":
            return master_command(self.gains, local.position_m, local.force_N, r.position_m, r.force_N)
        return slave_command(self.gains, local.position_m, local.force_N, r.position_m, r.force_N)


def master_driver(model: Model) -> SimulatedCylinder:
    """Simulated master cylinder with the operator's hand on its rod."""
    return SimulatedCylinder(model.cylinder, model.valve, model.hand.start_m, hand=model.hand,
                             reference=IntendedMotion(model.hand), substeps=model.substeps)


def slave_driver(model: Model, environment: str) -> SimulatedCylinder:
    """Simulated slave cylinder in front of the named environment."""
    return SimulatedCylinder(model.cylinder, model.valve, model.hand.start_m,
                             environment=model.environments[environment], substeps=model.substeps)


def build_side(model: Model, role: str, gains: str, architecture: str,
               environment: str | None = None, *, driver: SimulatedCylinder | None = None,
               rest_position_m: float | None = None) -> tuple[SimulatedCylinder, ControlSide]:
    """The simulated driver and the controller side of ``role``, as a node or the simulator runs them.

    ``driver`` replaces the scenario's simulated cylinder (a test rig's, with
    its own load); ``rest_position_m`` (default: the hand's start) is where the
    controller takes the other side before its first sample.

    Raises
    ------
    pneu_sim.errors.ScenarioError
        Unknown gain set or architecture (naming the argument).
    """
    from .control import ARCHITECTURES
    from .errors import ScenarioError

    if gains not in model.gain_sets:
        raise ScenarioError("gains", f"unknown gain set {gains!r}; choose one of {', '.join(sorted(model.gain_sets))}")
    if architecture not in ARCHITECTURES:
        raise ScenarioError("arch", f"unknown architecture {architecture!r}; choose one of {', '.join(ARCHITECTURES)}")
    g = FourChannelGains.preset(architecture, model.gain_sets[gains], model.valve.rated_input_V,
                                model.force_gain_N_per_V)
    if driver is None and role == "master":
        driver = master_driver(model)
    elif driver is None:
        if environment is None:
            raise ValueError("the slave needs an environment")
        driver = slave_driver(model, environment)
    rest = model.hand.start_m if rest_position_m is None else rest_position_m
    return driver, ControlSide(role, g, rest)
