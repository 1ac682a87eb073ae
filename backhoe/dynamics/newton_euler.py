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
included) on the neutral :class:`~backhoe.model.chain.Chain`: URDF-style frames
(a fixed origin, then a rotation about an arbitrary unit axis) rather than
Denavit-Hartenberg frames, so that any serial revolute chain runs through
the same code.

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
carried outward by the same relative rotations as the velocities.

Notation (the names used in the code)
-------------------------------------
Joints and bodies ``i = 0 .. nq-1``; body ``i`` moves with joint ``i`` and its
frame ``{i}`` sits at the joint; ``{-1}`` is the base.

* ``z_i``: joint axis in ``{i}`` (unit); ``p_i``: origin of ``{i}`` in ``{i-1}``;
* ``R_i = R0_i Rot(z_i, q_i)``: orientation of ``{i}`` in ``{i-1}``, ``R0_i``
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

How it is evaluated (nothing above changes)
-------------------------------------------
*Frames with the joint axis as z.*  Any frame rigidly attached to body ``i``
serves as its link frame; the one used is turned by a constant rotation
``A_i`` (``A_i e_z = z_i``, a signed permutation when ``z_i`` is a coordinate
axis) so that every ``z_i = e_z``: the Luh-Walker-Paul convention.  Then
``Rot(z_i, q) = Rz(q)`` turns only the x, y components of a vector (four
multiplications, no matrix), ``z_i · n_i`` is the z component, and
``z_i × x`` is ``(-x_y, x_x, 0)``.  The constants ``R0_i <- A_{i-1}ᵀ R0_i A_i``,
``p_i``, ``c_i``, ``I_i`` and ``r_tip`` are re-expressed once per chain;
``R0_i = 1`` (up to 1e-15) is detected and skipped.

*Constant linear maps.*  Everything in a step that does not involve ``q`` is
linear, with coefficients fixed by the chain, in the quantities it reads —
counting the velocity products ``W = (wx², wy², wz², wx wy, wy wz, wz wx)``,
of which ``w × (w × c)`` and ``w × (I w)`` are linear combinations.  Each such
part is one precomputed matrix, applied to all states at once with one BLAS
product: ``R0_iᵀ (dv + dw × p_i + w × (w × p_i))`` on ``(dw, dv, W)`` of body
``i-1``; the body's ``(m_i dvc_i, I_i dw_i + w_i × (I_i w_i) + c_i × m_i dvc_i)``
(moment about the origin) on ``(dw_i, dv_i, W_i)``; the child's load
``(R0 f, R0 n + p × R0 f)`` after its ``Rz(q_{i+1})``; the tip force's
``(-F_i, -r_tip × F_i)``.  The same holds for the composite-rigid-body pass,
with the symmetric inertia kept as ``((Ixx + Iyy)/2, (Ixx - Iyy)/2, Ixy, Ixz, Iyz,
Izz)``: under ``Rz(q) . Rz(q)ᵀ`` the pair ``((Ixx - Iyy)/2, Ixy)`` turns by
``2q``, ``(Ixz, Iyz)`` and ``(hx, hy)`` by ``q``, the rest stays.

*Batches.*  States are taken ``CHUNK`` at a time; inside a chunk of N states
a batch of scalars is a contiguous row (N,), so that a batch of 3-vectors is
three rows and every elementwise operation runs over a contiguous row.  Each
body's rows are stacked in one (24, N) array ``K`` (the ``K_*`` slices): the
outward pass writes them, the BLAS products read contiguous blocks of them.
``cos q`` and ``sin q`` come from ``tan(q/2)`` (:func:`cos_sin`).  The only
Python loops are over joints and chunks; the chain's constants are built
once per chain.
"""

from __future__ import annotations

import functools

from dataclasses import dataclass

import numpy as np

from backhoe.model.chain import Chain

TAKES = "chain"

# States per pass: large enough to spread numpy's per-call overhead (~0.3 µs)
# over many states, small enough for the bodies' rows (24 rows of 32 KiB
# each) to stay in cache.  For tau with a tip force on the 4-joint backhoe,
# 100,000 states: 1024 ran at 0.25 µs/state, 2048 at 0.23, 4096 at 0.18,
# 8192 at 0.18, 16384 at 0.57.
CHUNK = 4096

# Rows of a body's stack K (one row per scalar, N states along the row).
K_F = slice(0, 3)        # F_i, the tip force in {i} (carried up to the tip body)
K_W = slice(3, 6)        # w_i
K_DW = slice(6, 9)       # dw_i
K_DV = slice(9, 12)      # dv_i (gravity folded in)
K_WW = slice(12, 18)     # W_i = (wx², wy², wz², wx wy, wy wz, wz wx)
K_CHILD = slice(18, 24)  # Rz(q_{i+1}) (f_{i+1}, n_{i+1}), the child's load before R0 and p
K_ROWS = 24


# --------------------------------------------------------------------------
# Small helpers


def skew(x):
    """[x]×, the matrix of x × ., shape (3, 3), for x of shape (3,)."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def cos_sin(q):
    """cos q and sin q, from t = tan(q/2): cos = (1 - t²)/(1 + t²), sin = 2t/(1 + t²).

    numpy evaluates ``tan`` with SIMD code and ``sin``, ``cos`` one element at
    a time (about 1.5 against 5-15 ns per angle here); the result is within
    3e-16 of ``np.cos``, ``np.sin``.  The results are C-contiguous whatever
    the layout of ``q``.
    """
    t = np.multiply(q, 0.5, order="C")
    np.tan(t, out=t)
    u = t * t
    u += 1.0
    np.divide(2.0, u, out=u)
    return u - 1.0, np.multiply(t, u, out=t)


def velocity_products(w, out=None):
    """W = (wx², wy², wz², wx wy, wy wz, wz wx) of a vector w (3,) or rows (3, N); ``out`` (6, ...)."""
    out = np.empty((6,) + np.shape(w)[1:]) if out is None else out
    np.multiply(w, w, out=out[0:3])
    np.multiply(w[:2], w[1:], out=out[3:5])
    np.multiply(w[2], w[0], out=out[5])
    return out


def quadratic_map(f):
    """Q, shape (3, 6), with f(w) = Q @ velocity_products(w) for a quadratic function f of w."""
    e = np.eye(3)
    columns = [f(e[k]) for k in range(3)]
    columns += [f(e[a] + e[b]) - f(e[a]) - f(e[b]) for a, b in ((0, 1), (1, 2), (2, 0))]
    return np.stack(columns, axis=1)


def aligning_rotation(axis):
    """A rotation A with A e_z = axis (unit), shape (3, 3).

    Its x axis is the coordinate axis least aligned with ``axis``, made
    orthogonal to it; for a coordinate axis (±x, ±y, ±z) A is a signed
    permutation, exactly.
    """
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    x = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _turn(x, y, c, s, out_x, out_y):
    """(out_x, out_y) = (c x - s y, s x + c y): x, y components turned by Rz(q), c = cos q, s = sin q."""
    np.multiply(x, c, out=out_x)
    out_x -= s * y
    np.multiply(y, c, out=out_y)
    out_y += s * x


def _turn_in_place(x, y, c, s):
    """(x, y) <- (c x - s y, s x + c y) in place: x, y components turned by Rz(q)."""
    s_x = s * x
    x *= c
    x -= s * y
    y *= c
    y += s_x


def _turn_back(x, y, c, s):
    """(x, y) <- (c x + s y, c y - s x) in place: x, y components turned by Rz(q)ᵀ."""
    s_x = s * x
    s_y = s * y
    x *= c
    x += s_y
    y *= c
    y -= s_x


# --------------------------------------------------------------------------
# The chain's constants, in the frames with z along each joint axis


@dataclass(frozen=True)
class _Joint:
    """Constants of joint i and body i (module docstring), in aligned frames."""

    R0: np.ndarray          # (3, 3) orientation of {i} at q = 0 in {i-1}; None when the identity
    outward_dv: np.ndarray  # (3, 12) on (dw, dv, W) of body i-1: R0ᵀ (dv + dw × p + w × (w × p))
    inward: np.ndarray      # (6, 12 [+ 6]) on (dw, dv, W [, child]): (f_i, n_i) without the tip force
    inward_tip: np.ndarray  # (6, 18 [+ 6]) on (F, w, dw, dv, W [, child]): with it (tip body only)
    to_parent: np.ndarray   # (6, 6): (f, n) -> (R0 f, R0 n + p × R0 f), a load in {i} into {i-1}
    composite: np.ndarray   # (9,) own inertia of body i plus the mass terms of bodies i+1.. moved to {i}
    composite_map: np.ndarray  # (9, 9) composite of bodies i.. (turned by Rz(q_i)) into {i-1}


@dataclass(frozen=True)
class _Constants:
    joints: tuple
    tip_body: int
    column: np.ndarray      # (6, 9): the load a unit acceleration of joint i needs, from its composite


# The composite inertia of a group of bodies as 9 numbers, about the origin,
# in one frame: first moment h and inertia I about the origin, arranged so
# that under Rz(q) the rows (0, 1) and (2, 3) turn by q, (4, 5) by 2q.
COMPOSITE_TURN_Q = (slice(0, 4, 2), slice(1, 4, 2))  # (hx, Ixz), (hy, Iyz)
COMPOSITE_TURN_2Q = (4, 5)                              # (Ixx - Iyy)/2, Ixy


def encode_composite(h, inertia):
    """(hx, hy, Ixz, Iyz, (Ixx - Iyy)/2, Ixy, hz, (Ixx + Iyy)/2, Izz), shape (9,)."""
    i = inertia
    return np.array([h[0], h[1], i[0, 2], i[1, 2], 0.5 * (i[0, 0] - i[1, 1]), i[0, 1],
                     h[2], 0.5 * (i[0, 0] + i[1, 1]), i[2, 2]])


def decode_composite(x):
    """(h, I) of :func:`encode_composite`."""
    h = np.array([x[0], x[1], x[6]])
    xx, yy = x[7] + x[4], x[7] - x[4]
    inertia = np.array([[xx, x[5], x[2]], [x[5], yy, x[3]], [x[2], x[3], x[8]]])
    return h, inertia


def _moved(h, inertia, R0, p):
    """Linear part of moving (h, I) about {i}'s origin into {i-1}: R0 h; R0 I R0ᵀ - (h pᵀ + p hᵀ) + 2 (p·h) 1."""
    h = R0 @ h
    return h, R0 @ inertia @ R0.T - (np.outer(h, p) + np.outer(p, h)) + 2.0 * (p @ h) * np.eye(3)


def _build_constants(chain: Chain) -> _Constants:
    n = chain.nq
    aligned = [aligning_rotation(joint.axis) for joint in chain.joints]
    R0s, ps, masses, coms, inertias_origin = [], [], [], [], []
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        A_parent = aligned[i - 1] if i > 0 else np.eye(3)
        origin = np.asarray(joint.origin, dtype=float)
        R0 = A_parent.T @ origin[:3, :3] @ aligned[i]
        R0s.append(None if np.allclose(R0, np.eye(3), rtol=0.0, atol=1e-15) else R0)
        ps.append(A_parent.T @ origin[:3, 3])
        m = float(body.mass)
        c = aligned[i].T @ np.asarray(body.com, dtype=float)
        inertia = aligned[i].T @ np.asarray(body.inertia, dtype=float) @ aligned[i]
        masses.append(m)
        coms.append(c)
        inertias_origin.append(inertia - m * skew(c) @ skew(c))
    r_tip = aligned[chain.tip_body].T @ np.asarray(chain.tip_origin, dtype=float)[:3, 3]

    joints = []
    for i in range(n):
        R0 = np.eye(3) if R0s[i] is None else R0s[i]
        p, m, c, I_O = ps[i], masses[i], coms[i], inertias_origin[i]
        outward_dv = R0.T @ np.hstack([-skew(p), np.eye(3), quadratic_map(lambda w: np.cross(w, np.cross(w, p)))])
        body = np.vstack([
            np.hstack([-m * skew(c), m * np.eye(3), m * quadratic_map(lambda w: np.cross(w, np.cross(w, c)))]),
            np.hstack([I_O, m * skew(c), quadratic_map(lambda w: np.cross(w, I_O @ w))])])
        tip = np.vstack([-np.eye(3), -skew(r_tip)])
        to_parent = _to_parent_of(R0s[i], p)
        child = [] if i + 1 == n else [_to_parent_of(R0s[i + 1], ps[i + 1])]
        inward = np.hstack([body] + child)
        inward_tip = np.hstack([tip, np.zeros((6, 3)), body] + child)

        mass_beyond = sum(masses[i + 1:])
        own = encode_composite(m * c, I_O)
        if i + 1 < n:
            p_next = ps[i + 1]
            own = own + encode_composite(mass_beyond * p_next,
                                         mass_beyond * ((p_next @ p_next) * np.eye(3) - np.outer(p_next, p_next)))
        composite_map = np.column_stack([encode_composite(*_moved(*decode_composite(e), R0, p))
                                         for e in np.eye(9)])
        joints.append(_Joint(R0=R0s[i], outward_dv=outward_dv, inward=inward, inward_tip=inward_tip,
                             to_parent=to_parent, composite=own, composite_map=composite_map))
    column = np.zeros((6, 9))
    column[0, 1], column[1, 0] = -1.0, 1.0           # f = z × h = (-hy, hx, 0)
    column[3, 2], column[4, 3], column[5, 8] = 1.0, 1.0, 1.0  # n = I z = (Ixz, Iyz, Izz)
    return _Constants(joints=tuple(joints), tip_body=chain.tip_body, column=column)


def _to_parent_of(R0, p):
    R0 = np.eye(3) if R0 is None else R0
    return np.block([[R0, np.zeros((3, 3))], [skew(p) @ R0, R0]])


@functools.lru_cache(maxsize=8)
def _constants(chain: Chain) -> _Constants:
    """The chain's constants, built on first use (chains are immutable, hashed by identity)."""
    return _build_constants(chain)


# --------------------------------------------------------------------------
# The recursions on one chunk (states along the last axis)


def _outward(joint: _Joint, prev, c, s, qd, qdd, carry_force: bool, K):
    """Body i's rows K from body i-1's: w, dw, dv (and F) by R_iᵀ = Rz(q_i)ᵀ R0_iᵀ, then the joint's terms."""
    first = K_F.start if carry_force else K_W.start
    if joint.R0 is None:                                  # R0ᵀ = 1: F, w, dw as they are
        K[first:K_DW.stop] = prev[first:K_DW.stop]
    else:
        for start in range(first, K_DW.stop, 3):
            np.matmul(joint.R0.T, prev[start:start + 3], out=K[start:start + 3])
    np.matmul(joint.outward_dv, prev[K_DW.start:K_WW.stop], out=K[K_DV])  # R0ᵀ (dv + dw × p + w × (w × p))
    _turn_back(K[first:K_DV.stop:3], K[first + 1:K_DV.stop:3], c, s)      # Rz(q)ᵀ on every vector
    w = K[K_W]
    K[6] += w[1] * qd                                     # dw += (R_iᵀ w_{i-1}) × z qd
    K[7] -= w[0] * qd
    K[8] += qdd                                           # dw += z qdd
    K[5] += qd                                            # w += z qd
    velocity_products(w, out=K[K_WW])            # W


def _outward_first(joint: _Joint, g, F, c, s, qd, qdd, K):
    """Body 0's rows: the step above from the base, where w = dw = 0 and dv = -g."""
    R0T = np.eye(3) if joint.R0 is None else joint.R0.T
    if F is not None:
        np.matmul(R0T, F, out=K[K_F])
        _turn_back(K[0], K[1], c, s)
    K[3:5] = 0.0                                          # w = z qd
    K[5] = qd
    K[6:8] = 0.0                                          # dw = z qdd
    K[8] = qdd
    gx, gy, gz = R0T @ -np.asarray(g, dtype=float)        # dv = Rz(q)ᵀ R0ᵀ (-g)
    np.multiply(c, gx, out=K[9])
    K[9] += gy * s
    np.multiply(c, gy, out=K[10])
    K[10] -= gx * s
    K[11] = gz
    K[12:14] = 0.0                                        # W = (0, 0, qd², 0, 0, 0)
    np.multiply(qd, qd, out=K[14])
    K[15:18] = 0.0



def _rnea(consts: _Constants, q, qd, qdd, g, F, work, tau=None):
    """tau (nq, N) for one chunk: q, qd, qdd (nq, N); g (3,) gravity; F (3, N) world, or None.

    ``work``, shape (nq, K_ROWS, >= N), holds every body's rows K; ``tau``,
    (nq, N), where to write the torques (any strides), or None.
    """
    joints, tip_body = consts.joints, consts.tip_body
    nq, N = q.shape
    c, s = cos_sin(q)
    Ks = work[:, :, :N]

    # Outward, from the base: w = dw = 0, dv = -g, and the tip force.
    _outward_first(joints[0], g, F, c[0], s[0], qd[0], qdd[0], Ks[0])
    for i in range(1, nq):
        _outward(joints[i], Ks[i - 1], c[i], s[i], qd[i], qdd[i], F is not None and i <= tip_body, Ks[i])

    # Inward: (f_i, n_i) = one product of the constant map with body i's rows, written into the
    # parent's rows, then turned by Rz(q_i) there (R0_i and p_i are in the parent's map).
    tau = np.empty((nq, N)) if tau is None else tau
    last = np.empty((6, N))
    for i in reversed(range(nq)):
        K = Ks[i]
        stop = K_WW.stop if i + 1 == nq else K_CHILD.stop
        load = Ks[i - 1][K_CHILD] if i > 0 else last
        if F is not None and i == tip_body:
            np.matmul(joints[i].inward_tip, K[K_F.start:stop], out=load)
        else:
            np.matmul(joints[i].inward, K[K_DW.start:stop], out=load)
        tau[i] = load[5]                                  # z_i · n_i
        if i > 0:
            _turn_in_place(load[0::3], load[1::3], c[i], s[i])
    return tau


def _crba(consts: _Constants, q):
    """M (nq, nq, N) for one chunk by composite rigid bodies: q (nq, N)."""
    joints = consts.joints
    nq, N = q.shape
    c, s = cos_sin(q)
    c2, s2 = c * c - s * s, 2.0 * s * c                   # cos 2q, sin 2q
    M = np.empty((nq, nq, N))
    # columns[i]: the load (f, n) a unit acceleration of joint i needs, carried to {j}
    columns = np.empty((nq, 6, N))
    composite = np.repeat(joints[-1].composite[:, None], N, axis=1)  # bodies nq-1.. in {nq-1}
    turned = np.empty((9, N))
    for j in reversed(range(nq)):
        if j + 1 < nq:
            k = j + 1
            # composite of bodies j.. in {j}: own + moved (composite of bodies j+1.., turned by Rz(q_{j+1}))
            (x, y), (x2, y2) = COMPOSITE_TURN_Q, COMPOSITE_TURN_2Q
            _turn(composite[x], composite[y], c[k], s[k], turned[x], turned[y])
            _turn(composite[x2], composite[y2], c2[k], s2[k], turned[x2], turned[y2])
            turned[6:9] = composite[6:9]
            composite = joints[k].composite_map @ turned
            composite += joints[j].composite[:, None]
            # the columns of joints j+1.. into {j}
            carried = columns[k:]
            _turn_in_place(carried[:, 0::3], carried[:, 1::3], c[k], s[k])
            np.matmul(joints[k].to_parent, carried, out=carried)
        np.matmul(consts.column, composite, out=columns[j])
        M[j, j:] = columns[j:, 5]                         # z_j · n
        M[j + 1:, j] = columns[j + 1:, 5]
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
    consts = _constants(chain)
    qs = q.reshape(-1, nq)
    out = np.empty((qs.shape[0], nq, nq))
    for part in _chunks(qs.shape[0]):
        out[part] = _crba(consts, _columns(qs[part])).transpose(2, 0, 1)
    return out.reshape(batch + (nq, nq))


def _evaluate(chain, q, v, a, g, tip_force):
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    batch, nq = q.shape[:-1], q.shape[-1]
    consts = _constants(chain)
    qs, vs, accs = (x.reshape(-1, nq) for x in (q, v, a))
    forces = None if tip_force is None else np.asarray(tip_force, dtype=float).reshape(-1, 3)
    out = np.empty(qs.shape)
    work = np.empty((nq, K_ROWS, min(CHUNK, qs.shape[0])))
    for part in _chunks(qs.shape[0]):
        # as (k, N) views; only qd is read often enough to be worth a contiguous copy
        F = None if forces is None else forces[part].T
        _rnea(consts, qs[part].T, _columns(vs[part]), accs[part].T, g, F, work, tau=out[part].T)
    return out.reshape(batch + (nq,))


def _chunks(n_states: int):
    for start in range(0, n_states, CHUNK):
        yield slice(start, min(start + CHUNK, n_states))


def _columns(rows):
    """(N, k) states as rows -> (k, N), contiguous: one state per column."""
    return np.ascontiguousarray(rows.T)
