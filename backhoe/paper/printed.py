"""The printed closed form evaluated with numpy, planar, on θ = (θ2, θ3, θ4) of shape (..., 3).

Each function applies the one transcription of the print
(:mod:`backhoe.paper.closed_form`) to numpy arrays; the audit
(:mod:`backhoe.reports.audit_data`), :mod:`backhoe.paper.eq14` and the tests call
them, and :mod:`backhoe.paper.coefficients` reads the coefficients of method
``paper`` off the same expressions.
"""

from __future__ import annotations

import numpy as np

from backhoe.paper import closed_form
from backhoe.paper.parameters import PaperParameters


def trig(theta) -> dict:
    """(cos, sin) of each angle of :data:`closed_form.ANGLES` for θ (..., 3), arrays (...,)."""
    theta = np.asarray(theta, dtype=float)
    t2, t3, t4 = theta[..., 0], theta[..., 1], theta[..., 2]
    angles = {"2": t2, "3": t3, "4": t4, "23": t2 + t3, "34": t3 + t4, "234": t2 + t3 + t4}
    return {k: (np.cos(x), np.sin(x)) for k, x in angles.items()}


def matrix(rows, batch) -> np.ndarray:
    """Nested rows of entries (arrays or numbers) as one array, shape batch + (rows, columns)."""
    return np.stack([np.stack([np.broadcast_to(x, batch) for x in row], axis=-1) for row in rows],
                    axis=-2)


def mass_matrix_3(pp: PaperParameters, theta) -> np.ndarray:
    """M(θ) of section VIII-F as printed, shape (..., 3, 3), kg·m²."""
    theta = np.asarray(theta, dtype=float)
    return matrix(closed_form.mass_matrix_rows(pp, trig(theta)), theta.shape[:-1])


def h_matrix_3(pp: PaperParameters, theta, theta_dot) -> np.ndarray:
    """H(θ, θ̇) of section VIII-F as printed, shape (..., 3, 3), kg·m²/s."""
    theta, theta_dot = np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)
    p, q, r = closed_form.pqr(pp, trig(theta))
    rows = closed_form.h_matrix_rows(p, q, r, theta_dot[..., 0], theta_dot[..., 1], theta_dot[..., 2])
    return matrix(rows, np.broadcast_shapes(theta.shape[:-1], theta_dot.shape[:-1]))


def velocity_term_3(pp: PaperParameters, theta, theta_dot,
                    printed_velocity_vector: bool = False) -> np.ndarray:
    """H(θ, θ̇) θ̇, shape (..., 3), N·m.

    ``printed_velocity_vector=True`` multiplies H by the vector as printed in
    section VIII-F, (θ̇2, θ̇3, θ̇2), instead of (θ̇2, θ̇3, θ̇4).
    """
    theta_dot = np.asarray(theta_dot, dtype=float)
    vector = theta_dot[..., [0, 1, 0]] if printed_velocity_vector else theta_dot
    return np.einsum("...ij,...j->...i", h_matrix_3(pp, theta, theta_dot), vector)


def printed_gravity_3(pp: PaperParameters, theta) -> np.ndarray:
    """G(θ) of section VIII-F as printed, with g = +|g| (Table I), shape (..., 3), N·m.

    This is -dV/dθ (misprint 2 of :mod:`backhoe.paper.closed_form`).
    """
    return np.stack(closed_form.printed_gravity(pp, trig(theta)), axis=-1)


def gravity_3(pp: PaperParameters, theta) -> np.ndarray:
    """The physical gravity torques dV/dθ, shape (..., 3), N·m (the printed G, sign corrected)."""
    return -printed_gravity_3(pp, theta)


def tip_jacobian(pp: PaperParameters, theta) -> np.ndarray:
    """Planar Jacobian of the teeth, rows (forward, up), shape (..., 2, 3), m."""
    theta = np.asarray(theta, dtype=float)
    return matrix(closed_form.tip_jacobian_rows(pp, trig(theta)), theta.shape[:-1])


def boom_plane_force(q, tip_force) -> np.ndarray:
    """(F_forward, F_up) of a world force in the boom plane at swing angle q[..., 0], shape (..., 2), N."""
    psi = np.asarray(q, dtype=float)[..., 0]
    force = np.asarray(tip_force, dtype=float)
    forward = np.cos(psi) * force[..., 0] + np.sin(psi) * force[..., 1]
    return np.stack([forward, force[..., 2]], axis=-1)


def load_torque_3(pp: PaperParameters, theta, force_plane) -> np.ndarray:
    """-Jᵀ F for a force (forward, up) at the teeth, shape (..., 3), N·m."""
    return -np.einsum("...ij,...i->...j", tip_jacobian(pp, theta), force_plane)
