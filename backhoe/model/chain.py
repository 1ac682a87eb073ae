"""The neutral serial-chain description shared by every implementation.

A :class:`Chain` is a serial chain of revolute joints.  Each moving body's
frame coincides with its joint's frame (the URDF convention); the joint's
``origin`` places that frame in the previous body's frame (or the base's) at
q = 0, and the joint rotates it by ``q`` about ``axis`` (a unit vector in the
joint frame).  Each body has a mass, a COM and an inertia about the COM, in
its own frame.  A massless tip frame rides on one body.

For the backhoe (:func:`from_params`) the frames are those of docs/DESIGN.md: a
body frame at its proximal joint with x pointing at the next joint, swing
about +z, boom/arm/bucket about -y, ``bucket_teeth`` at the teeth.

:func:`backhoe.model.urdf_read.from_urdf` reads any URDF whose moving
joints form one serial chain into a :class:`Chain`.

Nothing here computes dynamics; the implementations read this description
and nothing else of each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from backhoe.model.derived import DerivedData
from backhoe.model.params import LINK_NAMES, JointLimits, ParameterSet, neutral_inertials

DEFAULT_TIP_FRAME = "bucket_teeth"
BACKHOE_JOINTS = LINK_NAMES  # each joint is named after the link it turns
BACKHOE_BODIES = tuple(f"{n}_link" for n in LINK_NAMES)


@dataclass(frozen=True)
class Joint:
    """A revolute joint.

    Attributes
    ----------
    name : str
    origin : ndarray, shape (4, 4)
        Placement of the joint frame in the parent body frame at q = 0.
    axis : ndarray, shape (3,)
        Unit rotation axis in the joint frame.
    limits : JointLimits or None
    """

    name: str
    origin: np.ndarray
    axis: np.ndarray
    limits: JointLimits | None = None

    def __post_init__(self):
        _freeze(self, "origin", "axis")


@dataclass(frozen=True)
class Body:
    """A rigid body in its joint's frame: mass [kg], COM (3,) [m], inertia about the COM (3, 3) [kg·m²]."""

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def __post_init__(self):
        _freeze(self, "com", "inertia")


@dataclass(frozen=True, eq=False)
class Chain:
    """A serial chain: ``joints[i]`` moves ``bodies[i]``.

    Immutable: its arrays (and those of its joints and bodies) are read-only
    copies, so a write raises.  A changed chain is a new chain
    (``dataclasses.replace(chain, gravity=...)``), with nothing derived yet.
    What a backend derives from a chain (its constants) is built once per
    chain by :meth:`derived` and lives as long as the chain does.

    Attributes
    ----------
    tip_frame : str
        Name of the massless tip frame (where a tip force acts).
    tip_body : int
        Index of the body carrying the tip frame.
    tip_origin : ndarray, shape (4, 4)
        Placement of the tip frame in that body's frame.
    gravity : ndarray, shape (3,)
        Gravity acceleration in the base frame, m/s².
    """

    name: str
    base: str
    joints: tuple
    bodies: tuple
    tip_frame: str
    tip_body: int
    tip_origin: np.ndarray
    gravity: np.ndarray
    source: str = ""
    _derived: DerivedData = field(default_factory=DerivedData, init=False, repr=False, compare=False)

    def __post_init__(self):
        _freeze(self, "tip_origin", "gravity")
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "bodies", tuple(self.bodies))

    def derived(self, build, *args):
        """``build(self, *args)``, computed on first use and kept with this chain (see :class:`DerivedData`)."""
        return self._derived.get(self, build, args)

    @property
    def nq(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> tuple:
        return tuple(j.name for j in self.joints)

    @property
    def is_backhoe(self) -> bool:
        """Whether the joints are the backhoe's :data:`BACKHOE_JOINTS`, in that order."""
        return self.joint_names == BACKHOE_JOINTS


def _freeze(obj, *names):
    """Replace the fields ``names`` of a frozen dataclass by read-only float64 copies."""
    for name in names:
        array = np.array(getattr(obj, name), dtype=float)
        array.setflags(write=False)
        object.__setattr__(obj, name, array)


def translation(xyz) -> np.ndarray:
    """Homogeneous transform of a pure translation, shape (4, 4)."""
    out = np.eye(4)
    out[:3, 3] = xyz
    return out


# --------------------------------------------------------------------------
# From a parameter set


def from_params(params: ParameterSet) -> Chain:
    """The backhoe chain of a parameter set (any reading), in docs/DESIGN.md frames."""
    inertials = neutral_inertials(params)
    forward, up = params.boom_foot
    links = params.links
    origins = [np.eye(4), translation((forward, 0.0, up)),
               translation((links["boom"].length, 0.0, 0.0)),
               translation((links["arm"].length, 0.0, 0.0))]
    axes = [np.array([0.0, 0.0, 1.0])] + [np.array([0.0, -1.0, 0.0])] * 3
    joints = tuple(Joint(name, origin, axis, links[link].limits)
                   for name, origin, axis, link in zip(BACKHOE_JOINTS, origins, axes, LINK_NAMES))
    bodies = tuple(Body(name, float(m), np.array(c), np.array(i))
                   for name, (m, c, i) in zip(BACKHOE_BODIES, inertials))
    return Chain(name=params.name, base="base_link", joints=joints, bodies=bodies,
                 tip_frame=DEFAULT_TIP_FRAME, tip_body=3,
                 tip_origin=translation((links["bucket"].length, 0.0, 0.0)),
                 gravity=np.array([0.0, 0.0, -params.gravity]),
                 source=f"parameters {params.name}")
