r"""Recursive Newton-Euler inverse dynamics (Luh-Walker-Paul form, 3-vectors).

What this follows
-----------------
*Koivo et al. (1996)*, "Modeling and Control of Excavator Dynamics during
Digging Operation" (J. Aerospace Eng. 9(1)), modelled the excavator arm with
the Newton-Euler force and moment balance of each link.  What is taken from
them here is what the reference paper reports of their model (its section
III, and the load resolution of section VIII-E): each link has its real centre
of mass, which need not lie on the line between its joints (the earlier
model of Vaha and Skibniewski put it there), and a general inertia tensor;
gravity and the soil force are the external loads; the soil force acts on
the bucket at the teeth, resolved into tangential and normal parts with
``eta = 0.1 rad`` (that resolution is in :mod:`backhoe.soil`); a joint's
torque is the moment the joint transmits, projected on its axis.  Koivo et
al. treated the three digging-mode links (swing excluded) and wrote the
result out as equations of motion for that machine.  Here the recursion is
evaluated numerically instead, for every joint of the chain (the swing
included) on the neutral :class:`~backhoe.chain.Chain`: URDF-style frames
(body frame = joint frame: a fixed origin, then a rotation about an
arbitrary unit axis) rather than Denavit-Hartenberg frames, so that any
serial revolute chain runs through the same code.

*Standard Luh-Walker-Paul* (J. Dyn. Sys. Meas. Control 102, 1980) is the
form of the recursion itself: an outward pass for each link's angular
velocity and acceleration and the linear accelerations of its joint origin
and COM; gravity entered as an acceleration ``-g`` of the base, so that no
link needs a weight term; an inward pass for the force and moment each
joint transmits; every quantity expressed in its own link's coordinates.

Why link coordinates
--------------------
In its own body frame a link's COM ``c_i`` and inertia ``I_i`` are constants
of the chain, so the recursion never pays for ``R I Rᵀ``, and each step needs
only its joint's relative rotation, never the product of the rotations down
to the base.  The two world vectors that enter (gravity, the tip force) are
carried outward by the same relative rotations as the velocities.  (The
composite-rigid-body pass for ``M`` needs one ``R I Rᵀ`` per joint, to fold
a child's composite inertia into its parent.)

Notation (the names used in the code)
-------------------------------------
Joints and bodies ``i = 0 .. nq-1``; body ``i`` moves with joint ``i`` and its
frame ``{i}`` is the joint frame; ``{-1}`` is the base.

* ``z_i``: joint axis in ``{i}`` (unit); ``p_i``: origin of ``{i}`` in ``{i-1}``;
* ``R_i = R0_i Rot(z_i, q_i) = R0_i + sin q_i R0_i K_i + (1 - cos q_i) R0_i K_i²``
  (Rodrigues, ``K_i = [z_i]×``): orientation of ``{i}`` in ``{i-1}``, ``R0_i``
  being that of the joint origin;
* ``m_i``, ``c_i`` (COM in ``{i}``), ``I_i`` (inertia about the COM, ``{i}`` axes).

Outward, from ``w = dw = 0`` and ``dv = -g`` at the base::

    w_i   = R_iᵀ w_{i-1} + z_i qd_i
    dw_i  = R_iᵀ dw_{i-1} + z_i qdd_i + (R_iᵀ w_{i-1}) × z_i qd_i
    dv_i  = R_iᵀ (dv_{i-1} + dw_{i-1} × p_i + w_{i-1} × (w_{i-1} × p_i))
    dvc_i = dv_i + dw_i × c_i + w_i × (w_i × c_i)
    F_i   = R_iᵀ F_{i-1},        F_{-1} = F, the tip force (world)

``dv_i`` and ``dvc_i`` are the accelerations of the origin of ``{i}`` and of
the COM, gravity folded in.  Inward, from ``f_nq = n_nq = 0``::

    f_i   = m_i dvc_i + R_{i+1} f_{i+1}                                   [- F_i]
    n_i   = I_i dw_i + w_i × (I_i w_i) + c_i × (m_i dvc_i)
            + R_{i+1} n_{i+1} + p_{i+1} × (R_{i+1} f_{i+1})              [- r_tip × F_i]
    tau_i = z_i · n_i

``f_i``, ``n_i``: force, and moment about the origin of ``{i}``, that joint
``i`` applies to body ``i``.  The bracketed terms appear for the tip body
only, ``r_tip`` being the tip point in its frame: the soil pushes on the
bucket, so the joints supply that much less.  The result is
``tau = M(q) qdd + h(q, qd) + g(q) - J_tipᵀ F``.

The mass matrix comes from a composite-rigid-body pass (Walker and Orin,
1982) in the same coordinates.  With ``Ic_i``, ``hc_i``, ``mc_i`` the inertia about the origin
of ``{i}``, the first moment of mass and the mass of bodies ``i .. nq-1``
together, in ``{i}`` (initially those of body ``i`` alone)::

    h         = R_i hc_i
    Ic_{i-1} += R_i Ic_i R_iᵀ + mc_i (|p_i|² 1 - p_i p_iᵀ) - (h p_iᵀ + p_i hᵀ) + 2 (p_i · h) 1
    hc_{i-1} += h + mc_i p_i
    mc_{i-1} += mc_i

A unit acceleration of joint ``i`` (at rest, no gravity) needs the force
``f = z_i × hc_i`` and the moment ``n = Ic_i z_i``; carried inward like the
transmitted loads above (``f <- R_{j+1} f``, ``n <- R_{j+1} n + p_{j+1} × f``),
it gives ``M_ji = M_ij = z_j · n`` for ``j = i, i-1, .., 0``.

Batches
-------
States are taken ``CHUNK`` at a time.  Inside a chunk of N states a batch of
3-vectors is an array of shape (3, N) and a batch of 3x3 matrices (3, 3, N):
component first, so that every component is a contiguous row and the
elementwise arithmetic runs at full speed (measured: about twice as fast as
the (N, 3) layout, whose columns are strided).  ``R_i`` is never formed per
state: a :class:`JointRotation` applies its three constant matrices with BLAS
products and combines them with ``sin q`` and ``1 - cos q``; a cross product
with a constant vector is a product with its skew matrix.  The only Python
loops are over joints and chunks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..chain import Chain

TAKES = "chain"

# States per pass.  The work arrays stay small (a (3, N) array is 192 KiB)
# while numpy's per-call overhead is spread over many states: for tau with a
# tip force on the 4-joint backhoe, 1024 ran at 0.8 µs/state, 4096 at 0.54,
# 8192 at 0.51, 16384 at 0.87.
CHUNK = 8192


# --------------------------------------------------------------------------
# 3-vector algebra on batches: vectors (3, N), constant vectors (3, 1),
# matrices (3, 3, N) or constant (3, 3).


def cross(a, b):
    """a × b for batches of vectors (3, N) or constants (3, 1)."""
    if a.shape == (3, 1):  # a constant: one BLAS product with [a]×
        return skew(a[:, 0]) @ b
    if b.shape == (3, 1):
        return skew(b[:, 0]).T @ a
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a[1] * b[2], a[2] * b[1], out=out[0])
    np.subtract(a[2] * b[0], a[0] * b[2], out=out[1])
    np.subtract(a[0] * b[1], a[1] * b[0], out=out[2])
    return out


def dot(a, b):
    """a · b for batches of vectors (3, N) or constants (3, 1) -> (N,)."""
    if a.shape == (3, 1):  # a constant: one BLAS product
        return a[:, 0] @ b
    return (a * b).sum(axis=0)


def matvec(X, x):
    """X x for a batch of matrices X (3, 3, N) and vectors x (3, N) or (3, 1)."""
    return (X * x[None, :, :]).sum(axis=1)


def skew(x):
    """[x]×, the matrix of x × ., shape (3, 3), for x of shape (3,)."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


class JointRotation:
    """``R = A + sin q B + (1 - cos q) C`` for a batch of angles q (N,).

    ``R @ x`` and ``R.T @ x`` apply it to vectors (3, N) or matrices
    (3, 3, N) with BLAS products by the constant matrices, then two
    scalings and two sums.
    """

    def __init__(self, terms, terms_transposed, sin_q, one_minus_cos_q):
        self._terms = terms  # (9, 3): A; B; C stacked
        self._terms_transposed = terms_transposed
        self._s = sin_q
        self._c1 = one_minus_cos_q

    @property
    def T(self) -> "JointRotation":
        return JointRotation(self._terms_transposed, self._terms, self._s, self._c1)

    def __matmul__(self, x):
        terms = self._terms
        if x.ndim == 2:  # vectors: three (3, 3) @ (3, N) products, small temporaries
            out, b_x, c_x = terms[0:3] @ x, terms[3:6] @ x, terms[6:9] @ x
            b_x *= self._s
            c_x *= self._c1
            out += b_x
            out += c_x
            return out
        y = (terms @ x.reshape(3, -1)).reshape((3,) + x.shape)  # matrices: A x; B x; C x at once
        out = y[0]
        out += np.multiply(y[1], self._s, out=y[1])
        out += np.multiply(y[2], self._c1, out=y[2])
        return out


def congruence(R: JointRotation, X):
    """R X Rᵀ for a batch of symmetric matrices X (3, 3, N): R (R X)ᵀ."""
    return R @ np.ascontiguousarray((R @ X).transpose(1, 0, 2))


# --------------------------------------------------------------------------
# The chain's constants


@dataclass(frozen=True)
class _Link:
    """Constants of joint i and body i, named as in the module docstring."""

    rotation_terms: np.ndarray  # (9, 3): R0; R0 K; R0 K²  (R_i = R0 + sin q R0 K + (1 - cos q) R0 K²)
    rotation_terms_T: np.ndarray  # (9, 3): their transposes
    p: np.ndarray    # (3, 1) origin of {i} in {i-1}
    z: np.ndarray    # (3, 1) joint axis in {i}
    m: float         # mass
    c: np.ndarray    # (3, 1) COM in {i}
    I: np.ndarray    # (3, 3) inertia about the COM, {i} axes
    I_O: np.ndarray  # (3, 3) inertia about the origin of {i}: I - m [c]×²

    def rotation(self, q) -> JointRotation:
        """R_i(q) for a batch of angles q (N,)."""
        return JointRotation(self.rotation_terms, self.rotation_terms_T, np.sin(q), 1.0 - np.cos(q))


def _links(chain: Chain) -> list:
    links = []
    for joint, body in zip(chain.joints, chain.bodies):
        origin = np.asarray(joint.origin, dtype=float)
        axis = np.asarray(joint.axis, dtype=float)
        R0, K = origin[:3, :3], skew(axis)
        terms = (R0, R0 @ K, R0 @ K @ K)
        m = float(body.mass)
        c = np.asarray(body.com, dtype=float)
        inertia = np.asarray(body.inertia, dtype=float)
        links.append(_Link(rotation_terms=np.vstack(terms),
                           rotation_terms_T=np.vstack([t.T for t in terms]),
                           p=origin[:3, 3].reshape(3, 1).copy(), z=axis.reshape(3, 1),
                           m=m, c=c.reshape(3, 1), I=inertia,
                           I_O=inertia - m * skew(c) @ skew(c)))
    return links


# --------------------------------------------------------------------------
# The recursions on one chunk (states along the last axis)


def _rnea(links, tip_body, r_tip, q, qd, qdd, g, F):
    """tau (nq, N) for one chunk: q, qd, qdd (nq, N); g (3, 1) gravity; F (3, N) world, or None."""
    nq, N = q.shape
    R = [link.rotation(q[i]) for i, link in enumerate(links)]

    # Outward: velocities and accelerations; gravity as the base's acceleration -g.
    w = np.zeros((3, N))
    dw = np.zeros((3, N))
    dv = np.repeat(-g, N, axis=1)
    F_i = F
    ws, dws, dvcs = [], [], []
    for i, link in enumerate(links):
        z, p, c = link.z, link.p, link.c
        z_qd = z * qd[i]
        w_prev = R[i].T @ w
        dv = R[i].T @ (dv + cross(dw, p) + cross(w, cross(w, p)))
        dw = R[i].T @ dw + z * qdd[i] + cross(w_prev, z_qd)
        w = w_prev + z_qd
        dvc = dv + cross(dw, c) + cross(w, cross(w, c))
        ws.append(w)
        dws.append(dw)
        dvcs.append(dvc)
        if F is not None and i <= tip_body:
            F_i = R[i].T @ F_i

    # Inward: force f and moment n (about the joint origin) each joint transmits.
    tau = np.empty((nq, N))
    f_next = n_next = None  # what joint i+1 transmits, in {i+1}
    for i in reversed(range(nq)):
        link = links[i]
        w, dw, m_dvc = ws[i], dws[i], link.m * dvcs[i]
        f = m_dvc
        n = link.I @ dw + cross(w, link.I @ w) + cross(link.c, m_dvc)
        if i + 1 < nq:
            R_f_next = R[i + 1] @ f_next
            f = f + R_f_next
            n = n + R[i + 1] @ n_next + cross(links[i + 1].p, R_f_next)
        if F is not None and i == tip_body:
            f = f - F_i
            n = n - cross(r_tip, F_i)
        tau[i] = dot(link.z, n)
        f_next, n_next = f, n
    return tau


def _crba(links, q):
    """M (nq, nq, N) for one chunk by composite rigid bodies: q (nq, N)."""
    nq, N = q.shape
    R = [link.rotation(q[i]) for i, link in enumerate(links)]
    eye = np.eye(3)[:, :, None]

    # Composite bodies i..nq-1, in {i}: inertia about its origin, first moment, mass.
    Ic = [np.repeat(link.I_O[:, :, None], N, axis=2) for link in links]
    hc = [np.repeat(link.m * link.c, N, axis=1) for link in links]
    mc = [link.m for link in links]
    for i in reversed(range(1, nq)):
        p = links[i].p
        h = R[i] @ hc[i]
        h_pT = h[:, None, :] * p[None, :, :]
        Ic[i - 1] = (Ic[i - 1] + congruence(R[i], Ic[i])
                     + mc[i] * ((p.T @ p) * eye - (p @ p.T)[:, :, None])
                     - h_pT - h_pT.transpose(1, 0, 2) + 2.0 * dot(p, h) * eye)
        hc[i - 1] = hc[i - 1] + h + mc[i] * p
        mc[i - 1] = mc[i - 1] + mc[i]

    # Column i: the force and moment a unit acceleration of joint i needs, carried inward.
    M = np.empty((nq, nq, N))
    for i in range(nq):
        z = links[i].z
        f = cross(z, hc[i])
        n = matvec(Ic[i], z)
        M[i, i] = dot(z, n)
        for j in reversed(range(i)):
            f = R[j + 1] @ f
            n = R[j + 1] @ n + cross(links[j + 1].p, f)
            M[j, i] = M[i, j] = dot(links[j].z, n)
    return M


# --------------------------------------------------------------------------
# The backend functions: (B..., nq) in, chunks of (nq, N) inside


def inverse_dynamics(chain: Chain, q, v, a, tip_force=None):
    """Joint torques tau = M a + h + g - J_tipᵀ F, shape (B..., nq), N·m.

    Parameters
    ----------
    chain : Chain
    q, v, a : ndarray, shape (B..., nq)
        Joint angles [rad], velocities [rad/s], accelerations [rad/s²].
    tip_force : ndarray, shape (B..., 3), or None
        Force acting on the tip body at the tip frame's origin, world axes, N.
    """
    return _evaluate(chain, q, v, a, chain.gravity, tip_force)


def gravity(chain: Chain, q):
    """Gravity torques g(q) (v = a = 0, no tip force), shape (B..., nq), N·m."""
    zeros = np.zeros(np.shape(q))
    return _evaluate(chain, q, zeros, zeros, chain.gravity, None)


def velocity_term(chain: Chain, q, v):
    """Coriolis and centrifugal torques h(q, v) (a = 0, no gravity), shape (B..., nq), N·m."""
    return _evaluate(chain, q, v, np.zeros(np.shape(q)), np.zeros(3), None)


def mass_matrix(chain: Chain, q):
    """Joint-space inertia M(q) by composite rigid bodies, shape (B..., nq, nq), kg·m²."""
    q = np.asarray(q, dtype=float)
    batch, nq = q.shape[:-1], q.shape[-1]
    links = _links(chain)
    qs = q.reshape(-1, nq)
    out = np.empty((qs.shape[0], nq, nq))
    for part in _chunks(qs.shape[0]):
        out[part] = _crba(links, _columns(qs[part])).transpose(2, 0, 1)
    return out.reshape(batch + (nq, nq))


def _evaluate(chain, q, v, a, g, tip_force):
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    batch, nq = q.shape[:-1], q.shape[-1]
    links = _links(chain)
    r_tip = np.asarray(chain.tip_origin, dtype=float)[:3, 3].reshape(3, 1)
    g = np.asarray(g, dtype=float).reshape(3, 1)
    qs, vs, accs = (x.reshape(-1, nq) for x in (q, v, a))
    forces = None if tip_force is None else np.asarray(tip_force, dtype=float).reshape(-1, 3)
    out = np.empty(qs.shape)
    for part in _chunks(qs.shape[0]):
        F = None if forces is None else _columns(forces[part])
        out[part] = _rnea(links, chain.tip_body, r_tip, _columns(qs[part]), _columns(vs[part]),
                          _columns(accs[part]), g, F).T
    return out.reshape(batch + (nq,))


def _chunks(n_states: int):
    for start in range(0, n_states, CHUNK):
        yield slice(start, min(start + CHUNK, n_states))


def _columns(rows):
    """(N, k) states as rows -> (k, N), contiguous: one state per column."""
    return np.ascontiguousarray(rows.T)
