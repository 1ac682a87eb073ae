"""The linkage's pose kinematics, exact from the geometry: lengths, moment arms, the bucket four-bar, the inverse.

Part of the model, beside the declaration (:mod:`backhoe.model.actuators`):
checking a declaration against its links (:func:`check_against_links`: does
the four-bar close over the bucket's range, does a cylinder pass a dead
point, does each stroke cover its joint's range) needs exactly this, and a
model is validated when it is built.  What is computed *from* it (forces
two ways, pressures, pin loads, tool forces) lives in :mod:`backhoe.actuation`.

Planar, in the boom plane, coordinates ``(x, z)``.  A point ``p`` of a link
at joint angle ``theta`` is ``pivot + R(theta) p`` in the parent link's
frame, with ``R`` the counter-clockwise rotation (seen from -y, the joint
axis of boom, arm and bucket; docs/DESIGN.md).  Each cylinder depends on its own
joint only:

* boom: ``l = |B + R(alpha) D - C|`` (C on the swing link, D on the boom,
  B the boom joint in the swing frame): a triangle;
* arm: ``l = |A + R(beta) F - E|`` in the boom frame (E on the boom, F on the
  arm, A the arm joint): a triangle;
* bucket: K is carried by the bucket, ``K_arm = L + R(gamma) K``; H is where
  the circles of radius J-H about J and H-K about K_arm meet (on the declared
  side of J -> K); ``l = |H - G|``.

Moment arms ``dl/dq`` are differentiated exactly: for a triangle
``dl/dtheta = u . perp(R p)`` (u the unit vector along the cylinder, perp the
+90° rotation); for the four-bar, H moves so that both link lengths stay
fixed, ``(H - J) . dH = 0`` and ``(H - K) . (dH - dK) = 0``, whose solution is
``dH = (n2 . dK) / (n1 x n2) perp(n1)``, ``n1 = H - J``, ``n2 = H - K``.

Batched: angles of any shape ``(...)``; results ``(...)`` per cylinder or
``(..., 3)`` in the order boom, arm, bucket.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from backhoe.exceptions import ActuatorPoseError, ParameterError
from backhoe.geometry import cos_sin, rotate_planar, turn_planar, wrap_angle
from backhoe.model.actuators import (
    CYLINDER_NAMES,
    JOINT_OF_CYLINDER,
    STROKE_TOLERANCE,
    Actuators,
    FourBar,
)
from backhoe.validation import sample_label, sample_name

MIN_PIN_DISTANCE = 1e-6  # m: pins closer than this coincide
RANGE_SAMPLES = 2001  # joint angles sampled when checking a layout against a joint range
CLOSE_TOLERANCE = 1e-12  # relative: a four-bar at exactly its dead point still closes
_CHUNK = 4096  # states per piece in the batched functions


@dataclass(frozen=True)
class LinkageGeometry:
    """Joint positions of the boom plane, m.

    ``boom_pivot`` is the boom joint in the swing frame, ``arm_pivot`` the arm
    joint in the boom frame, ``bucket_pivot`` the bucket joint in the arm
    frame, ``teeth`` the tip frame in the bucket frame, each ``(x, z)``.
    ``joint_index`` maps boom/arm/bucket to their index in q.
    """

    boom_pivot: tuple
    arm_pivot: tuple
    bucket_pivot: tuple
    teeth: tuple
    joint_index: tuple = (1, 2, 3)


def geometry_of_chain(chain) -> LinkageGeometry:
    """The boom-plane joint positions of a backhoe chain (joints swing, boom, arm, bucket)."""
    def xz(transform):
        return (float(transform[0, 3]), float(transform[2, 3]))
    joints = chain.joints
    return LinkageGeometry(xz(joints[1].origin), xz(joints[2].origin), xz(joints[3].origin),
                           xz(chain.tip_origin))


# --------------------------------------------------------------------------
# Triangles (boom, arm)


def _triangle(cs, pivot, fixed, moving):
    """Length and dl/dtheta of |pivot + R(theta) moving - fixed|, R given as (cos, sin)."""
    rx, rz = turn_planar(cs, moving)
    dx, dz = rx + (pivot[0] - fixed[0]), rz + (pivot[1] - fixed[1])
    length = np.sqrt(dx * dx + dz * dz)
    return length, (dz * rx - dx * rz) / length


def triangle_pins(geometry: LinkageGeometry, actuators: Actuators, name: str) -> tuple[tuple, tuple, tuple | None]:
    """(pivot, fixed pin, moving pin) of the boom or arm cylinder, in the parent frame / child frame."""
    c = actuators.cylinders[name]
    pivot = geometry.boom_pivot if name == "boom" else geometry.arm_pivot
    return pivot, c.base_pin, c.rod_pin


# --------------------------------------------------------------------------
# The bucket four-bar


def _k_in_arm(geometry, four_bar: FourBar, cs):
    kx, kz = turn_planar(cs, four_bar.K)
    return geometry.bucket_pivot[0] + kx, geometry.bucket_pivot[1] + kz, kx, kz


def _closure(geometry, four_bar: FourBar, cs):
    """Squared distance J-K (...) and whether the links reach: |a - b| <= |JK| <= a + b."""
    kx, kz, _, _ = _k_in_arm(geometry, four_bar, cs)
    dx, dz = kx - four_bar.J[0], kz - four_bar.J[1]
    dist2 = dx * dx + dz * dz
    a, b = four_bar.length_JH, four_bar.length_HK
    slack = CLOSE_TOLERANCE * (a + b)
    return dist2, (dist2 <= (a + b + slack) ** 2) & (dist2 >= max(abs(a - b) - slack, 0.0) ** 2)


def four_bar_closes(geometry, four_bar: FourBar, gamma) -> np.ndarray:
    """Boolean (...): can the four-bar close at bucket angles gamma?"""
    return _closure(geometry, four_bar, cos_sin(gamma))[1]


def four_bar_point_h(geometry, four_bar: FourBar, gamma):
    """H in the arm frame, and the bucket pin K in the arm frame, at bucket angles gamma.

    Returns
    -------
    h : tuple of arrays (x, z), shape (...)
    k : tuple of arrays (x, z), shape (...)
    dk : tuple of arrays, dK/dgamma, shape (...)
    Only valid where :func:`four_bar_closes`; elsewhere H is the nearest
    point (the links stretched or folded), never NaN.
    """
    return _point_h(geometry, four_bar, cos_sin(gamma))


def _point_h(geometry, four_bar: FourBar, cs, with_closure: bool = False):
    kx, kz, rkx, rkz = _k_in_arm(geometry, four_bar, cs)
    jx, jz = four_bar.J
    dx, dz = kx - jx, kz - jz
    dist2 = dx * dx + dz * dz
    a, b = four_bar.length_JH, four_bar.length_HK
    inverse = 1.0 / np.sqrt(dist2)
    along = (a * a - b * b + dist2) * (0.5 * inverse)
    reach = a * a - along * along  # >= 0 exactly where the links meet: |a - b| <= |JK| <= a + b
    across = four_bar.sign * np.sqrt(np.maximum(reach, 0.0))
    ux, uz = dx * inverse, dz * inverse
    hx, hz = jx + along * ux - across * uz, jz + along * uz + across * ux
    if with_closure:
        return (hx, hz), (kx, kz), (-rkz, rkx), reach >= -2.0 * CLOSE_TOLERANCE * a * a
    return (hx, hz), (kx, kz), (-rkz, rkx)


def _bucket(geometry, actuators: Actuators, cs, with_closure: bool = False):
    """Length and dl/dgamma of the bucket cylinder G -> H, R(gamma) given as (cos, sin) (and the closure mask)."""
    (hx, hz), (kx, kz), (dkx, dkz), closes = _point_h(geometry, actuators.four_bar, cs, with_closure=True)
    jx, jz = actuators.four_bar.J
    n1x, n1z, n2x, n2z = hx - jx, hz - jz, hx - kx, hz - kz
    rate = (n2x * dkx + n2z * dkz) / (n1x * n2z - n1z * n2x)  # dH = rate * perp(n1)
    gx, gz = actuators.cylinders["bucket"].base_pin
    cx, cz = hx - gx, hz - gz
    length = np.sqrt(cx * cx + cz * cz)
    if with_closure:
        return length, rate * (cz * n1x - cx * n1z) / length, closes
    return length, rate * (cz * n1x - cx * n1z) / length


def lengths_of_joint(geometry, actuators: Actuators, name: str, angles) -> np.ndarray:
    """Length (...) of cylinder ``name`` at its own joint's angles (...), m (no closure check)."""
    return length_and_arm(geometry, actuators, name, angles)[0]


def length_and_arm(geometry, actuators: Actuators, name: str, angles):
    """Length (...) m and moment arm dl/dq (...) m of one cylinder at its own joint's angles (...)."""
    return _length_and_arm(geometry, actuators, name, cos_sin(angles))


def _length_and_arm(geometry, actuators, name, cs):
    if name == "bucket":
        return _bucket(geometry, actuators, cs)
    return _triangle(cs, *triangle_pins(geometry, actuators, name))


# --------------------------------------------------------------------------
# Public, batched (..., nq) -> (..., 3)


def _joint_angles(geometry, q):
    q = np.asarray(q, dtype=float)
    return [np.ascontiguousarray(q[..., i]) for i in geometry.joint_index]


def check_closes(geometry, actuators: Actuators, q, joint_names, closes=None):
    """ActuatorPoseError naming the samples where the four-bar cannot close (q (..., nq)).

    ``closes`` (...) is the closure mask when the caller has it already.
    """
    gamma = _joint_angles(geometry, q)[2]
    if closes is None:
        closes = four_bar_closes(geometry, actuators.four_bar, gamma)
    if np.all(closes):
        return
    bad = np.argwhere(~np.atleast_1d(closes))
    gamma = np.atleast_1d(gamma)
    batched, name = np.ndim(q) > 1, joint_names[geometry.joint_index[2]]
    shown = "; ".join(f"{sample_label(i, batched)}{name} = {float(gamma[tuple(i)]):.6g} rad" for i in bad[:5])
    more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
    raise ActuatorPoseError("bucket", f"the bucket four-bar cannot close ({shown}{more})",
                            "bucket angles at which J-H and H-K reach between J and K")


def lengths_and_moment_arms(geometry, actuators: Actuators, q, joint_names=("swing", "boom", "arm", "bucket")):
    """Cylinder lengths l (m) and moment arms dl_c/dq_c (m), each (..., 3).

    Raises ActuatorPoseError where the four-bar cannot close.
    """
    q = np.asarray(q, dtype=float)
    angles = q[..., list(geometry.joint_index)].reshape(-1, 3)
    lengths, arms = np.empty_like(angles), np.empty_like(angles)
    closes = np.empty(angles.shape[0], dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):  # where the four-bar cannot close: raised below
        for start in range(0, angles.shape[0], _CHUNK):  # cache-sized pieces: the temporaries stay in cache
            part = slice(start, start + _CHUNK)
            for k, name in enumerate(CYLINDER_NAMES[:2]):
                lengths[part, k], arms[part, k] = _triangle(cos_sin(angles[part, k]),
                                                            *triangle_pins(geometry, actuators, name))
            lengths[part, 2], arms[part, 2], closes[part] = _bucket(geometry, actuators, cos_sin(angles[part, 2]),
                                                                    with_closure=True)
    check_closes(geometry, actuators, q, joint_names, closes.reshape(q.shape[:-1]))
    if not np.isfinite(arms.sum()):  # H, J and K in line: the linkage locks, dH/dgamma is infinite
        bad = int(np.flatnonzero(~np.isfinite(arms).all(axis=-1))[0])
        raise ActuatorPoseError("bucket", f"the four-bar is at its dead point (J, H, K in line) at flat sample "
                                          f"{bad}, bucket = {float(angles[bad, 2]):.6g} rad",
                                "a bucket angle away from the four-bar's dead point")
    return lengths.reshape(q.shape[:-1] + (3,)), arms.reshape(q.shape[:-1] + (3,))


# --------------------------------------------------------------------------
# Inverse: joint angles from cylinder lengths


def _side(ax, az, bx, bz) -> np.ndarray:
    return np.sign(ax * bz - az * bx)


def _branches(geometry: LinkageGeometry, actuators: Actuators, references: tuple):
    """Which solution of each inverse the layout is in, read at the reference angles."""
    out = {}
    for name, ref in zip(("boom", "arm"), references):
        pivot, fixed, moving = triangle_pins(geometry, actuators, name)
        rx, rz = rotate_planar(ref, moving)
        out[name] = float(_side(fixed[0] - pivot[0], fixed[1] - pivot[1], rx, rz)) or 1.0
    (hx, hz), (kx, kz), _ = four_bar_point_h(geometry, actuators.four_bar, references[2])
    gx, gz = actuators.cylinders["bucket"].base_pin
    jx, jz = actuators.four_bar.J
    lx, lz = geometry.bucket_pivot
    out["h"] = float(_side(jx - gx, jz - gz, hx - gx, hz - gz)) or 1.0
    out["k"] = float(_side(hx - lx, hz - lz, kx - lx, kz - lz)) or 1.0
    return out


def _circle_meet(px, pz, ra, qx, qz, rb, sign):
    """The meeting point of circle(P, ra) and circle(Q, rb) on side ``sign`` of P -> Q; and whether they meet."""
    dx, dz = qx - px, qz - pz
    dist = np.hypot(dx, dz)
    along = (ra * ra - rb * rb + dist * dist) / (2.0 * dist)
    h2 = ra * ra - along * along
    meets = h2 >= -CLOSE_TOLERANCE * ra * ra
    across = sign * np.sqrt(np.maximum(h2, 0.0))
    ux, uz = dx / dist, dz / dist
    return px + along * ux - across * uz, pz + along * uz + across * ux, meets


def _triangle_angle(length, pivot, fixed, moving, sign, reference):
    """theta with |pivot + R(theta) moving - fixed| = length, on the reference branch."""
    px, pz = fixed[0] - pivot[0], fixed[1] - pivot[1]
    rp, rm = np.hypot(px, pz), np.hypot(*moving)
    cos_gap = (rm * rm + rp * rp - length * length) / (2.0 * rm * rp)
    meets = np.abs(cos_gap) <= 1.0 + 1e-12
    gap = np.arccos(np.clip(cos_gap, -1.0, 1.0))
    theta = np.arctan2(pz, px) + sign * gap - np.arctan2(moving[1], moving[0])
    return wrap_angle(theta, reference), meets


def _inverse(geometry, actuators: Actuators, lengths: np.ndarray, branch: dict, references) -> tuple[list, list]:
    """Per cylinder the joint angles (...) on ``branch`` and whether the length is reachable (...)."""
    out, reachable = [], []
    for i, name in enumerate(("boom", "arm")):
        theta, meets = _triangle_angle(lengths[..., i], *triangle_pins(geometry, actuators, name),
                                       branch[name], references[i])
        out.append(theta)
        reachable.append(meets)
    fb = actuators.four_bar
    gx, gz = actuators.cylinders["bucket"].base_pin
    hx, hz, meets_h = _circle_meet(gx, gz, lengths[..., 2], fb.J[0], fb.J[1], fb.length_JH, branch["h"])
    lx, lz = geometry.bucket_pivot
    kx, kz, meets_k = _circle_meet(lx, lz, np.hypot(*fb.K), hx, hz, fb.length_HK, branch["k"])
    gamma = np.arctan2(kz - lz, kx - lx) - np.arctan2(fb.K[1], fb.K[0])
    out.append(wrap_angle(gamma, references[2]))
    reachable.append(meets_h & meets_k)
    return out, reachable


def joint_angles_from_lengths(geometry, actuators: Actuators, lengths, references):
    """Joint angles (..., 3) of boom, arm, bucket from cylinder lengths (..., 3), rad.

    The solution is the branch the linkage is in at ``references`` (the
    middle of the joint ranges), wrapped to within pi of them.  Raises
    ActuatorPoseError naming the cylinder and the length where no pose has
    that length.
    """
    lengths = np.asarray(lengths, dtype=float)
    branch = _branches(geometry, actuators, tuple(float(r) for r in references))
    with np.errstate(over="ignore", invalid="ignore"):  # lengths near 1e308 reach nothing: raised below
        out, reachable = _inverse(geometry, actuators, lengths, branch, references)
    for name, ok, i in zip(CYLINDER_NAMES, reachable, range(3)):
        if not np.all(ok):
            bad = np.argwhere(~np.atleast_1d(ok))[0]
            value = float(np.atleast_1d(lengths[..., i])[tuple(bad)])
            where = f" ({sample_name(bad)})" if lengths.ndim > 1 else ""
            raise ActuatorPoseError(name, f"no pose of the linkage has a {name} cylinder length of "
                                          f"{value:.6g} m{where}",
                                    "a length the linkage can reach")
    return np.stack(out, axis=-1)


# --------------------------------------------------------------------------
# The declaration checked against the links, over each joint's range


def _distinct(p, q, field: str, what: str):
    if math.dist(p, q) < MIN_PIN_DISTANCE:
        raise ParameterError(field, list(p), f"a pin apart from {what} at {list(q)} (they coincide)")


def _pins(cylinder) -> dict:
    """The pins of a cylinder as the file gives them (what a dead point is made of)."""
    pins = {"base_pin": list(cylinder.base_pin)}
    if cylinder.rod_pin is not None:
        pins["rod_pin"] = list(cylinder.rod_pin)
    return pins


def _check_four_bar_closes(geometry, four_bar: FourBar, angles: np.ndarray, field: str):
    """ParameterError naming the link lengths when the four-bar cannot close at some bucket angle of ``angles``."""
    closes = four_bar_closes(geometry, four_bar, angles)
    if np.all(closes):
        return
    lower, upper = float(angles[0]), float(angles[-1])
    if not np.any(closes):
        expected = (f"a linkage that closes somewhere in the bucket range {lower:.4g}..{upper:.4g} rad "
                    "(it closes nowhere)")
    else:
        bad = angles[~closes]
        expected = (f"a linkage that closes over the bucket range {lower:.4g}..{upper:.4g} rad "
                    f"(it cannot close at bucket angles {bad.min():.4g}..{bad.max():.4g} rad)")
    raise ParameterError(field, {"length_JH": four_bar.length_JH, "length_HK": four_bar.length_HK}, expected)


def check_against_links(actuators: Actuators, geometry, limits: Mapping, field: str = "actuators"):
    """Check a layout against the links: pins, four-bar closure, strokes over the joint limits.

    Parameters
    ----------
    actuators : Actuators
    geometry : LinkageGeometry
        Joint positions of the links (:class:`LinkageGeometry`).
    limits : mapping joint name -> (lower, upper), rad

    Raises
    ------
    ParameterError
        For pins that coincide, a four-bar that cannot close somewhere in the
        bucket's joint range, a cylinder that passes a dead point (its moment
        arm changes sign) within its joint's range, or a stroke that does not
        cover the length the cylinder needs over that range.
    """
    cyl, fb = actuators.cylinders, actuators.four_bar
    _distinct(cyl["boom"].base_pin, geometry.boom_pivot, f"{field}.cylinders.boom.base_pin", "the boom joint")
    _distinct(cyl["boom"].rod_pin, (0.0, 0.0), f"{field}.cylinders.boom.rod_pin", "the boom joint")
    _distinct(cyl["arm"].base_pin, geometry.arm_pivot, f"{field}.cylinders.arm.base_pin", "the arm joint")
    _distinct(cyl["arm"].rod_pin, (0.0, 0.0), f"{field}.cylinders.arm.rod_pin", "the arm joint")
    _distinct(fb.J, geometry.bucket_pivot, f"{field}.four_bar.J", "the bucket joint")
    _distinct(fb.K, (0.0, 0.0), f"{field}.four_bar.K", "the bucket joint")
    _distinct(cyl["bucket"].base_pin, fb.J, f"{field}.cylinders.bucket.base_pin", "the four-bar's J")
    for name in CYLINDER_NAMES:
        lower, upper = limits[JOINT_OF_CYLINDER[name]]
        angles = np.linspace(lower, upper, RANGE_SAMPLES)
        if name == "bucket":
            _check_four_bar_closes(geometry, fb, angles, f"{field}.four_bar")
        lengths, arms = length_and_arm(geometry, actuators, name, angles)
        flips = np.flatnonzero(np.sign(arms[1:]) != np.sign(arms[:-1]))
        if flips.size:
            raise ParameterError(
                f"{field}.cylinders.{name}", _pins(cyl[name]),
                f"a cylinder whose moment arm keeps its sign over the {JOINT_OF_CYLINDER[name]} joint limits "
                f"{lower:.4g}..{upper:.4g} rad (it passes a dead point near {angles[flips[0]]:.4g} rad)")
        low, high = float(lengths.min()), float(lengths.max())
        c = cyl[name]
        if low < c.retracted_length - STROKE_TOLERANCE or high > c.extended_length + STROKE_TOLERANCE:
            raise ParameterError(
                f"{field}.cylinders.{name}", [c.retracted_length, c.extended_length],
                f"a stroke covering {low:.6g}..{high:.6g} m, the lengths over the {JOINT_OF_CYLINDER[name]} "
                f"joint limits {lower:.4g}..{upper:.4g} rad (retracted_length..extended_length contradicts them)")


def attach(params, actuators: Actuators, field: str = "actuators"):
    """The parameter set with its actuators, after checking them against its links.

    ``params`` is a :class:`~backhoe.model.params.ParameterSet`; the link
    lengths, the boom foot and the joint limits come from it.
    """
    links = params.links
    geometry = LinkageGeometry(tuple(params.boom_foot), (links["boom"].length, 0.0),
                               (links["arm"].length, 0.0), (links["bucket"].length, 0.0))
    limits = {n: (links[n].limits.lower, links[n].limits.upper) for n in CYLINDER_NAMES}
    check_against_links(actuators, geometry, limits, field)
    return replace(params, actuators=actuators)
