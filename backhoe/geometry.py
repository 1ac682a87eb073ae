"""Geometry shared by every module: one copy of each rotation and position formula.

* Trigonometry: :func:`cos_sin` (cos and sin from tan(q/2)), :func:`wrap_angle`.
* Rotations: :func:`skew` (the cross-product matrix), :func:`rotation`
  (Rodrigues), :func:`rpy_from_matrix` (URDF roll-pitch-yaw),
  :func:`rotation_taking_x_to`; in the boom plane :func:`rotate_planar` and
  :func:`turn_planar`.
* Inertia: :func:`parallel_axis`.
* Forward kinematics of a neutral chain (:class:`backhoe.model.chain.Chain`):
  :func:`body_frames`, :func:`frame_positions`, :func:`tip_position`.

Lagrange-Euler and Newton-Euler (:mod:`backhoe.dynamics.lagrange_euler`,
:mod:`backhoe.dynamics.newton_euler`) and the force balance
(:mod:`backhoe.actuation.force_balance`) keep their own kinematics, skew
matrices and equations: their independence from each other is what their
agreement measures.  They share :func:`cos_sin` only, which is trigonometry,
not dynamics: Pinocchio computes its own sines and cosines, so an error in it
could not hide behind an agreement.

The bottom layer: numpy and the standard library only.
"""

from __future__ import annotations

import math

import numpy as np

# --------------------------------------------------------------------------
# Trigonometry


def cos_sin(q, out=None):
    """cos q and sin q, from t = tan(q/2): cos = (1 - t²)/(1 + t²), sin = 2t/(1 + t²).

    Parameters
    ----------
    q : array_like, shape (...)
        rad.
    out : pair of ndarray, shape of q, optional
        (cos, sin) arrays to write into (no temporaries); they must not
        share memory with ``q``.

    Returns
    -------
    (ndarray, ndarray), shape of q
        ``out`` when given.

    numpy evaluates ``tan`` with SIMD code and ``sin``, ``cos`` one element at
    a time (about 1.5 against 5-15 ns per angle here); the result is within
    3e-16 of ``np.cos``, ``np.sin`` (at q = pi, t ~ 1.6e16 and the result is
    (-1, 1.2e-16), not NaN).  Both forms run the same operations in the same
    order, so they give the same bits.  Shared by the dynamics kernels, see
    the module docstring.
    """
    if out is None:
        t = np.tan(np.multiply(q, 0.5))
        u = 2.0 / (1.0 + t * t)
        return u - 1.0, t * u
    u, t = out[0], out[1]                                 # u becomes cos, t sin
    np.multiply(q, 0.5, out=t)
    np.tan(t, out=t)
    np.multiply(t, t, out=u)
    u += 1.0
    np.divide(2.0, u, out=u)
    np.multiply(t, u, out=t)
    u -= 1.0
    return out


def wrap_angle(angle, reference=0.0) -> np.ndarray:
    """``angle`` plus a multiple of 2 pi, in (reference - pi, reference + pi], rad, shape of ``angle``.

    ``reference`` (rad, broadcast against ``angle``) is 0 by default: angles
    in (-pi, pi].  An angle already in the range is returned unchanged.
    """
    angle = np.asarray(angle, dtype=float)
    return angle - 2.0 * np.pi * np.ceil((angle - (reference + np.pi)) / (2.0 * np.pi))


# --------------------------------------------------------------------------
# Rotations


def skew(u) -> np.ndarray:
    """The cross-product matrix [u]x, with [u]x w = u x w; u (..., 3) -> (..., 3, 3)."""
    u = np.asarray(u, dtype=float)
    zero = np.zeros(u.shape[:-1])
    x, y, z = u[..., 0], u[..., 1], u[..., 2]
    return np.stack([np.stack([zero, -z, y], axis=-1),
                     np.stack([z, zero, -x], axis=-1),
                     np.stack([-y, x, zero], axis=-1)], axis=-2)


def rotation(axis, angle) -> np.ndarray:
    """Rotation by ``angle`` (rad, shape (...,)) about a unit ``axis`` (3,), shape (..., 3, 3).

    Rodrigues: R = 1 + sin(angle) K + (1 - cos(angle)) K², K = [axis]x.
    """
    k = skew(axis)
    angle = np.asarray(angle, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def rpy_from_matrix(rot) -> np.ndarray:
    """URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation (3, 3), shape (3,), rad."""
    pitch = math.atan2(-rot[2, 0], math.hypot(rot[0, 0], rot[1, 0]))
    if math.hypot(rot[0, 0], rot[1, 0]) < 1e-12:  # gimbal lock: put everything in yaw
        return np.array([0.0, pitch, math.atan2(-rot[0, 1], rot[1, 1])])
    return np.array([math.atan2(rot[2, 1], rot[2, 2]), pitch, math.atan2(rot[1, 0], rot[0, 0])])


def rotation_taking_x_to(vector) -> np.ndarray:
    """A rotation (3, 3) whose first column (the image of x) is ``vector`` (3,) made unit.

    The second column is perpendicular to ``vector`` and to z (to x when
    ``vector`` is within about 26 degrees of +z or -z).
    """
    x = vector / np.linalg.norm(vector)
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def turn_planar(cs, point) -> tuple:
    """R point in the x-z plane for a rotation given as (cos, sin) arrays (...): (x, z) arrays (...).

    R is counter-clockwise seen from -y: (x, z) -> (c x - s z, s x + c z).
    """
    c, s = cs
    return c * point[0] - s * point[1], s * point[0] + c * point[1]


def rotate_planar(angle, point) -> tuple:
    """R(angle) point in the x-z plane, angles (...) rad and a point (x, z): (x, z) arrays (...).

    See :func:`turn_planar`; the angle's cos and sin from :func:`cos_sin`.
    """
    return turn_planar(cos_sin(angle), point)


# --------------------------------------------------------------------------
# Inertia


def parallel_axis(mass: float, offset) -> np.ndarray:
    """The parallel-axis term m (|r|² 1 - r rᵀ), shape (3, 3), kg·m².

    Added to an inertia about the COM it gives the inertia about the point
    at ``offset`` r (3,) m from the COM (or from that point to the COM).
    """
    r = np.asarray(offset, dtype=float)
    return mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))


# --------------------------------------------------------------------------
# Forward kinematics of a chain


def _joint_terms(chain) -> tuple:
    return chain.derived(_build_joint_terms)


def _build_joint_terms(chain) -> tuple:
    """Per joint, (R0, R0 K, R0 K², p0): its origin's rotation and translation and K = [axis]x, so that
    the joint's R0 Rot(axis, q) = R0 + sin q R0 K + (1 - cos q) R0 K² (Rodrigues).  Built once per chain
    (:meth:`~backhoe.model.chain.Chain.derived`)."""
    terms = []
    for joint in chain.joints:
        origin_rotation = np.asarray(joint.origin, dtype=float)[:3, :3]
        k = skew(joint.axis)
        terms.append((origin_rotation, origin_rotation @ k, origin_rotation @ k @ k,
                      np.asarray(joint.origin, dtype=float)[:3, 3].copy()))
    return tuple(terms)


def body_frames(chain, q, bodies: int | None = None) -> list:
    """World (rotation, origin) of the first ``bodies`` bodies of a chain (all by default).

    Parameters
    ----------
    chain : Chain
    q : array, shape (..., nq)
        rad.
    bodies : int, optional
        How many bodies, from the base.

    Returns
    -------
    list of (ndarray (..., 3, 3), ndarray (..., 3))
        Body i's frame is joint i's frame turned by q[..., i]; origins in m.
    """
    q = np.asarray(q, dtype=float)
    sin, one_minus_cos = np.sin(q)[..., None, None], 1.0 - np.cos(q)[..., None, None]
    rot, pos = None, np.zeros(q.shape[:-1] + (3,))
    frames = []
    for i, (origin_rotation, rk, rk2, origin) in enumerate(_joint_terms(chain)[:bodies]):
        turned = origin_rotation + sin[..., i, :, :] * rk + one_minus_cos[..., i, :, :] * rk2
        if rot is None:  # the base: identity
            pos, rot = pos + origin, turned
        else:
            pos, rot = pos + rot @ origin, rot @ turned
        frames.append((rot, pos))
    return frames


def frame_positions(chain, q) -> np.ndarray:
    """World positions of every joint origin and of the tip frame.

    Parameters
    ----------
    chain : Chain
    q : array, shape (..., nq)
        rad.

    Returns
    -------
    ndarray, shape (..., nq + 1, 3)
        m; entries 0..nq-1 are the joint origins in chain order, the last
        one is the tip frame's origin.
    """
    frames = body_frames(chain, q)
    return np.stack([p for _, p in frames] + [_tip_in(chain, frames)], axis=-2)


def tip_position(chain, q) -> np.ndarray:
    """World position of the tip frame (the bucket teeth of a backhoe), shape (..., 3), m, for q (..., nq) rad.

    The last entry of :func:`frame_positions`, with only the bodies up to
    the tip's computed.
    """
    return _tip_in(chain, body_frames(chain, q, bodies=chain.tip_body + 1))


def _tip_in(chain, frames) -> np.ndarray:
    """The tip frame's world origin (..., 3) from the body frames of :func:`body_frames` (up to the tip's body)."""
    rot, pos = frames[chain.tip_body]
    return pos + np.einsum("...ij,j->...i", rot, chain.tip_origin[:3, 3])
