"""Tool forces at the bucket teeth as ISO 6015 rates them, over the arm and bucket joint ranges.

* Bucket-cylinder tool force: the bucket cylinder alone, pushing at the
  working pressure (head side, against the back pressure on the rod side),
  turns the bucket about its pivot; the force at the teeth tangential to the
  arc about the bucket pivot is ``F_push |dl_bucket/dgamma| / |L M|`` (L the
  bucket pivot, M the teeth).  It depends on the bucket angle only.
* Arm-cylinder tool force: the arm cylinder alone, pushing at the working
  pressure, turns arm and bucket (held by its cylinder) about the arm pivot;
  the force at the teeth tangential to the arc about the arm pivot is
  ``F_push |dl_arm/dbeta| / |A M|``, with ``|A M|`` depending on the bucket
  angle.

Extension is the digging direction of both (it curls the bucket and crowds
the arm on the presets); the standard's lip is our tip frame.  Gravity and
the links' weights are left out, as the standard does.  The largest of each
over the joint ranges is the machine's rated breakout (bucket) and tearout
(arm) force.  The arm's maximum sits where the tip radius is smallest (the
bucket curled in); the arm force with the bucket at its largest tip radius,
the figure brochures usually quote, is reported beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from backhoe.actuation import hydraulics
from backhoe.actuation.cylinders import linkage
from backhoe.exceptions import BackhoeError
from backhoe.geometry import rotate_planar
from backhoe.model import linkage as kinematics  # the linkage's pose kinematics
from backhoe.model.load import Model

DEFAULT_GRID = 181  # angles per joint range


@dataclass
class ToolForces:
    """The tool-force envelope.

    Attributes
    ----------
    arm_angles : ndarray, shape (n_a,)
        The arm joint angles of the grid, rad.
    bucket_angles : ndarray, shape (n_b,)
        The bucket joint angles of the grid, rad.
    bucket_force : ndarray, shape (n_b,)
        Bucket-cylinder tool force, N.
    arm_force : ndarray, shape (n_a, n_b)
        Arm-cylinder tool force, N.
    bucket_max : float
        The rated breakout force, N, at ``bucket_max_angle`` (rad).
    bucket_max_angle : float
    arm_max : float
        The rated tearout force, N, at ``arm_max_angles`` (arm, bucket), rad.
    arm_max_angles : tuple of float
    bucket_working_pressure, arm_working_pressure : float
        Pa.
    arm_max_full_radius : float
        The arm force's maximum with the bucket at its largest tip radius, N,
        at ``arm_max_full_radius_angles`` (arm, bucket), rad.
    arm_max_full_radius_angles : tuple of float
    """

    arm_angles: np.ndarray
    bucket_angles: np.ndarray
    bucket_force: np.ndarray
    arm_force: np.ndarray
    bucket_max: float
    bucket_max_angle: float
    arm_max: float
    arm_max_angles: tuple[float, float]
    bucket_working_pressure: float
    arm_working_pressure: float
    arm_max_full_radius: float
    arm_max_full_radius_angles: tuple[float, float]


def _push_force(cylinder, name: str) -> float:
    if not cylinder.has_bore:
        raise BackhoeError(f"tool forces (ISO 6015) need the {name} cylinder's bore and working pressure; "
                           "this model declares the cylinder without a bore (null)")
    return hydraulics.force_range(cylinder)[1]


def tool_forces_of(geometry, actuators, arm_range, bucket_range, samples: int = DEFAULT_GRID) -> ToolForces:
    """The ISO 6015 tool forces over ``arm_range`` x ``bucket_range`` (each (lower, upper), rad)."""
    bucket_push = _push_force(actuators.cylinders["bucket"], "bucket")
    arm_push = _push_force(actuators.cylinders["arm"], "arm")
    beta = np.linspace(arm_range[0], arm_range[1], samples)
    gamma = np.linspace(bucket_range[0], bucket_range[1], samples)
    closes = kinematics.four_bar_closes(geometry, actuators.four_bar, gamma)
    if not np.all(closes):
        raise BackhoeError(f"the bucket four-bar cannot close at bucket angles "
                           f"{gamma[~closes].min():.4g}..{gamma[~closes].max():.4g} rad of the range")
    _, bucket_arm = kinematics.length_and_arm(geometry, actuators, "bucket", gamma)
    _, arm_arm = kinematics.length_and_arm(geometry, actuators, "arm", beta)
    teeth_x, teeth_z = rotate_planar(gamma, geometry.teeth)
    radius_bucket = np.hypot(*geometry.teeth)
    radius_arm = np.hypot(geometry.bucket_pivot[0] + teeth_x, geometry.bucket_pivot[1] + teeth_z)
    bucket_force = bucket_push * np.abs(bucket_arm) / radius_bucket
    arm_force = arm_push * np.abs(arm_arm)[:, None] / radius_arm[None, :]
    ib = int(np.argmax(bucket_force))
    ia, ja = np.unravel_index(int(np.argmax(arm_force)), arm_force.shape)
    far = int(np.argmax(radius_arm))
    ifar = int(np.argmax(arm_force[:, far]))
    return ToolForces(beta, gamma, bucket_force, arm_force, float(bucket_force[ib]), float(gamma[ib]),
                      float(arm_force[ia, ja]), (float(beta[ia]), float(gamma[ja])),
                      actuators.cylinders["bucket"].working_pressure, actuators.cylinders["arm"].working_pressure,
                      float(arm_force[ifar, far]), (float(beta[ifar]), float(gamma[far])))


def tool_forces(model: Model, samples: int = DEFAULT_GRID) -> ToolForces:
    """ISO 6015 tool forces of a model over its arm and bucket joint limits.

    Parameters
    ----------
    model : Model
        A loaded model that declares actuators with bores (the presets do).
    samples : int
        Angles per joint range, limits included.

    Returns
    -------
    ToolForces

    Raises
    ------
    NoActuatorsError
        A model without actuators.
    BackhoeError
        An arm or bucket cylinder without a bore, or a bucket range where the four-bar cannot close.
    """
    geometry, actuators = linkage(model)
    arm, bucket = (model.chain.joints[i].limits for i in geometry.joint_index[1:])
    return tool_forces_of(geometry, actuators, (arm.lower, arm.upper), (bucket.lower, bucket.upper), samples)
