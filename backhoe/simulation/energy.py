"""Mechanical energy of a chain: kinetic ½ vᵀ M v and potential -Σ m_i gᵀ c_i.

The kinetic energy uses the mass matrix of the simulated method; the
potential energy the COM positions of the chain's bodies, from the chain's
forward kinematics (the tip frame moved to each body's COM in turn), so
that it does not come from any dynamics backend.
"""

from __future__ import annotations

import numpy as np

from backhoe import api
from backhoe.geometry import body_frames


def kinetic_energy(model, q, v, method: str) -> np.ndarray:
    """½ vᵀ M(q) v, shape (...,), J, for q, v of shape (..., nq)."""
    mass = api.mass_matrix(model, q, method=method)
    return 0.5 * np.einsum("...i,...ij,...j->...", v, mass, v)


def potential_energy(chain, q) -> np.ndarray:
    """V(q) = -Σ m_i gᵀ c_i(q), shape (...,), J (zero at the base frame's origin)."""
    q = np.asarray(q, dtype=float)
    total = np.zeros(q.shape[:-1])
    frames = body_frames(chain, q)  # once for all bodies: the costly part over a whole run's samples
    for body, (rot, pos) in zip(chain.bodies, frames):
        if body.mass > 0.0:
            com = pos + np.einsum("...ij,j->...i", rot, np.asarray(body.com, dtype=float))
            total -= body.mass * (com @ chain.gravity)
    return total
