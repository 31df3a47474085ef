"""The simulated plants a scenario may name (``--plant``, :data:`pneu_sim.config.registry.PLANTS`).

A :class:`Plant` says what its simulated cylinders are made of beyond the paper's model (Eq. 1-4): the
keyword arguments of :class:`~pneu_sim.drivers.sim_plant.SimulatedCylinder` (hoses, friction, leakage, spool
lag, sensors), the noise of the velocity the controller reads, the valve's I/O delay the linear models add,
whether its linear model is the analytic Eq. (5), and what the run's record holds of it.  Every name check and
every difference between plants is here; a new plant is one subclass and one registry line
(docs/development.md, "Adding a plant").
"""
from __future__ import annotations

import dataclasses
from dataclasses import asdict
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from pneu_sim.config.registry import PLANTS
from pneu_sim.config.scenario import Scenario
from pneu_sim.model.rig import SENSOR_SEED_KEYS, RigParams, hoses

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model


class Plant:
    """The plant of a scenario (module docstring).

    Parameters
    ----------
    model : Model
        The parameters it is made from.
    scenario : Scenario
        The run's choices it reads: its hoses (``hose_m``, per side), its seed (a noise stream per side).

    Attributes
    ----------
    analytic : bool
        Without hoses its linear model is Eq. (5) with exact sensors (class attribute); else the stability
        study linearizes the kernel's own equations.
    """

    analytic: ClassVar[bool] = False

    def __init__(self, model: Model, scenario: Scenario) -> None:
        self.model = model
        self.scenario = scenario

    def cylinder_options(self, role: str) -> dict[str, Any]:
        """Keyword arguments of :class:`~pneu_sim.drivers.sim_plant.SimulatedCylinder` for side ``role``: the
        side's hoses (the scenario's; None: ``lines.yaml``'s) and the control period, and what the plant adds."""
        return {"lines": hoses(self.model.lines, self.scenario.side_hose_m(role)),
                "period_s": self.model.period_ns / 1e9}

    def velocity_noise_m_per_s(self, period_s: float) -> float:
        """RMS noise of the velocity the controller reads, m/s (0: exact readings)."""
        return 0.0

    @property
    def io_delay_periods(self) -> int:
        """Periods between a command and the valve that receives it (the linear models add them)."""
        return 0

    def record(self) -> dict[str, Any]:
        """What the ``/scenario`` record holds of the plant beyond the model (its own parameter section)."""
        return {}


class PaperPlant(Plant):
    """The paper's model (Eq. 1-4): viscous friction only, no leakage, exact sensors, no spool lag."""

    analytic = True


class RigPlant(Plant):
    """The real rig: the paper's model with the friction, leakage, sensors and spool lag of ``params/rig.yaml``
    (:mod:`pneu_sim.model.rig`), its sensors' noise scaled by the scenario's ``sensor_noise``."""

    @property
    def rig(self) -> RigParams:
        """``rig.yaml``'s parameters, the sensors' noise (position, force) times the scenario's ``sensor_noise``."""
        rig, scale = self.model.rig, self.scenario.sensor_noise
        if scale == 1.0:
            return rig
        s = rig.sensors
        sensors = dataclasses.replace(s, position_noise_m=s.position_noise_m * scale, force_noise_N=s.force_noise_N * scale)
        return dataclasses.replace(rig, sensors=sensors)

    def cylinder_options(self, role: str) -> dict[str, Any]:
        """The paper plant's, with the rig's friction, leakage, spool lag and sensors, the sensors' noise of
        ``role`` drawn from a stream of the scenario's seed."""
        rig = self.rig
        seed = np.random.SeedSequence(self.scenario.seed, spawn_key=(SENSOR_SEED_KEYS[role],))
        return {**super().cylinder_options(role), "friction": rig.friction, "leakage": rig.leakage,
                "sensors": rig.sensors, "valve_dynamics": rig.valve, "seed": seed}

    def velocity_noise_m_per_s(self, period_s: float) -> float:
        """The rig's sensors' (:func:`pneu_sim.model.rig_sensors.velocity_noise_m_per_s`), m/s."""
        from pneu_sim.model.rig_sensors import velocity_noise_m_per_s

        return velocity_noise_m_per_s(self.rig.sensors, period_s)

    @property
    def io_delay_periods(self) -> int:
        return int(self.model.rig.valve.io_delay_periods)

    def record(self) -> dict[str, Any]:
        return {"rig": asdict(self.rig)}


def plant_for(model: Model, scenario: Scenario) -> Plant:
    """The plant ``scenario`` names (``scenario.plant``, a registry name; the scenario checked it) of ``model``."""
    cls: type[Plant] = PLANTS.entry(scenario.plant).resolve()
    return cls(model, scenario)
