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

The functions in the table's first rows, and :func:`literal_terms`, evaluate
these sums term by term, as printed.  The backend functions evaluate the same
sums grouped differently (next section); the tests check one against the other.

Where this departs from the paper, and why the result is the same:

* **Frames.**  The paper uses DH frames: frame {i} at the distal end of link
  i, joint i+1 about z_i.  Here every body frame sits at its proximal joint
  (the URDF convention of :class:`~backhoe.model.chain.Chain`), placed in its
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
  matrices (docs/DESIGN.md, "The soil load at the teeth").
* **Swing and any serial chain.**  The sums run over all joints of the
  chain (p from 1 to n), not only the paper's boom, arm and bucket.

Bookkeeping: with Δ_j = 0T_j Q_j (0T_j)⁻¹ (joint j's Q carried to the base
frame), d_pj = 0T_j Q_j jT_p = Δ_j 0T_p, and eq. (16) reads
d²T_p/dq_j dq_k = 0T_j Q_j jT_k Q_k kT_p = Δ_j Δ_k 0T_p for j <= k <= p.

The sums regrouped (what the backend functions evaluate)
--------------------------------------------------------
Write Jb_p = 0T_p J_p 0T_pᵀ, body p's pseudo-inertia in the base frame.
Since d_pj = Δ_j 0T_p, every term of eq. (11) is Tr(Δ_j Jb_p Δ_iᵀ), and only
p >= max(i, j) contribute; the sum over p moves inside the trace::

    M_ij = sum_{p >= max(i,j)} Tr(Δ_j Jb_p Δ_iᵀ) = Tr(Δ_j Ĵb_max(i,j) Δ_iᵀ),
    Ĵb_k = sum_{p >= k} Jb_p       (the composite pseudo-inertia of bodies k..n)

In the same way T̈_p = A_p 0T_p with A_p = sum_{j<=p} Δ_j a_j +
sum_{j,k<=p} v_j v_k Δ_min(j,k) Δ_max(j,k) (eqs. 15, 16), so that
Tr(T̈_p J_p d_piᵀ) = Tr(A_p Jb_p Δ_iᵀ) and::

    M a + h   (row i) = sum_{p >= i} Tr(A_p Jb_p Δ_iᵀ) = Tr(Ŝ_i Δ_iᵀ),   Ŝ_i = sum_{p >= i} A_p Jb_p
    G_i       = -sum_{p >= i} m_p gᵀ Δ_i 0T_p r_p   = -gᵀ Δ_i ŵ_i,      ŵ_i = sum_{p >= i} m_p 0T_p r_p

(ŵ_i is the last column of Ĵb_i: the composite first moment of mass.)  The
velocity part of A_p follows body by body, as :func:`d2_along` does: with
Ω_p = sum_{j<=p} v_j Δ_j, the pairs with max(j, k) = p add
(Ω_{p-1} + Ω_p) v_p Δ_p.  Nothing is approximated: the terms are those of
eqs. (11)-(16), added in another order; the cost is O(n) 4x4 products per
state instead of O(n³) (M) and O(n²) (h).

How it is evaluated
-------------------
* Each body frame is turned once, by a constant rotation, so that its joint
  axis is z (as in the paper's DH frames): then every Q_j is the paper's Q,
  Rot(z, q) touches two columns of a transform, and Δ_j = [[skew(u_j),
  ℓ_j], [0, 0]] with u_j, o_j the z axis and origin of 0T_j (columns 2 and
  3) and ℓ_j = o_j × u_j the moment of the axis line about the base origin
  (Q conjugated by a rotation about the point o_j).  The
  pseudo-inertias J_p are expressed in these frames once per chain.
* A trace with a generator, Tr(P Δᵀ), reads six numbers of P: its 3x3 block
  less the transpose (as a vector ρ) and its last column τ
  (:func:`generator_part`); so of A_p Jb_p = T̈_p J_p 0T_pᵀ only those six are
  formed, body by body, and summed into Ŝ_i.
* A batch of 4x4 matrices is an array (4, r, N): its four columns, each r
  rows of N states (r = 3 when the last row is (0, 0, 0, 1) or 0, which is
  not stored).  Products with a constant matrix (origin transforms, J_p, the
  tip point) are one BLAS product (:func:`times_constant`); A_p 0T_p is a sum
  of outer products of columns (:func:`times_transform`); products with Δ_j
  use its two 3-vectors.
* ``cos q`` and ``sin q`` come from ``tan(q/2)`` (:func:`cos_sin`).

Batch shape B is flattened to N states, processed in chunks of
:data:`CHUNK`.  This module imports numpy only; it reads the chain's joints,
bodies, tip and gravity and nothing else.
"""

from __future__ import annotations

import functools

import numpy as np

TAKES = "chain"
# States per chunk: numpy's per-call overhead (a few hundred calls per chunk)
# spread over many states, against the cache.
CHUNK = 4096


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


def _literal_constants(chain):
    """Q_j (n, 4, 4), J_p (n, 4, 4), m_p r_p (n, 4), g (4,) homogeneous, in the chain's own frames."""
    q_mats = np.array([q_matrix(j.axis) for j in chain.joints])
    pseudo = np.array([pseudo_inertia(b.mass, b.com, b.inertia) for b in chain.bodies])
    mass_com = pseudo[:, :, 3]  # (m c, m) = m_p r_p, eq. (13)
    g = np.append(np.asarray(chain.gravity, dtype=float), 0.0)
    return q_mats, pseudo, mass_com, g


def aligning_rotation(axis):
    """A rotation A with A e_z = axis (unit), shape (3, 3); a signed permutation for a coordinate axis."""
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    x = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


class _AlignedChain:
    """What the regrouped sums need of a chain, with every joint axis turned to z.

    ``origins[p]``: the joint origin of body p in body p-1's frame; ``pseudo[p]``:
    J_p; ``tip``: the tip point in the tip body's frame, homogeneous (4,).
    """

    def __init__(self, chain):
        frames = [np.eye(4)]
        for joint in chain.joints:
            frame = np.eye(4)
            frame[:3, :3] = aligning_rotation(joint.axis)
            frames.append(frame)
        # body p's frame turned by A_p: origin_p <- A_{p-1}ᵀ origin_p A_p, J_p <- A_pᵀ J_p A_p
        self.origins = np.array([frames[p].T @ np.asarray(joint.origin, dtype=float) @ frames[p + 1]
                                 for p, joint in enumerate(chain.joints)])
        self.pseudo = np.array([frames[p + 1].T @ pseudo_inertia(b.mass, b.com, b.inertia) @ frames[p + 1]
                                for p, b in enumerate(chain.bodies)])
        self.masses = self.pseudo[:, 3, 3].copy()
        self.tip_body = chain.tip_body
        self.tip = frames[chain.tip_body + 1].T @ np.asarray(chain.tip_origin, dtype=float)[:, 3]
        self.gravity = np.asarray(chain.gravity, dtype=float)


@functools.lru_cache(maxsize=8)
def _constants(chain) -> _AlignedChain:
    """The chain's constants, built on first use (chains are immutable, hashed by identity)."""
    return _AlignedChain(chain)


# --------------------------------------------------------------------------
# Batched algebra.  A vector is (..., 3, N): components second to last, N states
# last.  A 4x4 matrix is (..., 4, r, N) in column layout: X[..., b, :, :] is its
# column b (r = 3: last row (0, 0, 0, 1) for transforms, 0 for generators and
# accelerations, not stored).  A leading axis, where there is one, is the body.


def cos_sin(q):
    """cos q and sin q, from t = tan(q/2): cos = (1 - t²)/(1 + t²), sin = 2t/(1 + t²).

    numpy evaluates ``tan`` with SIMD code and ``sin``, ``cos`` one element at
    a time (about 1.5 against 5-15 ns per angle here); the result is within
    3e-16 of ``np.cos``, ``np.sin``.
    """
    t = np.tan(0.5 * q)
    u = 2.0 / (1.0 + t * t)
    return u - 1.0, t * u


def cross(a, b, out=None):
    """a × b for vectors (..., 3, N) that broadcast."""
    if out is None:
        out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        np.multiply(a[..., i, :], b[..., j, :], out=out[..., k, :])
        out[..., k, :] -= a[..., j, :] * b[..., i, :]
    return out


def dot(a, b):
    """a · b for vectors (..., 3, N) that broadcast -> (..., N)."""
    out = a[..., 0, :] * b[..., 0, :]
    out += a[..., 1, :] * b[..., 1, :]
    out += a[..., 2, :] * b[..., 2, :]
    return out


def times_constant(X, C, out=None):
    """X C for matrices X (..., 4, 3, N) and constants C (..., 4, 4): column b is sum_c X[c] C[c, b].

    One BLAS product (per body); the top rows only, which is all of it when
    X's last row is 0 or (0, 0, 0, 1) and C's is (0, 0, 0, 1).
    """
    flat = X.reshape(X.shape[:-3] + (4, -1))
    if out is None:
        return np.matmul(np.swapaxes(C, -1, -2), flat).reshape(X.shape)
    np.matmul(np.swapaxes(C, -1, -2), flat, out=out.reshape(flat.shape))
    return out


def times_transform(A, T, out):
    """out = A T for A (4, 3, N) with last row 0 and a transform T (4, 3, N).

    Column b is sum_{c<3} A[c] T_cb, plus A[3] for b = 3 (T's last row is e_4).
    """
    np.multiply(A[0][None], T[:, 0, None], out=out)
    for c in (1, 2):
        out += A[c][None] * T[:, c, None]
    out[3] += A[3]
    return out


def add_generator_product(X, u1, u2, moment2):
    """X += Δ1 Δ2 for Δ_k = [[skew(u_k), ℓ_k], [0, 0]]: [[skew(u1) skew(u2), u1 × ℓ2], [0, 0]].

    X (4, 3, N); u1, u2, ``moment2`` = ℓ2 (3, N).  skew(u1) skew(u2) = u2 u1ᵀ - (u1 · u2) 1:
    its column k is u2 u1_k - (u1 · u2) e_k.
    """
    X[:3] += u1[:, None] * u2[None]
    diagonal = X[:3].reshape(9, -1)[::4]              # X[0, 0], X[1, 1], X[2, 2] (X is C-contiguous)
    diagonal -= (u1 * u2).sum(axis=0)
    X[3] += cross(u1, moment2)


def add_generator(X, u, moment):
    """X += [[skew(u), ℓ], [0, 0]] in place; X (4, 3, N), u, ``moment`` = ℓ (3, N)."""
    X[0, 1] += u[2]
    X[0, 2] -= u[1]
    X[1, 0] -= u[2]
    X[1, 2] += u[0]
    X[2, 0] += u[1]
    X[2, 1] -= u[0]
    X[3] += moment


def generator_times(u, moment, X):
    """Δ X for Δ = [[skew(u), ℓ], [0, 0]] and X (..., 4, 4, N): column b is u × X[b, :3] + ℓ X[b, 3]."""
    return cross(u[..., None, :, :], X[..., :, :3, :]) + moment[..., None, :, :] * X[..., :, 3, None, :]


def generator_part(P, out=None):
    """The six numbers (ρ, τ) of P (..., 4, 3, N) that Tr(P Δᵀ) sees, (..., 2, 3, N).

    For Δ = [[skew(u), ℓ], [0, 0]], Tr(P Δᵀ) = sum_ab P_ab Δ_ab = u · ρ + ℓ · τ
    with ρ = (P_21 - P_12, P_02 - P_20, P_10 - P_01) (P's 3x3 block less its
    transpose, as a vector) and τ = P[:3, 3].
    """
    if out is None:
        out = np.empty(P.shape[:-3] + (2, 3, P.shape[-1]))
    np.subtract(P[..., 1, 2, :], P[..., 2, 1, :], out=out[..., 0, 0, :])
    np.subtract(P[..., 2, 0, :], P[..., 0, 2, :], out=out[..., 0, 1, :])
    np.subtract(P[..., 0, 1, :], P[..., 1, 0, :], out=out[..., 0, 2, :])
    out[..., 1, :, :] = P[..., 3, :, :]
    return out


def trace_with_generator(part, u, moment):
    """Tr(P Δᵀ) = u · ρ + ℓ · τ from ``part`` = (ρ, τ) of P (:func:`generator_part`), ``moment`` = ℓ."""
    return dot(u, part[..., 0, :, :]) + dot(moment, part[..., 1, :, :])


def suffix_sums(X):
    """X[k] <- sum_{p >= k} X[p] for every k, in place along axis 0."""
    for k in reversed(range(X.shape[0] - 1)):
        X[k] += X[k + 1]
    return X


# --------------------------------------------------------------------------
# The regrouped sums on one chunk of N states


class _Kinematics:
    """0T_p and Δ_p = [[skew(u_p), ℓ_p], [0, 0]] of every body for a chunk of states (N, n).

    ``T`` (n, 4, 3, N): 0T_p in column layout; ``u`` (n, 3, N): joint p's axis
    (column z of 0T_p); ``axis_moment`` (n, 3, N): ℓ_p = o_p × u_p, the moment of joint p's
    axis line about the base origin, o_p the origin of 0T_p.
    """

    def __init__(self, consts: _AlignedChain, q):
        n, N = q.shape[1], q.shape[0]
        c, s = cos_sin(np.ascontiguousarray(q.T))
        T = np.empty((n, 4, 3, N))
        previous = np.zeros((4, 3, N))  # 0T_{-1} = 1
        previous[0, 0] = previous[1, 1] = previous[2, 2] = 1.0
        for p in range(n):
            # 0T_p = 0T_{p-1} origin_p Rz(q_p); Rz(q) mixes columns x and y only
            times_constant(previous, consts.origins[p], out=T[p])
            x, y = T[p, 0], T[p, 1]
            s_x = s[p] * x
            x *= c[p]
            x += s[p] * y
            y *= c[p]
            y -= s_x
            previous = T[p]
        self.consts = consts
        self.T = T
        self.u = T[:, 2]
        self.axis_moment = cross(T[:, 3], self.u)

    def pseudo_inertias(self):
        """Jb_p = 0T_p J_p 0T_pᵀ, (n, 4, 4, N): the 3x3 block is sum_c (T J)[:, c] ⊗ T[:, c]."""
        T = self.T
        pseudo_base = np.empty(T.shape[:1] + (4, 4) + T.shape[-1:])
        for p in range(T.shape[0]):
            TJ = times_constant(T[p], self.consts.pseudo[p])
            block = pseudo_base[p, :3, :3]
            np.multiply(TJ[0, :, None], T[p, 0, None], out=block)
            for c in range(1, 4):
                block += TJ[c, :, None] * T[p, c, None]
            pseudo_base[p, 3, :3] = pseudo_base[p, :3, 3] = TJ[3]  # (T J)[:3, 3]: T's last row is e_4
        pseudo_base[:, 3, 3] = self.consts.masses[:, None]
        return pseudo_base

    def first_moments(self):
        """m_p 0T_p r_p (n, 3, N): the last column of Jb_p, without forming Jb_p."""
        n, N = self.T.shape[0], self.T.shape[-1]
        out = np.empty((n, 3, N))
        for p in range(n):
            np.matmul(self.consts.pseudo[p][:, 3], self.T[p].reshape(4, -1), out=out[p].reshape(-1))
        return out


def _sums_seen_by_generators(kin: _Kinematics, v, a):
    """(ρ, τ) of Ŝ_i = sum_{p>=i} T̈_p J_p 0T_pᵀ for every i, (n, 2, 3, N): all Tr(Ŝ_i Δ_iᵀ) needs.

    ``v``, ``a``: (N, n); ``a`` may be None (h alone).  Body by body:
    T̈_p = A_p 0T_p with A_p = sum_{j<=p} Δ_j a_j + sum_{j,k<=p} v_j v_k
    Δ_min(j,k) Δ_max(j,k) (eqs. 15, 16); with Ω_p = sum_{j<=p} v_j Δ_j, body p
    adds a_p Δ_p and the pairs with max(j, k) = p, (Ω_{p-1} + Ω_p) v_p Δ_p.
    Of Y_p = T̈_p J_p 0T_pᵀ = X 0T_pᵀ = sum_c x_c t_cᵀ (X = T̈_p J_p; x_c, t_c
    the columns of X and 0T_p): ρ = sum_c t_c × x_c, τ = x_3.
    """
    T, u, moment, pseudo = kin.T, kin.u, kin.axis_moment, kin.consts.pseudo
    n, N = T.shape[0], T.shape[-1]
    v = np.ascontiguousarray(v.T)
    a = None if a is None else np.ascontiguousarray(a.T)
    parts = np.empty((n, 2, 3, N))
    A = np.zeros((4, 3, N))
    omega_u = np.zeros((3, N))                        # Ω_{p-1}: its skew block, as a vector
    T_dd, X, t_x = np.empty((4, 3, N)), np.empty((4, 3, N)), np.empty((4, 3, N))
    for p in range(n):
        v_u, v_moment = u[p] * v[p], moment[p] * v[p]  # v_p Δ_p
        both = 2.0 * omega_u
        both += v_u                                   # Ω_{p-1} + Ω_p
        add_generator_product(A, both, v_u, v_moment)
        omega_u += v_u                                # Ω_p
        if a is not None:
            add_generator(A, u[p] * a[p], moment[p] * a[p])
        times_transform(A, T[p], out=T_dd)           # T̈_p = A_p 0T_p
        times_constant(T_dd, pseudo[p], out=X)        # T̈_p J_p
        cross(T[p], X, out=t_x)
        rho = parts[p, 0]
        np.add(t_x[0], t_x[1], out=rho)
        rho += t_x[2]
        rho += t_x[3]
        parts[p, 1] = X[3]
    return suffix_sums(parts)


def _gravity_rows(kin: _Kinematics):
    """G_i = -gᵀ Δ_i ŵ_i, ŵ_i = (y_i, μ_i) = sum_{p>=i} m_p 0T_p r_p: (n, N)."""
    first_moment = suffix_sums(kin.first_moments())   # y_i
    mass_beyond = suffix_sums(kin.consts.masses.copy())  # μ_i, the mass of bodies i..
    delta_w = cross(kin.u, first_moment)               # Δ_i ŵ_i = u_i × y_i + ℓ_i μ_i
    delta_w += kin.axis_moment * mass_beyond[:, None, None]
    return -dot(kin.consts.gravity[:, None], delta_w)


def _tip_columns(kin: _Kinematics):
    """J_tip[:, j] = Δ_j 0T_tip r_tip = u_j × p + ℓ_j (j <= tip body, else 0), (n, 3, N)."""
    consts = kin.consts
    point = (consts.tip @ kin.T[consts.tip_body].reshape(4, -1)).reshape(3, -1)  # 0T_tip r_tip
    columns = cross(kin.u, point)
    columns += kin.axis_moment
    columns[consts.tip_body + 1:] = 0.0
    return columns


def _tau_chunk(consts, q, v, a, force):
    """Eq. (10) on one chunk, regrouped: Tr(Ŝ_i Δ_iᵀ) + G_i, less J_tipᵀ F when a force is given."""
    return _tau_of(_Kinematics(consts, q), v, a, force).T


def _tau_of(kin: _Kinematics, v, a, force):
    """tau (n, N) of the chunk whose kinematics is ``kin``; ``a`` None for a = 0."""
    tau = trace_with_generator(_sums_seen_by_generators(kin, v, a), kin.u, kin.axis_moment)
    tau += _gravity_rows(kin)
    if force is not None:
        tau -= dot(_tip_columns(kin), np.ascontiguousarray(force.T))
    return tau


def _mass_matrix_chunk(consts, q):
    """M_ij = Tr(Δ_j Ĵb_k Δ_iᵀ), k = max(i, j), eq. (11) regrouped: (N, n, n)."""
    return _mass_matrix_of(_Kinematics(consts, q)).transpose(2, 0, 1)


def _mass_matrix_of(kin: _Kinematics, out=None):
    """M (n, n, N) of the chunk whose kinematics is ``kin``, into ``out`` where given."""
    composite = suffix_sums(kin.pseudo_inertias())               # Ĵb_k = sum_{p>=k} Jb_p
    n, N = kin.T.shape[0], kin.T.shape[-1]
    M = np.empty((n, n, N)) if out is None else out
    for k in range(n):
        part = generator_part(generator_times(kin.u[k], kin.axis_moment[k], composite[k]))  # of Δ_k Ĵb_k
        M[:k + 1, k] = trace_with_generator(part, kin.u[:k + 1], kin.axis_moment[:k + 1])
        M[k, :k] = M[:k, k]
    return M


def _mass_and_bias_chunk(consts, q, v, force):
    """M and tau(q, v, 0, F) of one chunk from one kinematics: (N, n, n + 1), M in the first n columns."""
    kin = _Kinematics(consts, q)
    n, N = q.shape[1], q.shape[0]
    both = np.empty((n, n + 1, N))
    _mass_matrix_of(kin, out=both[:, :n])
    both[:, n] = _tau_of(kin, v, None, force)
    return both.transpose(2, 0, 1)


def _velocity_chunk(consts, q, v):
    """h_i = Tr(Ŝ_i Δ_iᵀ) with the velocity part of A_p only, eqs. (12), (16) regrouped: (N, n)."""
    kin = _Kinematics(consts, q)
    return trace_with_generator(_sums_seen_by_generators(kin, v, None), kin.u, kin.axis_moment).T


def _gravity_chunk(consts, q):
    """G_i = -gᵀ Δ_i ŵ_i, eq. (13) regrouped (sign of eq. 8): (N, n)."""
    return _gravity_rows(_Kinematics(consts, q)).T


def _tip_jacobian_chunk(consts, q):
    """J_tip, (N, 3, n)."""
    return _tip_columns(_Kinematics(consts, q)).transpose(2, 1, 0)


# --------------------------------------------------------------------------
# The sums term by term, as printed (the check of the regrouping; O(n³) per state)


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
    return d * np.tril(np.ones((n, n), dtype=bool))[None, :, :, None, None]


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


def tip_point(chain, t: np.ndarray) -> np.ndarray:
    """Tip frame origin in the base frame, homogeneous, shape (N, 4)."""
    return (t[:, chain.tip_body] @ chain.tip_origin)[:, :, 3]


def literal_terms(chain, q, v):
    """M (N, n, n), h (N, n), G (N, n) and J_tip (N, 3, n), each sum of eqs. (11)-(16) term by term.

    q, v: shape (N, n).  M_ij = sum_p Tr(d_pj J_p d_piᵀ); h_i = sum_p
    Tr(d2v_p J_p d_piᵀ); G_i = -sum_p m_p gᵀ d_pi r_p; J_tip[:, j] = d_tip,j r_tip.
    """
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    q_mats, pseudo, mass_com, g = _literal_constants(chain)
    t = transforms(chain, q)
    delta = base_q_matrices(t, q_mats)
    d = d_matrices(delta, t)
    d_j = d @ pseudo[None, :, None]                                    # d_pj J_p
    M = np.einsum("npjab,npiab->nij", d_j, d)                          # Tr(A Bᵀ) = sum_ab A_ab B_ab
    h = np.einsum("npab,npiab->ni", d2_along(delta, t, v) @ pseudo[None], d)
    G = -np.einsum("a,npiab,pb->ni", g, d, mass_com)
    n = q.shape[1]
    J = np.einsum("njab,nb->naj", delta[..., :3, :], tip_point(chain, t)) * (np.arange(n) <= chain.tip_body)
    return M, h, G, J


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
    consts = _constants(chain)
    return _chunked(lambda *x: _tau_chunk(consts, *x), [q, v, a, tip_force], (chain.nq,))


def mass_matrix_and_bias(chain, q, v, tip_force=None):
    """M(q) and tau(q, v, 0, F) = h + G - J_tipᵀ F, from one pass of the kinematics per chunk.

    What forward dynamics needs (``M a = tau - tau(q, v, 0, F)``): the same
    numbers as :func:`mass_matrix` and :func:`inverse_dynamics` at a = 0.

    Returns
    -------
    M : ndarray, shape (B..., nq, nq)
        kg·m².
    bias : ndarray, shape (B..., nq)
        N·m.
    """
    consts = _constants(chain)
    n = chain.nq
    both = _chunked(lambda *x: _mass_and_bias_chunk(consts, *x), [q, v, tip_force], (n, n + 1))
    return both[..., :n], both[..., n]


def mass_matrix(chain, q):
    """M(q), eq. (11), shape (B..., nq, nq), kg·m²."""
    consts = _constants(chain)
    return _chunked(lambda qs: _mass_matrix_chunk(consts, qs), [q], (chain.nq, chain.nq))


def gravity(chain, q):
    """G(q) = dP_E/dq, eq. (13) with the sign of eq. (8), shape (B..., nq), N·m."""
    consts = _constants(chain)
    return _chunked(lambda qs: _gravity_chunk(consts, qs), [q], (chain.nq,))


def velocity_term(chain, q, v):
    """h(q, v) = C(q, v) v = sum_jk h_ijk v_j v_k, eqs. (12), (16), shape (B..., nq), N·m."""
    consts = _constants(chain)
    return _chunked(lambda qs, vs: _velocity_chunk(consts, qs, vs), [q, v], (chain.nq,))


def tip_jacobian(chain, q):
    """Linear Jacobian of the tip frame origin in world axes, shape (B..., 3, nq), m/rad."""
    consts = _constants(chain)
    return _chunked(lambda qs: _tip_jacobian_chunk(consts, qs), [q], (3, chain.nq))
