"""Which plant a run simulates: the paper's model, or the real rig beside the MRI room.

``--plant paper`` (default) is the model of the paper (Eq. 1-4): no friction
but the viscous ``b``, no leakage, exact sensors.  ``--plant rig`` adds what
the real rig has (``params/rig.yaml``, each value with its source there):

* Stribeck + Karnopp friction with stiction (:mod:`pneu_sim.model.friction`);
* clearance leakage across the piston and to atmosphere (:mod:`pneu_sim.model.leakage`);
* the sensors the controller reads (:mod:`pneu_sim.model.rig_sensors`): LVDT noise
  and 16-bit quantization, velocity by filtered differentiation, force noise
  and offset;
* the servovalve's spool lag, slower to open than to close, and optionally
  the board's one-period I/O delay (:mod:`pneu_sim.model.spool`).

The supply pressure is independent of the plant too: ``--supply P_PA``
runs either at another supply than ``plant.yaml``'s 5.2 bar, with the
valve's characteristic (``valve.yaml``'s physical model) refitted at that
supply (:meth:`pneu_sim.config.loader.Model.plant_parts`).  The paper's rig ran at 3 bar
(``--supply 3e5``).

Hoses (:mod:`pneu_sim.model.lines`, ``params/lines.yaml``) are independent of the
plant: either plant can have them, on either side.  ``--hose L_M`` gives both
sides hoses of that length; ``--hose-master L_M`` and ``--hose-slave L_M``
set one side (:class:`HoseLengths`).  Beside an MRI room only the slave has
them: its valves stay outside the shielded room, while the master sits with
its valves at the operator's console.

The controller's design figures (K_F of :attr:`pneu_sim.config.loader.Model.force_gain_N_per_V`)
stay those of the paper's model whatever the plant: a rig's controller is
designed on the model its makers had, not on what they did not know.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pneu_sim.model.friction import FrictionParams
from pneu_sim.model.leakage import LeakageParams
from pneu_sim.model.lines import Lines
from pneu_sim.model.params import load_sections
from pneu_sim.model.rig_sensors import SensorParams
from pneu_sim.model.spool import ValveDynamics
from pneu_sim.model.valve import ValvePolynomial

MIN_SUPPLY_PA = 1.5e5
"""Lowest supply ``--supply`` accepts, Pa absolute (half a bar over the 1 bar exhaust)."""
MAX_SUPPLY_PA = 1.0e6
"""Highest supply ``--supply`` accepts, Pa absolute (10 bar; the cylinder's rating)."""
MAX_HOSE_M = 50.0
"""Longest hose ``--hose`` accepts, m (the MRI installations of the literature use up to ~10 m)."""
ROLES = ("master", "slave")
"""The two sides of the teleoperator."""
SENSOR_SEED_KEYS = {"master": 2, "slave": 3}
"""Spawn keys of the sensors' noise streams (the channel's two directions use 0 and 1)."""


@dataclass(frozen=True)
class RigParams:
    """What the real rig adds to the paper's model (``params/rig.yaml``).

    Attributes
    ----------
    friction : FrictionParams
    leakage : LeakageParams
    sensors : SensorParams
    valve : ValveDynamics
    """

    friction: FrictionParams
    leakage: LeakageParams
    sensors: SensorParams
    valve: ValveDynamics


def load_rig(file: str | Path) -> RigParams:
    """Read ``friction``, ``leakage``, ``sensors`` and ``valve_dynamics`` from ``rig.yaml``
    (:func:`~pneu_sim.model.params.load_sections`)."""
    return load_sections(RigParams, file, friction=(FrictionParams, "friction"), leakage=(LeakageParams, "leakage"),
                         sensors=(SensorParams, "sensors"), valve=(ValveDynamics, "valve_dynamics"))


@dataclass(frozen=True)
class HoseLengths:
    """Hose lengths per side, m; None on a side: that side keeps ``lines.yaml``'s.

    Wherever a ``hose_m`` is taken, a plain number means both sides; this
    gives each side its own (the MRI installation: ``HoseLengths(master_m=0.0,
    slave_m=5.0)``).
    """

    master_m: float | None = None
    slave_m: float | None = None

    def __post_init__(self) -> None:
        for name in ("master_m", "slave_m"):
            problem = check_hose(getattr(self, name))
            if problem:
                raise ValueError(f"{name} {problem}")

    def of(self, role: str) -> float | None:
        """The length of side ``role`` (``master`` or ``slave``), m, or None."""
        if role not in ROLES:
            raise ValueError(f"role must be master or slave, got {role!r}")
        return self.master_m if role == "master" else self.slave_m


def side_hose(hose_m: float | HoseLengths | None, role: str) -> float | None:
    """The hose length of side ``role`` from a ``hose_m`` given for both sides or per side, m (None: the file's)."""
    return hose_m.of(role) if isinstance(hose_m, HoseLengths) else hose_m


def hoses(lines: Lines, hose_m: float | None) -> Lines:
    """One side's hoses: ``lines`` (from ``lines.yaml``), with both chambers' lengths set to ``hose_m`` if given."""
    if isinstance(hose_m, HoseLengths):
        raise TypeError("hoses() takes one side's length; use side_hose(hose_m, role) first")
    if hose_m is None:
        return lines
    return dataclasses.replace(lines, p=dataclasses.replace(lines.p, length_m=float(hose_m)),
                               n=dataclasses.replace(lines.n, length_m=float(hose_m)))


def hosed(lines: Lines, hose_m: float | HoseLengths | None) -> bool:
    """Whether either side has a hose of non-zero length."""
    return any(h.p.length_m > 0.0 or h.n.length_m > 0.0
               for h in (hoses(lines, side_hose(hose_m, role)) for role in ROLES))


def check_supply(supply_Pa: Any) -> str | None:
    """Why ``supply_Pa`` is not a supply pressure, or None (None itself is fine: ``plant.yaml``'s)."""
    if supply_Pa is None:
        return None
    if isinstance(supply_Pa, bool) or not isinstance(supply_Pa, (int, float)) or not math.isfinite(supply_Pa):
        return f"must be a finite pressure in Pa, got {supply_Pa!r}"
    if not MIN_SUPPLY_PA <= supply_Pa <= MAX_SUPPLY_PA:
        return f"must be in [{MIN_SUPPLY_PA:g}, {MAX_SUPPLY_PA:g}] Pa absolute, got {supply_Pa!r}"
    return None


@functools.lru_cache(maxsize=16)
def valve_at(params_dir: str, supply_Pa: float) -> ValvePolynomial:
    """``valve.yaml``'s characteristic of ``params_dir`` sampled at ``supply_Pa`` on the characterization grid and
    fitted by :func:`pneu_sim.model.valve.fit_polynomial`, as ``valve_fit.yaml`` was at 5.2 bar (cached per
    directory and supply)."""
    from pneu_sim.model.params import load
    from pneu_sim.model.plant import CylinderParams
    from pneu_sim.model.valve import ValveParams, characterization_table, fit_polynomial

    base = Path(params_dir)
    plant = dataclasses.replace(load(CylinderParams, base / "plant.yaml", "plant"), supply_pressure_Pa=supply_Pa)
    rows = characterization_table(load(ValveParams, base / "valve.yaml", "valve"), plant)
    return fit_polynomial(rows[:, 0], rows[:, 1], rows[:, 2]).polynomial


def check_hose(hose_m: Any) -> str | None:
    """Why ``hose_m`` is not a hose length, or None (None itself is fine: the parameter file's)."""
    if hose_m is None or isinstance(hose_m, HoseLengths):  # a HoseLengths checked its own
        return None
    if isinstance(hose_m, bool) or not isinstance(hose_m, (int, float)) or not math.isfinite(hose_m):
        return f"must be a finite number of metres, got {hose_m!r}"
    if not 0.0 <= hose_m <= MAX_HOSE_M:
        return f"must be in [0, {MAX_HOSE_M:g}] m, got {hose_m!r}"
    return None
