"""Cylinder forces by virtual work: ``F_c l'_c = tau_j q'_j``, so ``F_c = tau_j / (dl_c/dq_j)``.

The first formulation (docs/DESIGN.md, "Actuation conventions").  Each cylinder
moves one joint only (the bucket's through the massless four-bar), so the
joint torques of boom, arm and bucket from any inverse-dynamics method, with
the moment arms of :mod:`backhoe.model.linkage`, give the forces.  The
swing torque is not carried by a cylinder.
"""

from __future__ import annotations

import numpy as np

from backhoe.exceptions import ActuatorPoseError
from backhoe.validation import sample_name

MIN_MOMENT_ARM = 1e-9  # m: below this a cylinder is at a dead point and cannot hold a torque


def forces_from_torques(tau, moment_arms, joint_index) -> np.ndarray:
    """Cylinder forces (..., 3), N, from joint torques (..., nq), N·m, and moment arms (..., 3), m."""
    check_dead_points(moment_arms)
    return np.asarray(tau, dtype=float)[..., list(joint_index)] / moment_arms


def check_dead_points(moment_arms) -> None:
    """ActuatorPoseError where a cylinder's moment arm (..., 3) vanishes: no finite force holds its joint there."""
    small = np.abs(moment_arms) < MIN_MOMENT_ARM
    if np.any(small):
        where = tuple(int(k) for k in np.argwhere(small)[0])
        batch = where[:-1]
        sample = f" at {sample_name(batch)}" if batch else ""
        raise ActuatorPoseError(("boom", "arm", "bucket")[where[-1]],
                                f"moment arm {float(np.asarray(moment_arms)[where]):.3g} m{sample} (a dead point)",
                                f"a moment arm of at least {MIN_MOMENT_ARM} m")
