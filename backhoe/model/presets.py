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

from backhoe.model import params as _params

# Table I, per link: mass [kg], (x̄, ȳ) [m], Izz [kg·m²], length a_i [m].
TABLE_I = {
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


PRESETS = {"patel2014": patel2014, "patel2014-literal": patel2014_literal}
DEFAULT_PRESET = "patel2014"
