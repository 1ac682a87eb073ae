"""Built-in parameter sets, from Table I of Patel & Prajapati (2014).

Table I gives, for boom, arm and bucket: mass, COM offsets (x̄, ȳ), Izz and
the link length.  Everything else is our choice, stated here:

* ``ixx = 0.2 izz`` and ``iyy = izz``, products zero: a link of square
  cross-section about a third as wide as it is long (for such a box
  ixx/izz = 2w²/(L²+w²) = 0.2 at w = L/3).  Planar motion (swing at rest)
  involves izz only, so the digging-mode torques of boom, arm and bucket do
  not depend on this choice.
* The swing link (not in the paper's 3-DOF model): 45 kg, COM 0.12 m ahead
  of and 0.15 m above the swing bearing, inertia about the COM
  diag(0.9, 1.1, 0.8) kg·m², a compact casting.
* The boom foot sits 0.20 m ahead of and 0.40 m above the swing bearing.
  With the swing at rest, neither the swing link nor this offset changes the
  torques of joints 2-4 (the base does not move).
* Joint limits contain the digging cycle reconstructed from section IX
  (boom 117.64°, arm 120.46°, bucket 157.52° around the breakout pose of
  Table I, see :mod:`backhoe.motion.trajectory`); velocity and effort
  limits are of the order of a mini excavator's (they are written to the
  URDF and never enforced by the dynamics).

Actuators (the paper gives no linkage; every value below is our choice, see
:data:`PATEL2014_ACTUATORS` and docs/DESIGN.md "Actuation conventions"):

* Working (relief) pressure 20 MPa (200 bar), no back pressure: the class
  of a 1-1.5 t mini excavator (typically 20-24 MPa).  Bores / rods: boom
  75/40 mm, arm 55/35 mm, bucket 50/30 mm.  Arm and bucket are that
  class's sizes; the boom is one size up, because at the breakout of the
  paper's cycle (Table I's state and load) it pulls 57.4 kN, 182 bar on a
  75/40 rod side (308 bar on a 60/35 one).
* Pins (x, z) in m, in the link frames (origin at the link's joint, x to the
  next joint): boom cylinder from (0.855, -0.44) on the swing link (ahead of
  and below the boom foot) to (0.255, 0.12) on the boom; arm cylinder from
  (0.35, 0.45) on the boom's back to (-0.30, 0.075) on the arm's heel behind
  the arm joint; bucket cylinder from (0.05, 0.20) on the arm to H; four-bar
  J = (0.637, -0.009) on the arm, K = (0.075, 0.058) on the bucket,
  J-H 0.224 m, H-K 0.216 m, H left of J -> K.
* Found by a seeded search for the largest smallest moment arm over the
  joint limits below (which contain the digging cycle), with a dead length
  (retracted length minus stroke) of at least 0.15 m, then rounded to the
  mm: 160° of boom and arm travel and 206° of bucket travel from one
  cylinder each need short levers (a real mini excavator moves its boom
  through about 110°).  Extension raises the boom, crowds the arm and curls
  the bucket.  Moment arms over the limits: boom 0.043-0.28 m, arm
  0.052-0.31 m, bucket 0.045-0.14 m.
* Strokes (pin to pin, retracted..extended): boom 0.785..1.345 m, arm
  0.785..1.400 m, bucket 0.490..0.830 m: the lengths over the joint limits,
  rounded out to 5 mm.  Along the digging cycle the cylinders stay within
  0.90..1.34, 0.89..1.39 and 0.55..0.81 m.

``patel2014`` reads Table I physically: COM from the link's own joint, Izz
about the COM.  ``patel2014-literal`` takes Table I as printed: COM from the
paper's frame {i} at the distal end, Izz about that origin; boom and bucket
then have a negative inertia about their COM, which the consistency check
reports.  Its swing link is the same body as in ``patel2014``, rewritten in
that reading.
"""

from __future__ import annotations

import copy
import math
from typing import Any

from backhoe.exceptions import UnknownNameError
from backhoe.model import params as _params
from backhoe.model.presets_exactmpc import exactmpc

# Table I, per link: mass [kg], (x̄, ȳ) [m], Izz [kg·m²], length a_i [m].
TABLE_I: dict[str, dict[str, Any]] = {
    "boom": {"mass": 51.664, "com": (0.566861, 0.375865), "izz": 8.809856, "length": 1.34658},
    "arm": {"mass": 32.450, "com": (0.312503, 0.264238), "izz": 5.875598, "length": 0.72296},
    "bucket": {"mass": 22.007, "com": (0.400734, 0.150509), "izz": 2.343296, "length": 0.547},
}
GRAVITY = 9.81  # m/s², Table I

_LIMITS = {  # rad, rad/s, N·m
    "swing": {"lower": -math.pi / 2, "upper": math.pi / 2, "velocity": 0.8, "effort": 5000.0},
    "boom": {"lower": -1.2, "upper": 1.6, "velocity": 1.0, "effort": 20000.0},
    "arm": {"lower": -3.1, "upper": -0.3, "velocity": 1.0, "effort": 12000.0},
    "bucket": {"lower": -2.8, "upper": 0.8, "velocity": 1.2, "effort": 8000.0},
}

_SWING = {"mass": 45.0, "com": [0.12, 0.0, 0.15],
          "inertia": {"ixx": 0.9, "iyy": 1.1, "izz": 0.8, "ixy": 0.0, "ixz": 0.0, "iyz": 0.0},
          "joint_limits": _LIMITS["swing"]}


PATEL2014_ACTUATORS = {  # our choice for the paper's machine, see the module docstring
    "cylinders": {
        "boom": {"base_pin": [0.855, -0.44], "rod_pin": [0.255, 0.12], "bore": 0.075, "rod_diameter": 0.040,
                 "retracted_length": 0.785, "extended_length": 1.345, "working_pressure": 20.0e6,
                 "back_pressure": 0.0},
        "arm": {"base_pin": [0.35, 0.45], "rod_pin": [-0.30, 0.075], "bore": 0.055, "rod_diameter": 0.035,
                "retracted_length": 0.785, "extended_length": 1.400, "working_pressure": 20.0e6,
                "back_pressure": 0.0},
        "bucket": {"base_pin": [0.05, 0.20], "bore": 0.050, "rod_diameter": 0.030,
                   "retracted_length": 0.490, "extended_length": 0.830, "working_pressure": 20.0e6,
                   "back_pressure": 0.0},
    },
    "four_bar": {"J": [0.637, -0.009], "K": [0.075, 0.058], "length_JH": 0.224, "length_HK": 0.216,
                 "assembly": "left"},
}


def _table_link(name: str) -> dict:
    row = TABLE_I[name]
    izz = row["izz"]
    return {"mass": row["mass"], "com": [row["com"][0], row["com"][1], 0.0],
            "inertia": {"ixx": 0.2 * izz, "iyy": izz, "izz": izz,
                        "ixy": 0.0, "ixz": 0.0, "iyz": 0.0},
            "length": row["length"], "joint_limits": dict(_LIMITS[name])}


def patel2014() -> dict:
    """Table I, physical reading: COM from the proximal joint, Izz about the COM."""
    return {
        "format": _params.FILE_FORMAT, "name": "patel2014",
        "description": "Patel & Prajapati (2014) Table I, physical reading "
                       "(COM from the proximal joint, inertia about the COM); "
                       "swing link, boom foot, ixx, iyy and limits are backhoe's choices",
        "reading": {"com_from": "proximal_joint", "inertia_about": "com"},
        "gravity": GRAVITY, "boom_foot": [0.20, 0.40],
        "links": {"swing": copy.deepcopy(_SWING), **{n: _table_link(n) for n in TABLE_I}},
        "actuators": copy.deepcopy(PATEL2014_ACTUATORS),
    }


def patel2014_literal() -> dict:
    """Table I as printed: COM from the distal frame {i}, Izz about its origin.

    The components Table I does not give follow the same rule as in
    ``patel2014``, applied to the body this reading describes: about the COM,
    ``ixx = 0.2 izz_c``, ``iyy = izz_c`` with ``izz_c = izz - m(x̄² + ȳ²)``,
    products zero; then written about the distal origin.  So only what the
    paper prints decides whether a link is physically possible.
    """
    data = patel2014()
    for name, row in TABLE_I.items():
        x_bar, y_bar = row["com"]
        izz_c = row["izz"] - row["mass"] * (x_bar ** 2 + y_bar ** 2)
        link = data["links"][name]
        link["com"] = [row["length"] + x_bar, y_bar, 0.0]
        link["inertia"] = {"ixx": 0.2 * izz_c, "iyy": izz_c, "izz": izz_c,
                           "ixy": 0.0, "ixz": 0.0, "iyz": 0.0}
    body = _params.from_dict(data)
    literal = _params.to_reading(body, _params.Reading("distal_frame", "distal_frame"))
    data = _params.to_dict(literal)
    for name, row in TABLE_I.items():  # exactly the printed digits, no round-off
        data["links"][name]["com"] = [row["com"][0], row["com"][1], 0.0]
        data["links"][name]["inertia"]["izz"] = row["izz"]
    data["name"] = "patel2014-literal"
    data["description"] = ("Patel & Prajapati (2014) Table I as printed (COM from the "
                           "distal DH frame, Izz about its origin); physically "
                           "inconsistent for boom and bucket")
    return data


PRESETS = {"patel2014": patel2014, "patel2014-literal": patel2014_literal, "exactmpc": exactmpc}
DEFAULT_PRESET = "patel2014"


def preset(name: str) -> _params.ParameterSet:
    """The validated parameter set of a named preset; UnknownNameError listing :data:`PRESETS` otherwise."""
    if name not in PRESETS:
        raise UnknownNameError("preset", name, sorted(PRESETS))
    return _params.from_dict(PRESETS[name]())
