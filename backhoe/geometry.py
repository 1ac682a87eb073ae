"""Geometry shared by every module outside the two self-contained formulations.

One copy each of the cross-product matrix, the Rodrigues rotation, the
parallel-axis term and the forward kinematics of a neutral chain
(:class:`backhoe.model.chain.Chain`).  Lagrange-Euler and Newton-Euler
(:mod:`backhoe.dynamics.lagrange_euler`, :mod:`backhoe.dynamics.newton_euler`)
keep their own: their independence from each other is what their agreement
measures.
"""

from __future__ import annotations

import numpy as np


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


def parallel_axis(mass: float, offset) -> np.ndarray:
    """The parallel-axis term m (|r|² 1 - r rᵀ), shape (3, 3), kg·m².

    Added to an inertia about the COM it gives the inertia about the point
    at ``offset`` r (3,) m from the COM (or from that point to the COM).
    """
    r = np.asarray(offset, dtype=float)
    return mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))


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


def body_frames(chain, q, bodies: int = None) -> list:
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
    rot, pos = frames[chain.tip_body]
    tip = pos + np.einsum("...ij,j->...i", rot, chain.tip_origin[:3, 3])
    return np.stack([p for _, p in frames] + [tip], axis=-2)
