"""Eq. (14), the paper's load vector as printed, and the terms of eq. (43) for the audit.

Method ``paper`` takes a tip force as -Jᵀ F (:mod:`backhoe.dynamics.paper`);
the printed eq. (14) is a different formula (misprint 7 of
:mod:`backhoe.paper.closed_form`), kept here so that the audit can measure
it against -Jᵀ F.
"""

from __future__ import annotations

import math

import numpy as np

from backhoe.paper import printed
from backhoe.paper.parameters import paper_parameters
from backhoe.soil import SoilLoad, soil_force_at


def paper_load_vector(theta, lengths, load: SoilLoad) -> np.ndarray:
    """Eq. (14) of the paper, exactly as printed, shape (..., 3), N·m.

    ``theta`` are the paper's joint angles (theta2, theta3, theta4),
    shape (..., 3), rad; ``lengths`` (a2, a3, a4), m::

        F2 = a2 [Ft sin(theta2 - rho) - Fn cos(theta2 - rho)]
        F3 = a3 [Ft sin(theta23 - rho) - Fn cos(theta23 - rho)]
        F4 = a4 [-Ft sin(lambda) + Fn cos(lambda)],  lambda = theta234 - 3 pi - rho
    """
    theta = np.asarray(theta, dtype=float)
    a2, a3, a4 = lengths
    ft, fn, rho = load.tangential, load.normal, load.digging_angle
    t2 = theta[..., 0] - rho
    t23 = theta[..., 0] + theta[..., 1] - rho
    lam = theta.sum(axis=-1) - 3.0 * math.pi - rho
    return np.stack([a2 * (ft * np.sin(t2) - fn * np.cos(t2)),
                     a3 * (ft * np.sin(t23) - fn * np.cos(t23)),
                     a4 * (-ft * np.sin(lam) + fn * np.cos(lam))], axis=-1)


def printed_terms(chain, q, v, a, load: SoilLoad | None = None,
                  printed_velocity_vector: bool = False) -> dict:
    """The terms of eq. (43) for joints 2-4, each shape (..., 3), N·m.

    ``q``, ``v``, ``a`` are 4-DOF states (swing first, the swing only
    turning the boom plane).  Keys: ``M_a``, ``H_v`` (H θ̇; with
    ``printed_velocity_vector`` the printed (θ̇2, θ̇3, θ̇2)), ``G`` (dV/dθ),
    ``G_printed`` (as printed, g = +|g|) and, with a load, ``load_eq14``
    (eq. 14 as printed) and ``load_jtf`` (-Jᵀ F of the same soil force).
    """
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    pp = paper_parameters(chain)
    theta = q[..., 1:]
    out = {"M_a": np.einsum("...ij,...j->...i", printed.mass_matrix_3(pp, theta), a[..., 1:]),
           "H_v": printed.velocity_term_3(pp, theta, v[..., 1:], printed_velocity_vector),
           "G": printed.gravity_3(pp, theta), "G_printed": printed.printed_gravity_3(pp, theta)}
    if load is not None:
        out["load_eq14"] = paper_load_vector(theta, tuple(pp.length), load)
        force = printed.boom_plane_force(q, soil_force_at(chain, q, load))
        out["load_jtf"] = printed.load_torque_3(pp, theta, force)
    return out


def inverse_dynamics_eq14(chain, q, v, a, load: SoilLoad, printed_gravity: bool = False,
                          printed_velocity_vector: bool = False):
    """Eq. (43) with the load vector of eq. (14) as printed, shape (..., 4), swing 0.

    ``printed_gravity`` uses G as printed (g = +|g|, i.e. -dV/dθ) instead of
    dV/dθ; ``printed_velocity_vector`` multiplies H by (θ̇2, θ̇3, θ̇2).
    """
    terms = printed_terms(chain, q, v, a, load, printed_velocity_vector)
    g = terms["G_printed"] if printed_gravity else terms["G"]
    tau = terms["M_a"] + terms["H_v"] + g + terms["load_eq14"]
    return np.concatenate([np.zeros(tau.shape[:-1] + (1,)), tau], axis=-1)
