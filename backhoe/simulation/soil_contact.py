"""The soil force on the simulated machine, from the teeth's actual position.

The digging cycle's soil profile (:class:`backhoe.motion.cycle.SoilProfile`)
says how hard the soil pushes at each instant of the cycle: a sin² ramp
``s(t)`` from 0 where the reference teeth enter the ground to the full
``F_r`` at the breakout and back to 0 where they leave it, in the direction
of the soil load law (:func:`backhoe.soil.soil_force_at`).  In a closed loop
the teeth are where the *simulated* machine puts them, so here the force
acts only while the simulated teeth are below the ground plane, and its
direction follows the simulated swing angle::

    F(t, q) = s(t) F_dir(q)   if z_teeth(q) < ground_z,   else 0

A controller that keeps the bucket out of the ground feels no soil; one that
digs in early feels the load only once the profile's ramp has begun (the
profile's clock is the cycle's: soil resistance builds up with the cut).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# the chain's forward kinematics, the one the cycle uses for its teeth height
from backhoe.motion.cycle import SoilProfile, frame_positions, soil_profile
from backhoe.soil import soil_force_at


@dataclass(frozen=True)
class SoilContact:
    """A soil profile applied at the simulated teeth."""

    profile: SoilProfile

    def factor(self, t) -> np.ndarray:
        """s(t) in [0, 1], shape of ``t``."""
        return self.profile.factor(t)

    def force(self, chain, factor: float, q) -> np.ndarray:
        """World force on the bucket at the teeth, (N, 3) N, for states q (N, nq) at a time of factor s."""
        below = teeth_height(chain, q) < self.profile.ground_z
        return np.where(below, factor, 0.0)[:, None] * soil_force_at(chain, q, self.profile.load)


def teeth_height(chain, q) -> np.ndarray:
    """Height of the tip frame (the teeth) above the base frame's origin, m, shape (...,)."""
    return frame_positions(chain, q)[..., -1, 2]


def cycle_contact(chain, cycle) -> SoilContact:
    """The soil contact of a digging cycle (its profile with the paper's load, ground z = 0)."""
    return SoilContact(soil_profile(chain, cycle))
