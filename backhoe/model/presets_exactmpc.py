"""The ``exactmpc`` preset: the electric excavator of eXactMPC (Python/excavatorConstants.py), dynamics and linkage.

The source is planar (x forward, y up, which are our x, z), with the boom
pivot B as origin; its angles alpha, beta, gamma (boom from horizontal, arm
relative to boom, bucket relative to arm, counter-clockwise positive) are
our q of boom, arm and bucket.  Taken from it (m, kg, kg·m²):

* boom (B -> A): A (2.050, 0), boom-cylinder rod D (1.025, 0.278),
  arm-cylinder base E (0.977, 0.737); 227.343 kg, Izz about the COM
  67.768, COM (1.025, 0.384);
* arm (A -> L): L (1.050, 0), arm-cylinder rod F (-0.251, 0.158),
  bucket-cylinder base G (-0.134, 0.320), side-link pivot J (0.880, 0);
  130.123 kg, 30.258, COM (0.225, 0.227);
* bucket (L -> M): teeth M (0.567, 0), H-link pin K (-0.014, 0.164);
  53.000 kg, 3.021, COM (0.289, 0.166);
* four-bar: J-H 0.240, H-K 0.240; boom-cylinder base C (0.135, -0.264)
  from B, on the base;
* joint limits: the source's angular limits (Python/MPC.py), boom
  -0.4737..1.0923, arm -2.5848..-0.5103, bucket -2.8659..0.7839 rad.

Our choices (the source is planar and has no swing):

* The swing link: 600 kg, COM 0.30 m behind and 0.30 m above the swing
  bearing (the counterweight side), inertia about the COM
  diag(60, 90, 110) kg·m²: a house of a 1.5-2 t machine.  Swing limits
  ±pi/2, 0.8 rad/s.
* The boom foot B sits 0.25 m ahead of and 0.55 m above the swing bearing,
  so C is at (0.385, 0.286) in the swing frame.
* ixx = 0.2 izz, iyy = izz, products zero (the rule of ``patel2014``); planar
  motion involves izz only.
* Strokes: boom 0.905..1.305 m, arm 1.046..1.556 m, bucket 0.840..1.260 m,
  the exact lengths at the source's angular limits (within 0.02 mm): its
  limits are the ends of its actuators' strokes.
* The four-bar assembly: H left of J -> K, the one for which our exact
  lengths match the source's quartic fits (1.182, 1.1574, 1.0305 m at
  alpha = 0.5, beta = -1.0, gamma = -0.5).
* Velocity limits 1 rad/s; effort limits (written to the URDF, never
  enforced by the dynamics) 30, 20 and 10 kN·m.
* It is an electric machine (ball screws): bore, rod diameter and working
  pressure are null, so it reports cylinder forces, and no pressures.
"""

from __future__ import annotations

import math

from backhoe.model import params as _params

_LIMITS = {  # rad, rad/s, N·m
    "swing": {"lower": -math.pi / 2, "upper": math.pi / 2, "velocity": 0.8, "effort": 20000.0},
    "boom": {"lower": -0.4737, "upper": 1.0923, "velocity": 1.0, "effort": 30000.0},
    "arm": {"lower": -2.5848, "upper": -0.5103, "velocity": 1.0, "effort": 20000.0},
    "bucket": {"lower": -2.8659, "upper": 0.7839, "velocity": 1.0, "effort": 10000.0},
}
_BODIES = {  # mass kg, COM (x along the link, y up in the boom plane) m, Izz about the COM kg·m², length m
    "boom": (227.343, (1.025, 0.384), 67.768, 2.050),
    "arm": (130.123, (0.225, 0.227), 30.258, 1.050),
    "bucket": (53.000, (0.289, 0.166), 3.021, 0.567),
}
BOOM_FOOT = (0.25, 0.55)  # m, (forward, up) from the swing bearing: our choice
BOOM_CYLINDER_BASE_FROM_B = (0.135, -0.264)  # m, C from B in the source


def _no_bore(base_pin, rod_pin, retracted, extended) -> dict:
    out: dict[str, object] = {"base_pin": list(base_pin)}
    if rod_pin is not None:
        out["rod_pin"] = list(rod_pin)
    out.update(bore=None, rod_diameter=None, retracted_length=retracted, extended_length=extended,
               working_pressure=None, back_pressure=0.0)
    return out


def _actuators() -> dict:
    c = [BOOM_FOOT[0] + BOOM_CYLINDER_BASE_FROM_B[0], BOOM_FOOT[1] + BOOM_CYLINDER_BASE_FROM_B[1]]
    return {"cylinders": {"boom": _no_bore(c, (1.025, 0.278), 0.905, 1.305),
                          "arm": _no_bore((0.977, 0.737), (-0.251, 0.158), 1.046, 1.556),
                          "bucket": _no_bore((-0.134, 0.320), None, 0.840, 1.260)},
            "four_bar": {"J": [0.880, 0.0], "K": [-0.014, 0.164], "length_JH": 0.240, "length_HK": 0.240,
                         "assembly": "left"}}


def _link(name: str) -> dict:
    mass, (x_bar, y_bar), izz, length = _BODIES[name]
    return {"mass": mass, "com": [x_bar, y_bar, 0.0],
            "inertia": {"ixx": 0.2 * izz, "iyy": izz, "izz": izz, "ixy": 0.0, "ixz": 0.0, "iyz": 0.0},
            "length": length, "joint_limits": dict(_LIMITS[name])}


def exactmpc() -> dict:
    """The eXactMPC machine (physical reading: COM from the proximal joint, inertia about the COM)."""
    swing = {"mass": 600.0, "com": [-0.30, 0.0, 0.30],
             "inertia": {"ixx": 60.0, "iyy": 90.0, "izz": 110.0, "ixy": 0.0, "ixz": 0.0, "iyz": 0.0},
             "joint_limits": dict(_LIMITS["swing"])}
    return {
        "format": _params.FILE_FORMAT, "name": "exactmpc",
        "description": "eXactMPC electric excavator (excavatorConstants.py): links and linkage; "
                       "swing link, boom foot, ixx, iyy, strokes and efforts are backhoe's choices",
        "reading": {"com_from": "proximal_joint", "inertia_about": "com"},
        "gravity": 9.81, "boom_foot": list(BOOM_FOOT),
        "links": {"swing": swing, **{n: _link(n) for n in _BODIES}},
        "actuators": _actuators(),
    }
