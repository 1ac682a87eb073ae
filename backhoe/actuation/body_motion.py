"""Velocities and accelerations of every body of a serial chain, in the world frame, batched.

The force balance needs each body's d'Alembert inertial wrench (force
``m a_com``, moment about the COM ``I w' + w x I w``), including what a
moving swing adds.  This module computes it from the neutral chain by the
rigid-body velocity and acceleration transfer, written here so that the force
balance shares no code with the Newton-Euler backend it is checked against
(its cross-product matrix is :func:`backhoe.geometry.skew`, which Newton-Euler
does not use: it keeps its own)::

    R_i = R_{i-1} R0_i Rot(axis_i, q_i),   p_i = p_{i-1} + R_{i-1} t0_i
    w_i  = w_{i-1} + z_i v_i                     (z_i = R_i axis_i)
    w'_i = w'_{i-1} + z_i a_i + w_{i-1} x z_i v_i
    a_i  = a_{i-1} + w'_{i-1} x d + w_{i-1} x (w_{i-1} x d),   d = p_i - p_{i-1}
    a_com = a_i + w'_i x c + w_i x (w_i x c),    c = R_i com_i
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from backhoe.geometry import skew


@dataclass
class BodyMotion:
    """Per body i (lists indexed like ``chain.bodies``), arrays of shape (N, 3) or (N, 3, 3).

    ``rotation`` world <- body, ``origin`` the body frame's origin, ``com``
    the COM, ``force`` the inertial force ``m a_com`` (N) and ``moment`` the
    inertial moment about the COM ``I w' + w x I w`` (N·m), world frame.
    """

    rotation: list
    origin: list
    com: list
    force: list
    moment: list


def _cross(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Row-wise x x y of (N, 3) arrays (numpy.cross, without its per-call overhead)."""
    return np.stack([x[:, 1] * y[:, 2] - x[:, 2] * y[:, 1],
                     x[:, 2] * y[:, 0] - x[:, 0] * y[:, 2],
                     x[:, 0] * y[:, 1] - x[:, 1] * y[:, 0]], axis=-1)


def _times(rot: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """rot @ matrix for rotations (N, 3, 3) and one (3, 3) matrix, as one matrix product."""
    return (rot.reshape(-1, 3) @ matrix).reshape(rot.shape)


def apply_rotation(rot: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """rot_n @ vector_n, (N, 3, 3) and (N, 3) -> (N, 3) (three column products: cheaper than einsum)."""
    return rot[:, :, 0] * vectors[:, 0:1] + rot[:, :, 1] * vectors[:, 1:2] + rot[:, :, 2] * vectors[:, 2:3]


def body_motion(chain, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> BodyMotion:
    """Kinematics and inertial wrenches of the chain's bodies at states q, v, a of shape (N, nq).

    The joint rotation is Rodrigues' ``1 + sin(q) k + (1 - cos(q)) k²``
    (k the skew matrix of the axis), so ``R_{i-1} R0_i Rot`` is three
    products with constant matrices plus a weighted sum.
    """
    n = q.shape[0]
    rot, pos = np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3))
    omega, alpha, acc = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    out = BodyMotion([], [], [], [], [])
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        offset = rot.reshape(-1, 3) @ joint.origin[:3, 3]
        offset = offset.reshape(n, 3)
        acc = acc + _cross(alpha, offset) + _cross(omega, _cross(omega, offset))
        pos = pos + offset
        k = skew(joint.axis)
        fixed = _times(rot, joint.origin[:3, :3])
        s, c = np.sin(q[:, i])[:, None, None], np.cos(q[:, i])[:, None, None]
        rot = fixed + s * _times(fixed, k) + (1.0 - c) * _times(fixed, k @ k)
        z = (fixed.reshape(-1, 3) @ joint.axis).reshape(n, 3)  # the axis is fixed by its own rotation
        alpha = alpha + z * a[:, i:i + 1] + _cross(omega, z * v[:, i:i + 1])
        omega = omega + z * v[:, i:i + 1]
        com = (rot.reshape(-1, 3) @ body.com).reshape(n, 3)
        acc_com = acc + _cross(alpha, com) + _cross(omega, _cross(omega, com))
        rot_t = np.swapaxes(rot, -1, -2)
        spin = apply_rotation(rot, apply_rotation(rot_t, omega) @ body.inertia.T)      # I_world w
        moment = apply_rotation(rot, apply_rotation(rot_t, alpha) @ body.inertia.T) + _cross(omega, spin)
        out.rotation.append(rot)
        out.origin.append(pos)
        out.com.append(pos + com)
        out.force.append(body.mass * acc_com)
        out.moment.append(moment)
    return out
