"""Declarations of the hydraulic cylinders and the bucket four-bar: parsing, validation, file form.

A parameter set may carry an ``"actuators"`` section (docs/DESIGN.md,
"Actuation conventions").  Everything is planar, in the boom plane: a pin is
a point ``(x, z)`` in the frame of the link it belongs to (origin at the
link's proximal joint, x towards the next joint, z up in the boom plane; for
the swing link, x forward and z up), in m.

* ``cylinders.boom``: ``base_pin`` on the swing link, ``rod_pin`` on the boom;
* ``cylinders.arm``: ``base_pin`` on the boom, ``rod_pin`` on the arm;
* ``cylinders.bucket``: ``base_pin`` on the arm; its rod end is the point H of
  the four-bar, so it has no ``rod_pin``.
* ``four_bar``: ``J`` on the arm (the side link's pivot), ``K`` on the bucket
  (the H-link's pin), the lengths ``length_JH`` and ``length_HK`` (m), and
  ``assembly``: ``"left"`` when H lies to the left of the line from J to K
  (counter-clockwise side in the x-z plane seen from -y), else ``"right"``.

Per cylinder: ``bore`` D and ``rod_diameter`` d (m), ``retracted_length`` and
``extended_length`` (pin to pin, m), ``working_pressure`` (relief, Pa) and,
optionally, ``back_pressure`` (Pa, default 0).  A machine without hydraulic
cylinders (an electric one with ball screws) gives ``bore``,
``rod_diameter`` and ``working_pressure`` as ``null``: it then reports forces,
and pressures only where a bore is given.

Every other field is required and unknown fields are errors, like the rest of
the parameter file.  Each physical field has a plausible range (the
``*_RANGE`` constants below; docs/DESIGN.md, "Actuation conventions", gives the
reasons): a value outside it is a typo or a wrong unit (mm given as m, bar
as Pa), and the error says which unit would fit.  The declaration is checked against the links it moves
(coinciding pins, a four-bar that cannot close, strokes that contradict the
joint limits) by :func:`backhoe.model.linkage.check_against_links`, called by
the parameter-set parser: it needs the link lengths, the limits and the
linkage's kinematics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from backhoe.exceptions import ParameterError
from backhoe.validation import json_number, json_object

CYLINDER_NAMES = ("boom", "arm", "bucket")
JOINT_OF_CYLINDER = {"boom": "boom", "arm": "arm", "bucket": "bucket"}
ASSEMBLIES = ("left", "right")
_CYLINDER_KEYS = ("base_pin", "rod_pin", "bore", "rod_diameter", "retracted_length",
                  "extended_length", "working_pressure")
_OPTIONAL_CYLINDER_KEYS = ("back_pressure",)
_FOUR_BAR_KEYS = ("J", "K", "length_JH", "length_HK", "assembly")
_TOP_KEYS = ("cylinders", "four_bar")
STROKE_TOLERANCE = 1e-4  # m: 0.1 mm, a stroke end given to the mm and a limit to 0.1 mrad still agree

# Plausible ranges (low, high) of the declared physical fields, SI; the reasons are in docs/DESIGN.md
BORE_RANGE = (0.005, 1.0)  # m: a 5 mm miniature cylinder to a 1 m press ram
ROD_DIAMETER_RANGE = (0.001, 1.0)  # m, and < the bore
WORKING_PRESSURE_RANGE = (1.0e6, 100.0e6)  # Pa: 10..1000 bar (mobile hydraulics run 200..350 bar)
LENGTH_RANGE = (0.01, 50.0)  # m: pin-to-pin lengths and the four-bar's links
PIN_COORDINATE_RANGE = (-50.0, 50.0)  # m: each coordinate of a pin in its link's frame
_OTHER_UNITS = {"m": (("mm", 1e-3),), "Pa": (("bar", 1e5), ("MPa", 1e6))}  # unit -> (name, factor to SI)


@dataclass(frozen=True)
class Cylinder:
    """One hydraulic cylinder (SI units: m, Pa).

    ``rod_pin`` is None for the bucket cylinder (its rod end is the
    four-bar's H).  ``bore``, ``rod_diameter`` and ``working_pressure`` are
    None on a machine that declares no bores.
    """

    name: str
    base_pin: tuple
    rod_pin: tuple | None
    bore: float | None
    rod_diameter: float | None
    retracted_length: float
    extended_length: float
    working_pressure: float | None
    back_pressure: float = 0.0

    @property
    def has_bore(self) -> bool:
        return self.bore is not None

    @property
    def area_head(self) -> float | None:
        """Piston area on the head side, pi D²/4, m² (None without a bore)."""
        return None if self.bore is None else math.pi * self.bore ** 2 / 4.0

    @property
    def area_rod(self) -> float | None:
        """Annulus area on the rod side, pi (D² - d²)/4, m² (None without a bore)."""
        if self.bore is None or self.rod_diameter is None:  # both or neither (from_dict checks)
            return None
        return math.pi * (self.bore ** 2 - self.rod_diameter ** 2) / 4.0


@dataclass(frozen=True)
class FourBar:
    """The bucket linkage: J (arm frame), K (bucket frame), link lengths (m), assembly."""

    J: tuple
    K: tuple
    length_JH: float
    length_HK: float
    assembly: str

    @property
    def sign(self) -> float:
        """+1 for H left of J->K, -1 for right."""
        return 1.0 if self.assembly == "left" else -1.0


@dataclass(frozen=True)
class Actuators:
    """The three cylinders (boom, arm, bucket) and the bucket four-bar."""

    cylinders: Mapping[str, Cylinder]
    four_bar: FourBar

    def __post_init__(self):  # a read-only view of its own copy: the caller's dict may change, this may not
        object.__setattr__(self, "cylinders", MappingProxyType(dict(self.cylinders)))

    def cylinder(self, name: str) -> Cylinder:
        return self.cylinders[name]

    @property
    def ordered(self) -> tuple:
        """The cylinders in the order boom, arm, bucket."""
        return tuple(self.cylinders[n] for n in CYLINDER_NAMES)


# --------------------------------------------------------------------------
# Parsing


def _unit_hint(value: float, bounds: tuple, unit: str) -> str:
    """``"; is it in bar? 200 bar is 2e+07 Pa"`` when ``value`` in another unit would lie within ``bounds``."""
    fits = [(name, value * factor) for name, factor in _OTHER_UNITS[unit] if bounds[0] <= value * factor <= bounds[1]]
    if not fits:
        return ""
    names = " or ".join(name for name, _ in fits)
    return f"; is it in {names}? " + ", ".join(f"{value:g} {name} is {si:g} {unit}" for name, si in fits)


def in_range(value: float, field: str, bounds: tuple, unit: str, what: str = "a number") -> float:
    """``value`` itself if ``bounds[0] <= value <= bounds[1]``; ParameterError naming field, value and range.

    ``unit`` is ``"m"`` or ``"Pa"``: the message says so when the value in
    mm, or in bar or MPa, would have been within the range.
    """
    if bounds[0] <= value <= bounds[1]:
        return value
    in_bar = f" ({bounds[0] / 1e5:g}..{bounds[1] / 1e5:g} bar)" if unit == "Pa" else ""
    raise ParameterError(field, value, f"{what} in {bounds[0]:g}..{bounds[1]:g} {unit}{in_bar}"
                                       f"{_unit_hint(value, bounds, unit)}")


def _length(value, field: str) -> float:
    return in_range(json_number(value, field, positive=True), field, LENGTH_RANGE, "m")


def _point(value, field: str) -> tuple:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ParameterError(field, value, "a point [x, z] in m (a list of 2 numbers)")
    return tuple(in_range(json_number(v, f"{field}[{i}]"), f"{field}[{i}]", PIN_COORDINATE_RANGE, "m",
                          "a coordinate") for i, v in enumerate(value))


def _bore_and_pressure(value, field: str) -> tuple:
    """(bore, rod_diameter, working_pressure), all numbers in their ranges or all None."""
    bore = json_number(value["bore"], f"{field}.bore", positive=True, nullable=True)
    rod = json_number(value["rod_diameter"], f"{field}.rod_diameter", positive=True, nullable=True)
    pressure = json_number(value["working_pressure"], f"{field}.working_pressure", positive=True, nullable=True)
    given = {"bore": bore, "rod_diameter": rod, "working_pressure": pressure}
    nulls = [k for k, v in given.items() if v is None]
    if len(nulls) in (1, 2):  # name the odd one out
        odd = nulls[0] if len(nulls) == 1 else next(k for k in given if k not in nulls)
        raise ParameterError(f"{field}.{odd}", given[odd],
                             "bore, rod_diameter and working_pressure all numbers, or all null (no bores)")
    if bore is None or rod is None or pressure is None:  # past the check above: all three
        return None, None, None
    in_range(bore, f"{field}.bore", BORE_RANGE, "m")
    in_range(rod, f"{field}.rod_diameter", ROD_DIAMETER_RANGE, "m")
    if rod >= bore:
        raise ParameterError(f"{field}.rod_diameter", rod, f"a number < bore ({bore} m)")
    in_range(pressure, f"{field}.working_pressure", WORKING_PRESSURE_RANGE, "Pa")
    return bore, rod, pressure


def _parse_cylinder(value, field: str, name: str) -> Cylinder:
    required = tuple(k for k in _CYLINDER_KEYS if not (name == "bucket" and k == "rod_pin"))
    json_object(value, field, required, _OPTIONAL_CYLINDER_KEYS)
    bore, rod, pressure = _bore_and_pressure(value, field)
    retracted = _length(value["retracted_length"], f"{field}.retracted_length")
    extended = _length(value["extended_length"], f"{field}.extended_length")
    if extended <= retracted:
        raise ParameterError(f"{field}.extended_length", extended, f"a number > retracted_length ({retracted} m)")
    back = json_number(value.get("back_pressure", 0.0), f"{field}.back_pressure")
    ceiling = pressure if pressure is not None else WORKING_PRESSURE_RANGE[1]
    if back < 0.0 or back >= ceiling:
        limit = f"working_pressure ({pressure} Pa)" if pressure is not None else f"{ceiling:g} Pa"
        raise ParameterError(f"{field}.back_pressure", back, f"a number >= 0 and < {limit}")
    rod_pin = None if name == "bucket" else _point(value["rod_pin"], f"{field}.rod_pin")
    return Cylinder(name, _point(value["base_pin"], f"{field}.base_pin"), rod_pin, bore, rod,
                    retracted, extended, pressure, back)


def _parse_four_bar(value, field: str) -> FourBar:
    json_object(value, field, _FOUR_BAR_KEYS)
    if value["assembly"] not in ASSEMBLIES:
        raise ParameterError(f"{field}.assembly", value["assembly"], "one of 'left', 'right'")
    return FourBar(_point(value["J"], f"{field}.J"), _point(value["K"], f"{field}.K"),
                   _length(value["length_JH"], f"{field}.length_JH"),
                   _length(value["length_HK"], f"{field}.length_HK"),
                   value["assembly"])


def from_dict(value, field: str = "actuators") -> Actuators | None:
    """Validate the file form of an actuators section (None stays None).

    Raises
    ------
    ParameterError
        Naming the first offending field, its value and what was expected.
    """
    if value is None:
        return None
    json_object(value, field, _TOP_KEYS)
    cylinders = json_object(value["cylinders"], f"{field}.cylinders", CYLINDER_NAMES)
    return Actuators({n: _parse_cylinder(cylinders[n], f"{field}.cylinders.{n}", n) for n in CYLINDER_NAMES},
                     _parse_four_bar(value["four_bar"], f"{field}.four_bar"))


def to_dict(actuators: Actuators | None):
    """The file form (inverse of :func:`from_dict`); None for no actuators."""
    if actuators is None:
        return None
    def cylinder(c: Cylinder) -> dict[str, object]:
        out: dict[str, object] = {"base_pin": list(c.base_pin)}
        if c.rod_pin is not None:
            out["rod_pin"] = list(c.rod_pin)
        out.update(bore=c.bore, rod_diameter=c.rod_diameter, retracted_length=c.retracted_length,
                   extended_length=c.extended_length, working_pressure=c.working_pressure,
                   back_pressure=c.back_pressure)
        return out
    fb = actuators.four_bar
    return {"cylinders": {n: cylinder(actuators.cylinders[n]) for n in CYLINDER_NAMES},
            "four_bar": {"J": list(fb.J), "K": list(fb.K), "length_JH": fb.length_JH,
                         "length_HK": fb.length_HK, "assembly": fb.assembly}}
