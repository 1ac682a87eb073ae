"""Velocities and accelerations of every body of a serial chain, in the world frame, batched.

The force balance needs each body's d'Alembert inertial wrench (force
``m a_com``, moment about the COM ``I w' + w x I w``), including what a
moving swing adds.  This module computes it from the neutral chain by the
rigid-body velocity and acceleration transfer, written here so that the force
balance shares no code with the Newton-Euler backend it is checked against::

    R_i = R_{i-1} R0_i Rot(axis_i, q_i),   p_i = p_{i-1} + R_{i-1} t0_i
    w_i  = w_{i-1} + z_i v_i                     (z_i = R_i axis_i)
    w'_i = w'_{i-1} + z_i a_i + w_{i-1} x z_i v_i
    a_i  = a_{i-1} + w'_{i-1} x d + w_{i-1} x (w_{i-1} x d),   d = p_i - p_{i-1}
    a_com = a_i + w'_i x c + w_i x (w_i x c),    c = R_i com_i
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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


def _rodrigues(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) about a unit axis by angles (N,)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def body_motion(chain, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> BodyMotion:
    """Kinematics and inertial wrenches of the chain's bodies at states q, v, a of shape (N, nq)."""
    n = q.shape[0]
    rot, pos = np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3))
    omega, alpha, acc = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    out = BodyMotion([], [], [], [], [])
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        offset = rot @ joint.origin[:3, 3]
        acc = acc + np.cross(alpha, offset) + np.cross(omega, np.cross(omega, offset))
        pos = pos + offset
        rot = rot @ joint.origin[:3, :3] @ _rodrigues(joint.axis, q[:, i])
        z = rot @ joint.axis
        alpha = alpha + z * a[:, i:i + 1] + np.cross(omega, z * v[:, i:i + 1])
        omega = omega + z * v[:, i:i + 1]
        c = rot @ body.com
        acc_com = acc + np.cross(alpha, c) + np.cross(omega, np.cross(omega, c))
        inertia = rot @ body.inertia @ np.swapaxes(rot, -1, -2)
        spin = np.einsum("nij,nj->ni", inertia, omega)
        moment = np.einsum("nij,nj->ni", inertia, alpha) + np.cross(omega, spin)
        out.rotation.append(rot)
        out.origin.append(pos)
        out.com.append(pos + c)
        out.force.append(body.mass * acc_com)
        out.moment.append(moment)
    return out
