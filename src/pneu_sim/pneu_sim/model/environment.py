"""Environment of the slave, Eq. (18): free up to y_c, an impedance beyond.

``Z_e(s) = M_e s^2 + B_e s + K_e`` in contact (soft: 10 s^2 + 100 s + 200,
stiff: 1e3 s^2 + 1e4 s + 2e5), zero in free motion.  Contact is physical:
the impedance is a body of mass ``M_e`` on a spring and damper, resting with
its surface at ``y_c``, behind a unilateral contact (see
:mod:`pneu_sim.model.kernel`).  At impact slave and body share their momentum; the
body never pulls the slave; after separation it relaxes on its own.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pneu_sim.model.params import InvalidField, finite, non_negative

ENVIRONMENTS = ("free", "soft", "stiff")
"""Environment names known to the scenarios and the command lines."""


@dataclass(frozen=True)
class EnvironmentParams:
    """One environment.

    Attributes
    ----------
    contact_position_m : float
        y_c, position of the surface at rest, m.
    mass_kg : float
        M_e, kg.
    damping_Ns_per_m : float
        B_e, N s/m.
    stiffness_N_per_m : float
        K_e, N/m.
    """

    contact_position_m: float
    mass_kg: float
    damping_Ns_per_m: float
    stiffness_N_per_m: float

    def __post_init__(self) -> None:
        finite(self, "contact_position_m")
        non_negative(self, "mass_kg", "damping_Ns_per_m", "stiffness_N_per_m")
        if self.mass_kg == 0.0 and (self.damping_Ns_per_m > 0.0 or self.stiffness_N_per_m > 0.0):
            raise InvalidField("mass_kg", "must be > 0 for an environment with damping or stiffness")

    @property
    def is_free(self) -> bool:
        """True when there is nothing to touch (Z_e = 0)."""
        return self.mass_kg == 0.0

    def packed(self) -> np.ndarray:
        """``[enabled, M_e, B_e, K_e, y_rest]`` for the kernel."""
        return np.array([0.0 if self.is_free else 1.0, self.mass_kg, self.damping_Ns_per_m,
                         self.stiffness_N_per_m, self.contact_position_m], dtype=np.float64)
