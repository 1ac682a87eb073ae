"""Lagrange-Euler backend: the 4x4 "trace" formulation of Patel & Prajapati (2014).

Every quantity is built from homogeneous transforms, their first derivatives
``d_pj = dT_p/dq_j`` and their second derivatives, contracted with the 4x4
pseudo-inertia of each body, exactly as in section VI of the paper:

========================  =========================================  ==========
function                  formula                                    paper eq.
========================  =========================================  ==========
:func:`pseudo_inertia`    J_p = [[½tr(I_o)1 - I_o, m c], [m cᵀ, m]]  (6), (7)
:func:`transforms`        0T_p = prod_i origin_i Rot(axis_i, q_i)    (5)
:func:`q_matrix`          Q_j = [[skew(axis_j), 0], [0, 0]]          (5)
:func:`d_matrices`        d_pj = 0T_j Q_j jT_p (j <= p), else 0      (15)
:func:`d2_along`          sum_jk (d²T_p/dq_j dq_k) v_j v_k           (16)
:func:`mass_matrix`       M_ij = sum_p Tr(d_pj J_p d_piᵀ)            (11)
:func:`velocity_term`     h_i = sum_p Tr(d2v_p J_p d_piᵀ)            (12), (16)
:func:`gravity`           G_i = -sum_p m_p gᵀ d_pi r_p               (8), (13)
:func:`tip_jacobian`      J_tip[:, j] = d_tip,j r_tip                (15)
:func:`inverse_dynamics`  tau = M a + h + G - J_tipᵀ F               (10)
========================  =========================================  ==========

Where this departs from the paper, and why the result is the same:

* **Frames.**  The paper uses DH frames: frame {i} at the distal end of link
  i, joint i+1 about z_i.  Here every body frame sits at its proximal joint
  (the URDF convention of :class:`~backhoe.chain.Chain`), placed in its
  parent by a fixed ``origin`` (any translation and rotation) and turned by
  ``q`` about ``axis``.  The trace formulas never depend on how frames are
  chosen: T_p J_p T_pᵀ, d_pj and the potential energy m_p T_p r_p are the
  same physical objects (the body's second moment of mass, its velocity
  field, its COM height) written in the base frame.  Only the bookkeeping of
  eq. (15) changes: the paper writes dT_p/dq_j = 0T_{j-1} Q_j j-1T_p because
  its joint j turns about z of frame {j-1}; here joint j turns about
  ``axis_j`` of frame {j} itself, so dT_p/dq_j = 0T_j Q_j jT_p (Q_j commutes
  with the joint's own rotation, which is exp(q_j Q_j)).
* **General axes.**  The paper's Q is the generator of a rotation about z,
  [[0,-1,0,0],[1,0,0,0],[0,0,0,0],[0,0,0,0]].  Any unit axis u has the
  generator Q = [[skew(u), 0], [0, 0]]; for u = z it is the paper's matrix.
* **Gravity sign.**  Eq. (8) gives P_E = -sum_p m_p gᵀ 0T_p r_p, so
  G_i = dP_E/dq_i = -sum_p m_p gᵀ d_pi r_p.  Eq. (13) as printed drops this
  minus sign: with g = (0, 0, -9.81, 0) it gives every gravity torque with
  the wrong sign, as if gravity pointed up.  We use the sign that follows
  from eq. (8) (and from tau = d/dt dL/dv - dL/dq with L = K_E - P_E).
* **Velocity term via second derivatives.**  Rather than differentiating M
  (the Christoffel form of eq. 12), we use what the Lagrangian of eq. (9)
  gives before M is factored out: tau_i = sum_p Tr(T̈_p J_p d_piᵀ) + G_i,
  with T̈_p = sum_j d_pj a_j + sum_jk (d²T_p/dq_j dq_k) v_j v_k.  The second
  part, with the second derivatives of eq. (16), is h_i = sum_jk h_ijk v_j v_k
  (the d/dt of dK/dv_i and dK/dq_i share the term Tr(ḋ_pi J_p Ṫ_pᵀ), which
  cancels).  It is the same number as sum_jk h_ijk v_j v_k with h_ijk of
  eq. (12), without a derivative of M.  (Eq. 12 as printed has
  dM_ik/dθ_i for the middle term; the Christoffel symbol has dM_ik/dθ_j.)
* **Load.**  The paper's eq. (14) is a planar formula for one backhoe; here
  the tip force enters as -J_tipᵀ F, with J_tip built from the same d
  matrices (DESIGN.md, "Soil load").
* **Swing and any serial chain.**  The sums run over all joints of the
  chain (p from 1 to n), not only the paper's boom, arm and bucket.

Bookkeeping: with Δ_j = 0T_j Q_j (0T_j)⁻¹ (joint j's Q carried to the base
frame), d_pj = 0T_j Q_j jT_p = Δ_j 0T_p, and eq. (16) reads
d²T_p/dq_j dq_k = 0T_j Q_j jT_k Q_k kT_p = Δ_j Δ_k 0T_p for j <= k <= p.
This is how the products are computed: one Δ per joint, one T per body.

Everything is vectorised over states: batch shape B is flattened to N
states, processed in chunks of :data:`CHUNK` as (N, ..., 4, 4) stacks.
This module imports numpy only; it reads the chain's joints, bodies, tip and
gravity and nothing else.
"""

from __future__ import annotations

import numpy as np

TAKES = "chain"
CHUNK = 4096  # states per chunk: bounds memory at about n² · CHUNK · 128 bytes


# --------------------------------------------------------------------------
# Constant per chain: Q matrices and pseudo-inertias


def skew(u: np.ndarray) -> np.ndarray:
    """Cross-product matrix of u, shape (3, 3): skew(u) @ x = u × x."""
    x, y, z = u
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def q_matrix(axis: np.ndarray) -> np.ndarray:
    """The paper's Q for a rotation about ``axis``: [[skew(axis), 0], [0, 0]], shape (4, 4)."""
    out = np.zeros((4, 4))
    out[:3, :3] = skew(axis)
    return out


def pseudo_inertia(mass: float, com: np.ndarray, inertia_com: np.ndarray) -> np.ndarray:
    """Pseudo-inertia J about the body frame origin, eq. (7), shape (4, 4).

    J = ∫ r̃ r̃ᵀ dm with r̃ = (r, 1): [[½tr(I_o)1 - I_o, m c], [m cᵀ, m]],
    where I_o = I_c + m(|c|² 1 - c cᵀ) is the inertia about the frame origin.
    """
    c = np.asarray(com, dtype=float)
    inertia_origin = inertia_com + mass * (c @ c * np.eye(3) - np.outer(c, c))
    out = np.empty((4, 4))
    out[:3, :3] = 0.5 * np.trace(inertia_origin) * np.eye(3) - inertia_origin
    out[:3, 3] = out[3, :3] = mass * c
    out[3, 3] = mass
    return out


def _constants(chain):
    """Q_j (n, 4, 4), J_p (n, 4, 4), m_p r_p (n, 4), g (4,) homogeneous."""
    q_mats = np.array([q_matrix(j.axis) for j in chain.joints])
    pseudo = np.array([pseudo_inertia(b.mass, b.com, b.inertia) for b in chain.bodies])
    mass_com = pseudo[:, :, 3]  # (m c, m) = m_p r_p, eq. (13)
    g = np.append(np.asarray(chain.gravity, dtype=float), 0.0)
    return q_mats, pseudo, mass_com, g


# --------------------------------------------------------------------------
# Kinematics of one chunk of N states


def joint_rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rot(axis, q) = exp(q Q) as 4x4 transforms (Rodrigues), shape (N, 4, 4)."""
    k = skew(axis)
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    out = np.zeros((angles.shape[0], 4, 4))
    out[:, :3, :3] = np.eye(3) + s * k + (1.0 - c) * (k @ k)
    out[:, 3, 3] = 1.0
    return out


def transforms(chain, q: np.ndarray) -> np.ndarray:
    """0T_p for every body p: 0T_p = 0T_{p-1} origin_p Rot(axis_p, q_p), shape (N, n, 4, 4)."""
    out = np.empty(q.shape + (4, 4))
    previous = np.eye(4)
    for p, joint in enumerate(chain.joints):
        previous = previous @ joint.origin @ joint_rotations(joint.axis, q[:, p])
        out[:, p] = previous
    return out


def inverse_transform(t: np.ndarray) -> np.ndarray:
    """Inverse of homogeneous transforms [[R, x], [0, 1]]: [[Rᵀ, -Rᵀ x], [0, 1]]."""
    out = np.zeros_like(t)
    rot_t = np.swapaxes(t[..., :3, :3], -1, -2)
    out[..., :3, :3] = rot_t
    out[..., :3, 3] = -np.einsum("...ab,...b->...a", rot_t, t[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def base_q_matrices(t: np.ndarray, q_mats: np.ndarray) -> np.ndarray:
    """Δ_j = 0T_j Q_j (0T_j)⁻¹, the Q of joint j in the base frame, shape (N, n, 4, 4)."""
    return t @ q_mats @ inverse_transform(t)


def d_matrices(delta: np.ndarray, t: np.ndarray) -> np.ndarray:
    """d_pj = dT_p/dq_j = 0T_j Q_j jT_p = Δ_j 0T_p for j <= p, else 0; eq. (15).

    Returns ``d[:, p, j]``, shape (N, n, n, 4, 4).
    """
    n = t.shape[1]
    d = delta[:, None, :] @ t[:, :, None]  # [:, p, j] = Δ_j 0T_p
    return d * _lower(n)[None, :, :, None, None]


def d2_along(delta: np.ndarray, t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """sum_jk (d²T_p/dq_j dq_k) v_j v_k for every body p, eq. (16), shape (N, n, 4, 4).

    d²T_p/dq_j dq_k = 0T_j Q_j jT_k Q_k kT_p = Δ_j Δ_k 0T_p for j <= k <= p
    (the earlier joint's Δ on the left; symmetric in j, k), and 0 when j > p
    or k > p.  Body p adds to body p-1's sum the pairs with max(j, k) = p:
    2 sum_{j<p} v_j v_p Δ_j Δ_p + v_p² Δ_p Δ_p.
    """
    out = np.empty_like(t)
    pairs = np.zeros_like(t[:, 0])    # sum_{j, k <= p} v_j v_k Δ_min(j,k) Δ_max(j,k)
    earlier = np.zeros_like(t[:, 0])  # sum_{j < p} v_j Δ_j
    for p in range(t.shape[1]):
        v_delta = v[:, p, None, None] * delta[:, p]
        pairs = pairs + (2.0 * earlier + v_delta) @ v_delta
        earlier = earlier + v_delta
        out[:, p] = pairs @ t[:, p]
    return out


def _lower(n: int) -> np.ndarray:
    """Boolean (n, n) mask of [p, j] with j <= p."""
    return np.tril(np.ones((n, n), dtype=bool))


def tip_point(chain, t: np.ndarray) -> np.ndarray:
    """Tip frame origin in the base frame, homogeneous, shape (N, 4)."""
    return (t[:, chain.tip_body] @ chain.tip_origin)[:, :, 3]


# --------------------------------------------------------------------------
# The equations of one chunk


def _mass_matrix(d, pseudo):
    """M_ij = sum_p Tr(d_pj J_p d_piᵀ), eq. (11); d_pj = 0 for j > p gives p >= max(i, j)."""
    d_j = d @ pseudo[None, :, None]  # d_pj J_p
    return np.einsum("npjab,npiab->nij", d_j, d)  # Tr(A Bᵀ) = sum_ab A_ab B_ab


def _velocity_term(d, d2v, pseudo):
    """h_i = sum_p Tr((sum_jk d²T_p/dq_j dq_k v_j v_k) J_p d_piᵀ), eqs. (12), (16)."""
    return np.einsum("npab,npiab->ni", d2v @ pseudo[None], d)  # Tr(A Bᵀ) = sum_ab A_ab B_ab


def _gravity(d, mass_com, g):
    """G_i = -sum_p m_p gᵀ d_pi r_p, eq. (13) with the sign of eq. (8)."""
    return -np.einsum("a,npiab,pb->ni", g, d, mass_com)


def _tip_jacobian(chain, delta, t):
    """Column j = d_tip,j r_tip = Δ_j 0T_tip (0,0,0,1)ᵀ for j <= tip body, else 0; (N, 3, n)."""
    n = t.shape[1]
    columns = np.einsum("njab,nb->naj", delta[..., :3, :], tip_point(chain, t))
    return columns * (np.arange(n) <= chain.tip_body)


def _kinematics(chain, q, q_mats):
    """0T_p (N, n, 4, 4) and Δ_j (N, n, 4, 4) of a chunk of states."""
    t = transforms(chain, q)
    delta = base_q_matrices(t, q_mats)
    return t, delta


def _tau_chunk(chain, constants, q, v, a, force):
    """Eq. (10) on one chunk: M a + h + G, less J_tipᵀ F when a force is given."""
    q_mats, pseudo, mass_com, g = constants
    t, delta = _kinematics(chain, q, q_mats)
    d = d_matrices(delta, t)
    tau = (np.einsum("nij,nj->ni", _mass_matrix(d, pseudo), a)
           + _velocity_term(d, d2_along(delta, t, v), pseudo)
           + _gravity(d, mass_com, g))
    if force is not None:
        tau -= np.einsum("naj,na->nj", _tip_jacobian(chain, delta, t), force)
    return tau


# --------------------------------------------------------------------------
# Batch handling and the backend functions


def _chunked(function, arrays, out_tail):
    """Apply ``function`` to (N, ...) chunks of arrays with batch shape B; (B..., *out_tail)."""
    batch = arrays[0].shape[:-1]
    flat = [None if x is None else x.reshape((-1,) + x.shape[len(batch):]) for x in arrays]
    count = flat[0].shape[0]
    out = np.empty((count,) + out_tail)
    for start in range(0, count, CHUNK):
        part = slice(start, start + CHUNK)
        out[part] = function(*(None if x is None else x[part] for x in flat))
    return out.reshape(batch + out_tail)


def inverse_dynamics(chain, q, v, a, tip_force=None):
    """tau = M(q) a + h(q, v) + G(q) - J_tip(q)ᵀ F, eq. (10), shape (B..., nq), N·m.

    ``tip_force`` F, shape (B..., 3) in world axes, N, acts on the tip body at
    the tip frame origin; None for no load.
    """
    constants = _constants(chain)
    return _chunked(lambda *x: _tau_chunk(chain, constants, *x),
                    [q, v, a, tip_force], (chain.nq,))


def mass_matrix(chain, q):
    """M(q), eq. (11), shape (B..., nq, nq), kg·m²."""
    q_mats, pseudo, _, _ = _constants(chain)

    def chunk(qs):
        t, delta = _kinematics(chain, qs, q_mats)
        return _mass_matrix(d_matrices(delta, t), pseudo)
    return _chunked(chunk, [q], (chain.nq, chain.nq))


def gravity(chain, q):
    """G(q) = dP_E/dq, eq. (13) with the sign of eq. (8), shape (B..., nq), N·m."""
    q_mats, _, mass_com, g = _constants(chain)

    def chunk(qs):
        t, delta = _kinematics(chain, qs, q_mats)
        return _gravity(d_matrices(delta, t), mass_com, g)
    return _chunked(chunk, [q], (chain.nq,))


def velocity_term(chain, q, v):
    """h(q, v) = C(q, v) v = sum_jk h_ijk v_j v_k, eqs. (12), (16), shape (B..., nq), N·m."""
    q_mats, pseudo, _, _ = _constants(chain)

    def chunk(qs, vs):
        t, delta = _kinematics(chain, qs, q_mats)
        return _velocity_term(d_matrices(delta, t), d2_along(delta, t, vs), pseudo)
    return _chunked(chunk, [q, v], (chain.nq,))


def tip_jacobian(chain, q):
    """Linear Jacobian of the tip frame origin in world axes, shape (B..., 3, nq), m/rad."""
    q_mats = _constants(chain)[0]

    def chunk(qs):
        t, delta = _kinematics(chain, qs, q_mats)
        return _tip_jacobian(chain, delta, t)
    return _chunked(chunk, [q], (3, chain.nq))
