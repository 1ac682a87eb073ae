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

# States per pass: the arrays of a pass (a few MB) stay in cache, and a whole run's samples (10⁶ and more)
# never need gigabytes of fresh memory at once
CHUNK = 16384


def kinetic_energy(model, q, v, method: str) -> np.ndarray:
    """½ vᵀ M(q) v, shape (...,), J, for q, v of shape (..., nq)."""
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    qs, vs = q.reshape(-1, q.shape[-1]), v.reshape(-1, v.shape[-1])
    out = np.empty(qs.shape[0])
    for start in range(0, qs.shape[0], CHUNK):
        part = slice(start, start + CHUNK)
        mass = api.mass_matrix(model, qs[part], method=method)
        out[part] = 0.5 * np.einsum("ni,nij,nj->n", vs[part], mass, vs[part])
    return out.reshape(q.shape[:-1])


def potential_energy(chain, q) -> np.ndarray:
    """V(q) = -Σ m_i gᵀ c_i(q), shape (...,), J (zero at the base frame's origin)."""
    q = np.asarray(q, dtype=float)
    rows = q.reshape(-1, q.shape[-1])
    total = np.zeros(rows.shape[0])
    gravity = np.asarray(chain.gravity, dtype=float)
    for start in range(0, rows.shape[0], CHUNK):
        part = slice(start, start + CHUNK)
        for body, (rot, pos) in zip(chain.bodies, body_frames(chain, rows[part])):
            if body.mass > 0.0:
                total[part] -= body.mass * ((pos + rot @ np.asarray(body.com, dtype=float)) @ gravity)
    return total.reshape(q.shape[:-1])
