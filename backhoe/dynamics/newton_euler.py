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
1982) in the same coordinates.  With ``Ic_i``, ``σc_i`` (sigma), ``mc_i`` the
inertia about the origin of ``{i}``, the first moment of mass (sum of m c) and
the mass of bodies ``i .. nq-1`` together, in ``{i}`` (initially those of body
``i`` alone)::

    σ         = R_i σc_i
    Ic_{i-1} += R_i Ic_i R_iᵀ + mc_i (|p_i|² 1 - p_i p_iᵀ) - (σ p_iᵀ + p_i σᵀ) + 2 (p_i · σ) 1
    σc_{i-1} += σ + mc_i p_i
    mc_{i-1} += mc_i

A unit acceleration of joint ``i`` (at rest, no gravity) needs the force
``f = z_i × σc_i`` and the moment ``n = Ic_i z_i``; carried inward like the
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
counting the velocity products ``ww = (wx², wy², wz², wx wy, wy wz, wz wx)``,
of which ``w × (w × c)`` and ``w × (I w)`` are linear combinations.  Each such
part is one precomputed matrix, applied to all states at once with one BLAS
product: ``R0_iᵀ (dv + dw × p_i + w × (w × p_i))`` on ``(dw, dv, ww)`` of body
``i-1``; the body's ``(m_i dvc_i, I_i dw_i + w_i × (I_i w_i) + c_i × m_i dvc_i)``
(moment about the origin) on ``(dw_i, dv_i, ww_i)``; the child's load
``(R0 f, R0 n + p × R0 f)`` after its ``Rz(q_{i+1})``; the tip force's
``(-F_i, -r_tip × F_i)``.  The same holds for the composite-rigid-body pass,
with the symmetric inertia kept as ``((Ixx + Iyy)/2, (Ixx - Iyy)/2, Ixy, Ixz, Iyz,
Izz)``: under ``Rz(q) . Rz(q)ᵀ`` the pair ``((Ixx - Iyy)/2, Ixy)`` turns by
``2q``, ``(Ixz, Iyz)`` and ``(σx, σy)`` by ``q``, the rest stays.  The moves
into the parent frame, and body ``i-1``'s own terms, are one (10, 10) matrix
on the composite with a row of ones appended.

*Batches.*  States are taken ``CHUNK`` at a time; inside a chunk of N states
a batch of scalars is a contiguous row (N,), so that a batch of 3-vectors is
three rows and every elementwise operation runs over a contiguous row.  Each
body's rows are stacked in one (24, N) array (``F_ROWS`` .. ``CHILD_ROWS``):
the outward pass writes them, the BLAS products read contiguous blocks of
them.  Body 0 is the same step from the base, where ``w = dw = 0``, ``dv = -g``.  ``Rz(q)``
turns the (x, y) pairs of all the vectors of a stack at once (three numpy
operations, :func:`_turn`), so that one state costs few numpy calls as well;
every array a chunk works in is allocated once per call (:class:`_Workspace`).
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

# States per pass: large enough to spread numpy's per-call overhead over many
# states, small enough for the bodies' rows to stay in cache.
CHUNK = 4096

# Rows of a body's stack (one row per scalar, N states along the row).
F_ROWS = slice(0, 3)         # F_i, the tip force in {i} (carried up to the tip body)
W_ROWS = slice(3, 6)         # w_i
DW_ROWS = slice(6, 9)        # dw_i
DV_ROWS = slice(9, 12)       # dv_i (gravity folded in)
PRODUCT_ROWS = slice(12, 18)  # (wx², wy², wz², wx wy, wy wz, wz wx), the velocity products of w_i
CHILD_ROWS = slice(18, 24)   # Rz(q_{i+1}) (f_{i+1}, n_{i+1}), the child's load before R0 and p
STACK_ROWS = 24


# --------------------------------------------------------------------------
# Small helpers


def skew(x):
    """[x]×, the matrix of x × ., shape (3, 3), for x of shape (3,)."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def cos_sin(q, out=None):
    """cos q and sin q, from t = tan(q/2): cos = (1 - t²)/(1 + t²), sin = 2t/(1 + t²).

    numpy evaluates ``tan`` with SIMD code and ``sin``, ``cos`` one element at
    a time (about 1.5 against 5-15 ns per angle here); the result is within
    3e-16 of ``np.cos``, ``np.sin``.  The results are C-contiguous whatever
    the layout of ``q``, or written into ``out`` = (cos, sin) arrays.
    """
    if out is None:
        out = (np.empty(np.shape(q)), np.empty(np.shape(q)))
    u, t = out[0], out[1]                                 # no temporaries: u becomes cos, t sin
    np.multiply(q, 0.5, out=t)
    np.tan(t, out=t)
    np.multiply(t, t, out=u)
    u += 1.0
    np.divide(2.0, u, out=u)
    np.multiply(t, u, out=t)
    u -= 1.0
    return out


def quadratic_map(f):
    """Q, shape (3, 6), with f(w) = Q (wx², wy², wz², wx wy, wy wz, wz wx) for a quadratic function f of w."""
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


def _turn(pairs, cos, signed_sin, swapped=None, scratch=None):
    """Turn (x, y) pairs about z in place: (x, y) <- cos (x, y) + signed_sin (y, x).

    ``pairs`` holds x and y components along one axis, ``swapped`` is the same
    view with x and y exchanged (default ``pairs[::-1]``: x, y along axis 0);
    ``cos`` and ``signed_sin`` broadcast against them.  With ``signed_sin`` =
    (sin q, -sin q) along the pair axis this is Rz(q)ᵀ, with (-sin q, sin q) Rz(q).
    ``scratch``, of the shape of ``pairs``, takes the one intermediate result.
    """
    swapped = np.multiply(pairs[::-1] if swapped is None else swapped, signed_sin, out=scratch)
    pairs *= cos
    pairs += swapped


# --------------------------------------------------------------------------
# The chain's constants, in the frames with z along each joint axis


@dataclass(frozen=True)
class _JointMaps:
    """The constant linear maps of joint i and body i (module docstring), in aligned frames."""

    R0T: np.ndarray         # (3, 3) R0ᵀ, {i-1} -> {i} at q = 0; None when the identity
    outward_dv: np.ndarray  # (3, 12) on (dw, dv, products) of body i-1: R0ᵀ (dv + dw × p + w × (w × p))
    inward: np.ndarray      # (6, 12 [+ 6]) on (dw, dv, products [, child]): (f_i, n_i) without the tip force
    inward_tip: np.ndarray  # (6, 18 [+ 6]) on (F, w, dw, dv, products [, child]): with it (tip body only)
    to_parent: np.ndarray   # (6, 6): (f, n) -> (R0 f, R0 n + p × R0 f), a load in {i} into {i-1}
    composite_step: np.ndarray  # (10, 10): composite of bodies i.. (turned by Rz(q_i)) -> that of bodies i-1.. in {i-1}


@dataclass(frozen=True)
class _RecursionMaps:
    """What the recursions need of a chain: one :class:`_JointMaps` per joint."""

    joints: tuple
    tip_body: int
    last_composite: np.ndarray  # (10,) the last body's composite inertia (encode_composite), 1 appended
    unit_load: np.ndarray       # (6, 10): composite -> the load (f, n) a unit acceleration of its joint needs


# The composite inertia of a group of bodies about the origin of a frame, as 9
# numbers: its first moment of mass σ = sum m c and its inertia I about the
# origin, arranged so that under Rz(q) . Rz(q)ᵀ rows 0-2 and 3-5 are x, y pairs
# turning by (q, q, 2q): (σx, σy), (Ixz, Iyz), ((Ixx - Iyy)/2, Ixy); the rest stays.


def encode_composite(first_moment, inertia):
    """(σx, Ixz, (Ixx - Iyy)/2, σy, Iyz, Ixy, σz, (Ixx + Iyy)/2, Izz), shape (9,)."""
    i = inertia
    return np.array([first_moment[0], i[0, 2], 0.5 * (i[0, 0] - i[1, 1]), first_moment[1], i[1, 2], i[0, 1],
                     first_moment[2], 0.5 * (i[0, 0] + i[1, 1]), i[2, 2]])


def decode_composite(x):
    """(σ, I) of :func:`encode_composite`."""
    first_moment = np.array([x[0], x[3], x[6]])
    xx, yy = x[7] + x[2], x[7] - x[2]
    inertia = np.array([[xx, x[5], x[1]], [x[5], yy, x[4]], [x[1], x[4], x[8]]])
    return first_moment, inertia


def _moved(first_moment, inertia, R0, p):
    """Linear part of moving (σ, I) about {i}'s origin into {i-1}: R0 σ; R0 I R0ᵀ - (σ pᵀ + p σᵀ) + 2 (p·σ) 1."""
    first_moment = R0 @ first_moment
    moved = R0 @ inertia @ R0.T
    shift = np.outer(first_moment, p) + np.outer(p, first_moment)
    return first_moment, moved - shift + 2.0 * (p @ first_moment) * np.eye(3)


def _build_constants(chain: Chain) -> _RecursionMaps:
    n = chain.nq
    aligned = [aligning_rotation(joint.axis) for joint in chain.joints]
    R0s, ps, masses, coms, inertias_origin = [], [], [], [], []
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        A_parent = aligned[i - 1] if i > 0 else np.eye(3)
        origin = np.asarray(joint.origin, dtype=float)
        R0s.append(A_parent.T @ origin[:3, :3] @ aligned[i])
        ps.append(A_parent.T @ origin[:3, 3])
        mass = float(body.mass)
        com = aligned[i].T @ np.asarray(body.com, dtype=float)
        inertia = aligned[i].T @ np.asarray(body.inertia, dtype=float) @ aligned[i]
        masses.append(mass)
        coms.append(com)
        inertias_origin.append(inertia - mass * skew(com) @ skew(com))
    r_tip = aligned[chain.tip_body].T @ np.asarray(chain.tip_origin, dtype=float)[:3, 3]

    own = [encode_composite(m * c, I_O) for m, c, I_O in zip(masses, coms, inertias_origin)]
    joints = []
    for i in range(n):
        R0, p, m, c, I_O = R0s[i], ps[i], masses[i], coms[i], inertias_origin[i]
        outward_dv = R0.T @ np.hstack([-skew(p), np.eye(3), quadratic_map(lambda w: np.cross(w, np.cross(w, p)))])
        body = np.vstack([
            np.hstack([-m * skew(c), m * np.eye(3), m * quadratic_map(lambda w: np.cross(w, np.cross(w, c)))]),
            np.hstack([I_O, m * skew(c), quadratic_map(lambda w: np.cross(w, I_O @ w))])])
        tip = np.vstack([-np.eye(3), -skew(r_tip)])                # the soil pushes: (-F, -r_tip × F)
        child = [] if i + 1 == n else [_to_parent_of(R0s[i + 1], ps[i + 1])]
        composite_step = np.zeros((10, 10))                       # last column: the parent's own terms
        composite_step[:9, :9] = np.column_stack([encode_composite(*_moved(*decode_composite(e), R0, p))
                                                  for e in np.eye(9)])
        if i > 0:
            mass_beyond = sum(masses[i:])                          # bodies i.. as a point mass at p, in {i-1}
            composite_step[:9, 9] = own[i - 1] + encode_composite(
                mass_beyond * p, mass_beyond * ((p @ p) * np.eye(3) - np.outer(p, p)))
        composite_step[9, 9] = 1.0
        joints.append(_JointMaps(R0T=None if np.allclose(R0, np.eye(3), rtol=0.0, atol=1e-15) else R0.T,
                                 outward_dv=outward_dv, inward=np.hstack([body] + child),
                                 inward_tip=np.hstack([tip, np.zeros((6, 3)), body] + child),
                                 to_parent=_to_parent_of(R0, p), composite_step=composite_step))
    unit_load = np.zeros((6, 10))  # f = z × σ = (-σy, σx, 0), n = I z = (Ixz, Iyz, Izz)
    unit_load[0, 3], unit_load[1, 0] = -1.0, 1.0
    unit_load[3, 1], unit_load[4, 4], unit_load[5, 8] = 1.0, 1.0, 1.0
    return _RecursionMaps(joints=tuple(joints), tip_body=chain.tip_body,
                          last_composite=np.append(own[-1], 1.0), unit_load=unit_load)


def _to_parent_of(R0, p):
    """(f, n) -> (R0 f, R0 n + p × R0 f), a load moved from a frame into its parent's, shape (6, 6)."""
    return np.block([[R0, np.zeros((3, 3))], [skew(p) @ R0, R0]])


@functools.lru_cache(maxsize=8)
def _constants(chain: Chain) -> _RecursionMaps:
    """The chain's constants, built on first use (chains are immutable, hashed by identity)."""
    return _build_constants(chain)


# --------------------------------------------------------------------------
# The recursions on one chunk (states along the last axis)


def _joint_turns(q, turns=None):
    """cos q, sin q, -sin q of every joint, shape (3, nq, N), from q (nq, N) (into ``turns``)."""
    turns = np.empty((3,) + q.shape) if turns is None else turns
    cos_sin(q, out=turns)
    np.negative(turns[1], out=turns[2])
    return turns


class _Workspace:
    """The arrays one chunk of N states works in, allocated once and reused chunk after chunk.

    (Fresh arrays of a few hundred kB per chunk would cost page faults.)
    """

    def __init__(self, nq: int, N: int):
        self.N = N
        self.stacks = np.empty((nq, STACK_ROWS, N))       # every body's rows
        self.turns = np.empty((3, nq, N))                 # cos q, sin q, -sin q
        self.rates = np.empty((3, nq, N))                 # qd, qdd, -qd
        self.scratch = np.empty((4, 2, N))                # one intermediate of a turn
        self.base_load = np.empty((6, N))                 # (f_0, n_0)


def _first_body(joint: _JointMaps, g, F, cos, sin_back, qd, qdd, stack, scratch):
    """Body 0's rows: the outward step from the base, where w = dw = 0 and dv = -g (no terms in w, dw)."""
    N = stack.shape[-1]
    stack[W_ROWS.start:DV_ROWS.start] = 0.0               # w = z qd, dw = z qdd
    stack[5], stack[8] = qd, qdd
    minus_g = -np.asarray(g, dtype=float)
    stack[DV_ROWS] = (minus_g if joint.R0T is None else joint.R0T @ minus_g)[:, None]  # R0ᵀ (-g)
    stack[PRODUCT_ROWS] = 0.0                             # ww = (0, 0, qd², 0, 0, 0)
    np.multiply(qd, qd, out=stack[14])
    if F is None:
        turned = stack[DV_ROWS.start:DV_ROWS.stop - 1].reshape(1, 2, N)  # (x, y) of dv
    else:
        if joint.R0T is None:
            stack[F_ROWS] = F
        else:
            np.matmul(joint.R0T, F, out=stack[F_ROWS])
        turned = stack[:DV_ROWS.stop].reshape(4, 3, N)[::3, :2]  # (x, y) of F and dv
    _turn(turned, cos, sin_back, turned[:, ::-1], scratch[:len(turned)])  # Rz(q)ᵀ


def _rnea(maps: _RecursionMaps, q, qd, qdd, g, F, work: _Workspace, tau):
    """Write tau (nq, N) for one chunk: q, qd, qdd (nq, N); g (3,) gravity; F (3, N) world, or None.

    ``work`` is a :class:`_Workspace` for N states; ``tau`` (nq, N) may have any strides.
    """
    joints, tip_body = maps.joints, maps.tip_body
    nq, N = q.shape
    stacks, scratch = work.stacks, work.scratch
    turns = _joint_turns(q, work.turns)
    cos, sin_back, sin_forward = turns[0], turns[1:3], turns[2:0:-1]  # (sin, -sin), (-sin, sin)
    rates = work.rates                                    # qd, qdd, -qd
    rates[0], rates[1] = qd, qdd
    np.negative(rates[0], out=rates[2])

    # Outward: body 0 from the base (w = dw = 0, dv = -g, the tip force F), then body by body.
    _first_body(joints[0], g, F, cos[0], sin_back[:, 0], rates[0, 0], rates[1, 0], stacks[0], scratch)
    prev = stacks[0]
    for i in range(1, nq):
        joint, stack = joints[i], stacks[i]
        first = F_ROWS.start if F is not None and i <= tip_body else W_ROWS.start
        if joint.R0T is None:                             # R0ᵀ = 1: F, w, dw as they are
            stack[first:DV_ROWS.start] = prev[first:DV_ROWS.start]
        else:                                             # R0ᵀ on each of F, w, dw
            np.matmul(joint.R0T, prev[first:DV_ROWS.start].reshape(-1, 3, N),
                      out=stack[first:DV_ROWS.start].reshape(-1, 3, N))
        np.matmul(joint.outward_dv, prev[DW_ROWS.start:PRODUCT_ROWS.stop], out=stack[DV_ROWS])
        vectors = stack[first:DV_ROWS.stop].reshape(-1, 3, N)[:, :2]  # (x, y) of F, w, dw, dv
        _turn(vectors, cos[i], sin_back[:, i], vectors[:, ::-1], scratch[:len(vectors)])  # Rz(q)ᵀ on each
        stack[5:9:3] += rates[:2, i]                      # w_z += qd, dw_z += qdd
        stack[6:8] += stack[4:2:-1] * rates[0:3:2, i]     # dw += (R_iᵀ w_{i-1}) × z qd = qd (wy, -wx, 0)
        w = stack[W_ROWS]
        np.multiply(w, w, out=stack[12:15])               # the velocity products of w
        np.multiply(w[:2], w[1:], out=stack[15:17])
        np.multiply(w[2], w[0], out=stack[17])
        prev = stack

    # Inward: (f_i, n_i) = one product of the constant map with body i's rows, written into the
    # parent's rows, then turned by Rz(q_i) there (R0_i and p_i are in the parent's map).
    base_load = work.base_load
    for i in reversed(range(nq)):
        load = stacks[i - 1, CHILD_ROWS] if i > 0 else base_load
        stop = PRODUCT_ROWS.stop if i + 1 == nq else CHILD_ROWS.stop
        if F is not None and i == tip_body:
            np.matmul(joints[i].inward_tip, stacks[i, :stop], out=load)
        else:
            np.matmul(joints[i].inward, stacks[i, DW_ROWS.start:stop], out=load)
        if i > 0:
            pairs = load.reshape(2, 3, N)[:, :2]          # (x, y) of f and n
            _turn(pairs, cos[i], sin_forward[:, i], pairs[:, ::-1], scratch[:2])  # Rz(q_i)
    tau[0] = base_load[5]                                 # tau_i = z_i · n_i (Rz(q_i) keeps n_z)
    tau[1:] = stacks[:nq - 1, CHILD_ROWS.stop - 1]
    return tau


def _crba(maps: _RecursionMaps, q):
    """M (nq, nq, N) for one chunk by composite rigid bodies: q (nq, N)."""
    joints = maps.joints
    nq, N = q.shape
    turns = _joint_turns(q)
    cos, sin = turns[0], turns[1]
    # the composite's (x, y) pairs turn by (q, q, 2q)
    pair_cos = np.empty((nq, 3, N))
    pair_sin = np.empty((nq, 2, 3, N))                    # (-sin, sin) of (q, q, 2q): Rz(q)
    pair_cos[:, 0], pair_cos[:, 1] = cos, cos
    np.multiply(cos, cos, out=pair_cos[:, 2])
    pair_cos[:, 2] -= sin * sin                           # cos 2q
    pair_sin[:, 1, 0], pair_sin[:, 1, 1] = sin, sin
    np.multiply(sin, cos, out=pair_sin[:, 1, 2])
    pair_sin[:, 1, 2] *= 2.0                              # sin 2q
    np.negative(pair_sin[:, 1], out=pair_sin[:, 0])
    sin_forward = turns[2:0:-1]                           # (-sin, sin): Rz(q)

    M = np.empty((nq, nq, N))
    # unit_loads[i]: the load (f, n) a unit acceleration of joint i needs, carried to {j}
    unit_loads = np.empty((nq, 6, N))
    composite = np.empty((10, N))                         # bodies j.. in {j}, and a row of ones
    composite[:] = maps.last_composite[:, None]
    for j in reversed(range(nq)):
        if j + 1 < nq:
            k = j + 1
            _turn(composite[:6].reshape(2, 3, N), pair_cos[k], pair_sin[k])  # bodies k.. by Rz(q_k)
            composite = joints[k].composite_step @ composite              # ... moved into {j}, plus body j
            carried = unit_loads[k:]                                      # the loads of joints k.. into {j}
            pairs = carried.reshape(nq - k, 2, 3, N)[:, :, :2]   # (x, y) of f and n
            _turn(pairs, cos[k], sin_forward[:, k], swapped=pairs[:, :, ::-1])
            np.matmul(joints[k].to_parent, carried, out=carried)
        np.matmul(maps.unit_load, composite, out=unit_loads[j])
        M[j, j:] = unit_loads[j:, 5]                      # z_j · n
        M[j + 1:, j] = unit_loads[j + 1:, 5]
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
    nq = q.shape[-1]
    maps = _constants(chain)
    qs = q.reshape(-1, nq)
    out = np.empty((qs.shape[0], nq, nq))
    for part in _chunks(qs.shape[0]):
        out[part] = _crba(maps, qs[part].T).transpose(2, 0, 1)
    return out.reshape(q.shape + (nq,))


def _evaluate(chain, q, v, a, g, tip_force):
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    nq = q.shape[-1]
    maps = _constants(chain)
    qs, vs, accs = (x.reshape(-1, nq) for x in (q, v, a))
    forces = None if tip_force is None else np.asarray(tip_force, dtype=float).reshape(-1, 3)
    out = np.empty(qs.shape)
    work = None
    for part in _chunks(qs.shape[0]):
        N = part.stop - part.start
        if work is None or work.N != N:                   # the first chunk, and the last, shorter one
            work = _Workspace(nq, N)
        F = None if forces is None else forces[part].T
        _rnea(maps, qs[part].T, vs[part].T, accs[part].T, g, F, work, tau=out[part].T)
    return out.reshape(q.shape)


def _chunks(n_states: int):
    for start in range(0, n_states, CHUNK):
        yield slice(start, min(start + CHUNK, n_states))
