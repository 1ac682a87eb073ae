"""The printed closed form of Patel & Prajapati (2014), section VIII-F, 3 DOF.

The paper's planar model of boom, arm and bucket (joints 2, 3, 4; the swing
is excluded)::

    tau = M(theta) theta_dd + H(theta, theta_d) theta_d + G(theta) + F_load   (43)

with the entries of M, H and G exactly as printed in section VIII-F, and the
load vector of eq. (14) (:func:`backhoe.soil.paper_load_vector`).

Conventions
-----------
The paper's planar frame has x forward and y up; joint angles and torques
are positive counter-clockwise.  The neutral chain turns boom, arm and
bucket about -y, which is counter-clockwise in the x-z plane seen from -y,
so ``theta = q[..., 1:]`` and the paper's torques are ``tau[..., 1:]``
(DESIGN.md).  The swing enters only through the direction of the boom plane.

Parameters in the paper's convention
------------------------------------
The printed expressions take, per link i, the COM (x̄_i, ȳ_i) from the
paper's DH frame {i} at the link's *distal* end and Izz_i about that origin.
:func:`paper_parameters` reads them off any neutral chain of the backhoe's
shape (COM from the proximal joint, inertia about the COM)::

    a_i  = x translation of the next joint's (or the tip's) origin
    x̄_i  = com_x - a_i,      ȳ_i = com_z          (neutral link frame)
    Izz_i = I_com[y, y] + m_i (x̄_i² + ȳ_i²)       (about the distal origin)

so that one physical model gives the same torques here as in the three
other methods, whatever reading its parameter set was written in.

The backend (``method="paper"``)
--------------------------------
Same protocol as the other backends, on 4-DOF arrays (swing first):

* the swing is taken **at rest**: ``v[..., 0]`` and ``a[..., 0]`` are
  ignored; ``q[..., 0]`` only turns the boom plane;
* the swing row and column of M, the swing entries of h and g and the
  swing torque are reported as **0** (the paper has no swing equation).
  With the swing at rest and links symmetric about the boom plane (COM and
  inertia products out of the plane zero, as in the presets) the true swing
  torque of a load in the boom plane is 0 too; the true M[0, 0] is not
  (:data:`EVALUATED_JOINTS` names the joints evaluated, for comparisons);
* ``gravity`` is the physical dV/dq (see the sign misprint below);
* a tip force F enters as ``-Jᵀ F`` with the planar Jacobian of the teeth
  (:func:`tip_jacobian`), eq. (14) switched off, so that the method is
  comparable with the others.  The component of F out of the boom plane
  gives no torque on joints 2-4.  Eq. (14) as printed is
  :func:`inverse_dynamics_eq14`, used by the audit.

The backend functions evaluate the printed expressions through their
coefficients: every printed entry of M, H (through P, Q, R), G and the
teeth Jacobian is a fixed combination of 1 and the cos and sin of a few
angle sums, so the coefficients are read off the printed functions once per
chain (each evaluated with one trig term at 1 and the others at 0, then
checked on random angles, :class:`_ClosedForm`) and applied to all states
by the compiled loop of ``_paper_kernel.c`` (one pass over the states, each
state's terms in registers; numpy's passes cost four times as much).  The
loop holds no formula: the printed functions stay the only statement of the
formulas; the audit and :func:`printed_terms` call them directly.

Departures from the print, and how they are resolved
----------------------------------------------------
Checked term by term against the trace formulation by
:mod:`backhoe.paper.symbolic`:

1. **Joint velocity vector (section VIII-F)** printed as
   (θ̇2, θ̇3, θ̇2); it is (θ̇2, θ̇3, θ̇4).  We use (θ̇2, θ̇3, θ̇4);
   :func:`velocity_term_3` with ``printed_velocity_vector=True`` gives the
   printed variant (the audit reports it).
2. **Gravity sign (eq. 13, section VIII-D/F).**  Eq. (13) drops the minus
   sign that follows from eq. (8) (G_i = dP_E/dθ_i = -Σ m_p gᵀ d_pi r̄_p),
   and the printed G_2..G_4 carry a leading minus with the scalar g; with
   g = +9.81 as in Table I they give -dV/dθ, i.e. gravity pointing up
   (right only if g is read as the y component, -9.81).  The backend uses
   dV/dθ; :func:`printed_gravity_3` is the printed expression with
   g = +|g|.
3. **Eq. (6), third diagonal entry** printed ½(Ixx - Iyy + Izz), a copy of
   the second; it is ½(Ixx + Iyy - Izz) as in eq. (7).  The (4, 4) entry
   m_i is missing from eq. (6) and from I_2 in section VIII-A; eq. (7) has
   it.  We follow eq. (7).  In the planar model only Izz matters, so the
   third diagonal entry does not change M; a missing m would drop every
   m a² term.
4. **Eq. (12)** prints ∂M_ik/∂θ_i as the middle term; the Christoffel
   symbol has ∂M_ik/∂θ_j (the worked examples h_222, h_223 use the right
   one).  Taken literally it would change H23, H24, H32, H34, H42, H43.
   The printed H entries follow the correct symbols, so nothing to
   resolve in the closed form; its zero coefficients (H22 in θ̇2, H32 in
   θ̇3, H33 in θ̇2 and θ̇3, H42 and H43 in θ̇4, all of H44) are right.
5. **H22 of section VIII-F** has an unbalanced parenthesis, "... +
   m4(a2 a3 s3) + a2 a4 s34))", which would leave a2 a4 s34 without its
   m4 (and without the unit kg·m²); read as m4(a2 a3 s3 + a2 a4 s34) as in
   eq. (39) and in the same bracket of H23.
6. **Eqs. (15)-(16)** print the condition "for i > i" (it is j > i) and
   write ^1T where eqs. (5), (8) write ^0T (the same with frame {1} fixed);
   the second case of eq. (16) swaps Q_j and Q_k (harmless: all joints are
   revolute, every Q is the same matrix).
7. **Eq. (14), the load vector**, is not -Jᵀ F: each joint's row keeps only
   the moment arm of its own link (see :mod:`backhoe.paper.audit`).  It is kept as
   printed in :func:`inverse_dynamics_eq14`, not used by the backend.
8. **Table I**: λ = θ234 - 3π - ρ evaluates to 54.65° from the tabulated
   angles, printed 54.63° (rounding of the inputs).

Apart from these, the printed M and H are identical to the trace
formulation term by term, and the printed G is its exact negative
(:func:`backhoe.paper.symbolic.check`, tested when sympy is installed).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from backhoe.exceptions import NotBuiltError
from backhoe.soil import SoilLoad, paper_load_vector, soil_force_at

try:
    from backhoe.dynamics import _paper_kernel
except ImportError as error:       # installed copies have it; a source tree has it once built in place
    raise NotBuiltError(Path(__file__).resolve().parents[2]) from error

TAKES = "chain"
SUPPORTS_TEXT = ("the printed closed form needs a chain of the backhoe's shape: joints swing "
                 "(about +z), boom, arm, bucket (about -y), arm, bucket and tip origins pure "
                 "translations along x, the tip on the bucket, gravity along -z")

_JOINTS = ("swing", "boom", "arm", "bucket")
# The joints this method evaluates; it reports 0 for the others (the swing).
EVALUATED_JOINTS = ("boom", "arm", "bucket")
_TOL = 1e-9


@dataclass(frozen=True)
class PaperParameters:
    """Link parameters in the paper's convention, links 2, 3, 4 (boom, arm, bucket).

    Attributes
    ----------
    length : ndarray, shape (3,)
        a2, a3, a4, m.
    mass : ndarray, shape (3,)
        m2, m3, m4, kg.
    x_bar, y_bar : ndarray, shape (3,)
        COM from the distal frame {i}, along the link and up in the boom
        plane, m.
    izz : ndarray, shape (3,)
        Izz about the origin of frame {i}, kg·m².
    g : float
        |g|, m/s².
    """

    length: np.ndarray
    mass: np.ndarray
    x_bar: np.ndarray
    y_bar: np.ndarray
    izz: np.ndarray
    g: float


# --------------------------------------------------------------------------
# The chain's shape and the paper's parameters


def _is_translation_along_x(origin) -> bool:
    origin = np.asarray(origin)
    return (np.allclose(origin[:3, :3], np.eye(3), atol=_TOL)
            and abs(origin[1, 3]) <= _TOL and abs(origin[2, 3]) <= _TOL and origin[0, 3] > 0.0)


@functools.lru_cache(maxsize=8)
def supports(chain) -> bool:
    """True for a chain of the backhoe's shape (see :data:`SUPPORTS_TEXT`).

    Cached per chain (chains are immutable, hashed by identity): every call
    of the public API asks.
    """
    if tuple(chain.joint_names) != _JOINTS or chain.tip_body != 3:
        return False
    swing, boom, arm, bucket = chain.joints
    if not np.allclose(swing.axis, (0.0, 0.0, 1.0), atol=_TOL):
        return False
    if not all(np.allclose(j.axis, (0.0, -1.0, 0.0), atol=_TOL) for j in (boom, arm, bucket)):
        return False
    if not all(np.allclose(j.origin[:3, :3], np.eye(3), atol=_TOL) for j in (swing, boom)):
        return False
    if not all(_is_translation_along_x(o) for o in (arm.origin, bucket.origin, chain.tip_origin)):
        return False
    gravity = np.asarray(chain.gravity, dtype=float)
    return bool(np.allclose(gravity[:2], 0.0, atol=_TOL) and gravity[2] < 0.0)


def paper_parameters(chain) -> PaperParameters:
    """The paper's a_i, m_i, (x̄_i, ȳ_i) and Izz_i of a backhoe chain (neutral form in)."""
    lengths = np.array([chain.joints[2].origin[0, 3], chain.joints[3].origin[0, 3],
                        chain.tip_origin[0, 3]], dtype=float)
    bodies = chain.bodies[1:4]
    mass = np.array([b.mass for b in bodies], dtype=float)
    x_bar = np.array([b.com[0] for b in bodies], dtype=float) - lengths
    y_bar = np.array([b.com[2] for b in bodies], dtype=float)
    izz = np.array([b.inertia[1, 1] for b in bodies], dtype=float) + mass * (x_bar ** 2 + y_bar ** 2)
    return PaperParameters(lengths, mass, x_bar, y_bar, izz, float(-chain.gravity[2]))


# --------------------------------------------------------------------------
# The printed closed form, planar, on theta of shape (..., 3)


def _trig(theta):
    """cos and sin of θ3, θ4, θ34, θ2, θ23, θ234 as a dict of arrays."""
    t2, t3, t4 = theta[..., 0], theta[..., 1], theta[..., 2]
    angles = {"3": t3, "4": t4, "34": t3 + t4, "2": t2, "23": t2 + t3, "234": t2 + t3 + t4}
    return {k: (np.cos(x), np.sin(x)) for k, x in angles.items()}


def mass_matrix_3(pp: PaperParameters, theta) -> np.ndarray:
    """M(θ) of section VIII-F as printed, shape (..., 3, 3), kg·m²."""
    theta = np.asarray(theta, dtype=float)
    return _mass_matrix_of(pp, _trig(theta), theta.shape[:-1])


def _mass_matrix_of(pp: PaperParameters, t, batch) -> np.ndarray:
    """M of section VIII-F as printed, from the cos and sin ``t`` of :func:`_trig`; shape batch + (3, 3)."""
    (a2, a3, a4), (m2, m3, m4) = pp.length, pp.mass
    (x2, x3, x4), (y2, y3, y4), (i2, i3, i4) = pp.x_bar, pp.y_bar, pp.izz
    c3, s3 = t["3"]
    c4, s4 = t["4"]
    c34, s34 = t["34"]
    m22 = (i2 + i3 + i4 + m2 * (2 * x2 * a2 + a2 ** 2)
           + m3 * (x3 * (2 * a3 + 2 * a2 * c3) - y3 * (2 * a2 * s3) + a2 ** 2 + a3 ** 2 + 2 * a2 * a3 * c3)
           + m4 * (x4 * (2 * a4 + 2 * a2 * c34 + 2 * a3 * c4) - y4 * (2 * a2 * s34 + 2 * a3 * s4)
                   + a2 ** 2 + a3 ** 2 + a4 ** 2 + 2 * a2 * a3 * c3 + 2 * a3 * a4 * c4 + 2 * a2 * a4 * c34))
    m23 = (i3 + i4 + m3 * (x3 * (2 * a3 + a2 * c3) - y3 * (a2 * s3) + a3 ** 2 + a2 * a3 * c3)
           + m4 * (x4 * (2 * a4 + a2 * c34 + 2 * a3 * c4) - y4 * (a2 * s34 + 2 * a3 * s4)
                   + a3 ** 2 + a4 ** 2 + a2 * a3 * c3 + 2 * a3 * a4 * c4 + a2 * a4 * c34))
    m24 = i4 + m4 * (x4 * (2 * a4 + a2 * c34 + a3 * c4) - y4 * (a2 * s34 + a3 * s4)
                     + a4 ** 2 + a3 * a4 * c4 + a2 * a4 * c34)
    m33 = (i3 + i4 + m3 * (x3 * (2 * a3) + a3 ** 2)
           + m4 * (x4 * (2 * a4 + 2 * a3 * c4) - y4 * (2 * a3 * s4) + a3 ** 2 + a4 ** 2 + 2 * a3 * a4 * c4))
    m34 = i4 + m4 * (x4 * (2 * a4 + a3 * c4) - y4 * (a3 * s4) + a4 ** 2 + a3 * a4 * c4)
    m44 = np.broadcast_to(i4 + m4 * (x4 * (2 * a4) + a4 ** 2), batch)
    rows = [[m22, m23, m24], [m23, m33, m34], [m24, m34, m44]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _pqr(pp: PaperParameters, theta):
    """The three expressions the printed H is made of, each shape (...,).

    P = -½ ∂M22/∂θ3, Q = -½ ∂M22/∂θ4, R = -½ ∂M33/∂θ4 (as printed in H).
    """
    return _pqr_of(pp, _trig(theta))


def _pqr_of(pp: PaperParameters, t):
    """P, Q, R of :func:`_pqr` from the cos and sin ``t`` of :func:`_trig`."""
    (a2, a3, a4), (_, m3, m4) = pp.length, pp.mass
    (_, x3, x4), (_, y3, y4) = pp.x_bar, pp.y_bar
    c3, s3 = t["3"]
    c4, s4 = t["4"]
    c34, s34 = t["34"]
    p = (m3 * x3 * (a2 * s3) + m3 * y3 * (a2 * c3) + m3 * (a2 * a3 * s3) + m4 * x4 * (a2 * s34)
         + m4 * y4 * (a2 * c34) + m4 * (a2 * a3 * s3 + a2 * a4 * s34))
    q = (m4 * x4 * (a2 * s34 + a3 * s4) + m4 * y4 * (a2 * c34 + a3 * c4)
         + m4 * (a3 * a4 * s4 + a2 * a4 * s34))
    r = m4 * x4 * (a3 * s4) + m4 * y4 * (a3 * c4) + m4 * (a3 * a4 * s4)
    return p, q, r


def h_matrix_3(pp: PaperParameters, theta, theta_dot) -> np.ndarray:
    """H(θ, θ̇) of section VIII-F as printed, shape (..., 3, 3)."""
    theta, theta_dot = np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)
    p, q, r = _pqr(pp, theta)
    rows = _h_rows(p, q, r, theta_dot[..., 0], theta_dot[..., 1], theta_dot[..., 2])
    return np.stack([np.stack(np.broadcast_arrays(*row), axis=-1) for row in rows], axis=-2)


def _h_rows(p, q, r, d2, d3, d4):
    """The entries of H as printed, from P, Q, R and θ̇ = (d2, d3, d4): three rows of three."""
    zero = np.zeros(np.broadcast_shapes(np.shape(p), np.shape(d2)))
    return [[-p * d3 - q * d4, -p * d2 - p * d3 - q * d4, -q * d2 - q * d3 - q * d4],
            [p * d2 - r * d4, zero - r * d4, -r * d2 - r * d3 - r * d4],
            [q * d2 + r * d3, r * d2 + r * d3, zero]]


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

    This is -dV/dθ (see misprint 2 of the module docstring).
    """
    return _printed_gravity_of(pp, _trig(np.asarray(theta, dtype=float)))


def _printed_gravity_of(pp: PaperParameters, t) -> np.ndarray:
    """G as printed, from the cos and sin ``t`` of :func:`_trig`, shape (..., 3)."""
    (a2, a3, a4), (m2, m3, m4), g = pp.length, pp.mass, pp.g
    (x2, x3, x4), (y2, y3, y4) = pp.x_bar, pp.y_bar
    c2, s2 = t["2"]
    c23, s23 = t["23"]
    c234, s234 = t["234"]
    g4 = -(m4 * g * (c234 * x4 - s234 * y4 + a4 * c234))
    g3 = -(m3 * g * (c23 * x3 - s23 * y3 + a3 * c23)
           + m4 * g * (c234 * x4 - s234 * y4 + a3 * c23 + a4 * c234))
    g2 = -(m2 * g * (c2 * x2 - s2 * y2 + a2 * c2)
           + m3 * g * (c23 * x3 - s23 * y3 + a2 * c2 + a3 * c23)
           + m4 * g * (c234 * x4 - s234 * y4 + a2 * c2 + a3 * c23 + a4 * c234))
    return np.stack([g2, g3, g4], axis=-1)


def gravity_3(pp: PaperParameters, theta) -> np.ndarray:
    """The physical gravity torques dV/dθ, shape (..., 3), N·m (the printed G, sign corrected)."""
    return -printed_gravity_3(pp, theta)


def tip_jacobian(pp: PaperParameters, theta) -> np.ndarray:
    """Planar Jacobian of the teeth, rows (forward, up), shape (..., 2, 3), m.

    The teeth sit at Σ_k a_k (cos θ_2..k, sin θ_2..k) from joint 2.
    """
    theta = np.asarray(theta, dtype=float)
    phi = np.cumsum(theta, axis=-1)  # θ2, θ23, θ234
    return _tip_jacobian_of(pp, np.cos(phi), np.sin(phi))


def _tip_jacobian_of(pp: PaperParameters, cos_phi, sin_phi) -> np.ndarray:
    """:func:`tip_jacobian` from cos and sin of (θ2, θ23, θ234), each shape (..., 3)."""
    seg_x, seg_y = pp.length * cos_phi, pp.length * sin_phi
    tail_x = np.flip(np.cumsum(np.flip(seg_x, -1), -1), -1)  # Σ_{k>=j} a_k cos θ_2..k
    tail_y = np.flip(np.cumsum(np.flip(seg_y, -1), -1), -1)
    return np.stack([-tail_y, tail_x], axis=-2)


def boom_plane_force(chain, q, tip_force) -> np.ndarray:
    """(F_forward, F_up) of a world force in the boom plane at swing angle q[..., 0], shape (..., 2), N."""
    q = np.asarray(q, dtype=float)
    force = np.asarray(tip_force, dtype=float)
    psi = q[..., 0]
    forward = np.cos(psi) * force[..., 0] + np.sin(psi) * force[..., 1]
    return np.stack([forward, force[..., 2]], axis=-1)


def load_torque_3(pp: PaperParameters, theta, force_plane) -> np.ndarray:
    """-Jᵀ F for a force (forward, up) at the teeth, shape (..., 3), N·m."""
    return -np.einsum("...ij,...i->...j", tip_jacobian(pp, theta), force_plane)


# --------------------------------------------------------------------------
# The batched path: the printed expressions as fixed combinations of their trig terms

# Each printed entry of M, and P, Q, R (hence H), is a fixed combination of the
# "relative" terms 1, cos θ3, cos θ4, cos θ34, sin θ3, sin θ4, sin θ34; each
# entry of G and of the teeth Jacobian one of the "absolute" terms 1, cos θ2,
# cos θ23, cos θ234, sin θ2, sin θ23, sin θ234 (the coefficients are sums of
# products of a_i, m_i, x̄_i, ȳ_i, Izz_i, g).  :class:`_ClosedForm` reads the
# coefficients off the printed functions above, by evaluating them with one
# term at 1 and the others at 0, and checks them on random angles; the
# compiled loop of ``_paper_kernel.c`` applies them to all states, one pass
# over the states with nothing in memory between the steps of a state.
RELATIVE = ("3", "4", "34")
ABSOLUTE = ("2", "23", "234")
CHUNK = 4096  # states per call of the compiled loop (a chunk's tan(q/2) stays in cache)


def _terms_basis(keys):
    """``t`` of :func:`_trig` for 7 samples: all 0 in sample 0; sample 1 + k: term k of (cos..., sin...) at 1."""
    t = {}
    for k, key in enumerate(keys):
        cos, sin = np.zeros(7), np.zeros(7)
        cos[1 + k] = sin[1 + len(keys) + k] = 1.0
        t[key] = (cos, sin)
    return t


def _terms(t, keys):
    """(1, cos..., sin...) of the angles ``keys``, shape (7, ...)."""
    cos = [t[k][0] for k in keys]
    return np.stack([np.ones_like(cos[0])] + cos + [t[k][1] for k in keys])


def _coefficients(values):
    """Coefficients (rows, 7) of affine expressions from their values (rows, 7) on :func:`_terms_basis`."""
    out = values - values[:, :1]
    out[:, 0] = values[:, 0]
    return out


def _h_times_velocity(pqr, d):
    """H θ̇ as printed, for P, Q, R = ``pqr`` and θ̇ = ``d`` (3,)."""
    rows = _h_rows(*pqr, *d)
    return np.array([sum(h * x for h, x in zip(row, d)) for row in rows])


def _quadratic_map(f):
    """C, shape (3, 6), with f(d) = C @ (d2², d3², d4², d2 d3, d3 d4, d4 d2) for a quadratic f."""
    e = np.eye(3)
    columns = [f(e[k]) for k in range(3)]
    columns += [f(e[a] + e[b]) - f(e[a]) - f(e[b]) for a, b in ((0, 1), (1, 2), (2, 0))]
    return np.stack(columns, axis=1)


class _ClosedForm:
    """The printed expressions of one chain as coefficients of their trig terms.

    ``relative`` (12, 7): the columns of M (rows 3j .. 3j+2: M[:, j]), then
    P, Q, R, on the relative terms; ``gravity`` (3, 7): dV/dθ2..4 (the
    printed G, sign corrected) and ``jacobian`` (6, 7): the teeth Jacobian's
    forward row then its up row, on the absolute terms; ``velocity`` (9, 6):
    row 3f + i, times the velocity products, is the part of (H θ̇)_i that
    multiplies (P, Q, R)_f; ``load`` (3, 21): row i is G_i, then -Jᵀ's
    forward and up rows of joint i, for the compiled loop (``tau_i = load[i] ·
    (b, b F_forward, b F_up)``, b the absolute terms); ``load_without_gravity``
    the same with G at 0.
    """

    def __init__(self, chain):
        pp = self.pp = paper_parameters(chain)
        relative = _terms_basis(RELATIVE)
        m = _mass_matrix_of(pp, relative, (7,))                          # (7, 3, 3)
        self.relative = _coefficients(np.vstack([m.transpose(2, 1, 0).reshape(9, 7),
                                                 np.stack(_pqr_of(pp, relative))]))
        absolute = _terms_basis(ABSOLUTE)
        cos_phi, sin_phi = (np.stack([absolute[k][i] for k in ABSOLUTE], axis=-1) for i in (0, 1))
        self.gravity = _coefficients(-_printed_gravity_of(pp, absolute).T)
        self.jacobian = _coefficients(_tip_jacobian_of(pp, cos_phi, sin_phi).reshape(7, 6).T)
        self.velocity = np.vstack([_quadratic_map(lambda d: _h_times_velocity(f, d)) for f in np.eye(3)])
        self._check()
        # C order: the compiled loop reads them as plain arrays
        self.load = np.ascontiguousarray(np.hstack([self.gravity, -self.jacobian[:3], -self.jacobian[3:]]))
        self.load_without_gravity = self.load.copy()
        self.load_without_gravity[:, :7] = 0.0

    def _check(self):
        """The coefficients reproduce the printed functions on random angles (else they are not affine)."""
        rng = np.random.default_rng(0)
        theta, theta_dot = rng.uniform(-4.0, 4.0, (5, 3)), rng.uniform(-1.0, 1.0, (5, 3))
        t = _trig(theta)
        m_columns, pqr = np.split(self.relative @ _terms(t, RELATIVE), [9])
        absolute = _terms(t, ABSOLUTE)
        h = (self.velocity @ _velocity_products(theta_dot.T)).reshape(3, 3, -1)
        pairs = [(m_columns, mass_matrix_3(self.pp, theta).transpose(2, 1, 0).reshape(9, -1)),
                 (pqr, np.stack(_pqr(self.pp, theta))),
                 (self.gravity @ absolute, gravity_3(self.pp, theta).T),
                 (self.jacobian @ absolute, tip_jacobian(self.pp, theta).reshape(-1, 6).T),
                 ((h * pqr[:, None]).sum(axis=0), velocity_term_3(self.pp, theta, theta_dot).T)]
        for ours, direct in pairs:
            if not np.allclose(ours, direct, rtol=1e-12, atol=1e-12 * np.max(np.abs(direct))):
                raise ValueError("the printed expressions are not affine in their trig terms")


def _velocity_products(d):
    """(d2², d3², d4², d2 d3, d3 d4, d4 d2) of rows d (3, N), shape (6, N): the order of the compiled loop."""
    d2, d3, d4 = d
    return np.stack([d2 * d2, d3 * d3, d4 * d4, d2 * d3, d3 * d4, d4 * d2])


@functools.lru_cache(maxsize=8)
def _closed_form(chain) -> _ClosedForm:
    """The chain's constants, built on first use (chains are immutable, hashed by identity)."""
    return _ClosedForm(chain)


def _states(x, width):
    """x as C-contiguous float64 rows of ``width`` values, shape (N, width), for the compiled loop."""
    return np.ascontiguousarray(np.asarray(x, dtype=float).reshape(-1, width))


def _half_tangents(qs):
    """(states, tan(q/2)) of qs (N, 4), CHUNK states at a time (slices, arrays (m, 4))."""
    for start in range(0, qs.shape[0], CHUNK):
        part = slice(start, min(qs.shape[0], start + CHUNK))
        yield part, np.tan(np.multiply(qs[part], 0.5))


def _batched(chain, q, v=None, a=None, force=None, gravity=True):
    """M a + H θ̇ + G - Jᵀ F with the swing at rest, shape (B..., 4), swing 0, by the compiled loop.

    q, v, a (B..., 4) and force (B..., 3), each already of one batch shape;
    ``v``, ``a``, ``force`` None leave their terms out (zeros go in),
    ``gravity=False`` leaves out G.
    """
    cf = _closed_form(chain)
    load = cf.load if gravity else cf.load_without_gravity
    q = np.asarray(q, dtype=float)
    qs = _states(q, 4)
    n = qs.shape[0]
    # a term left out gets one chunk of zeros, min(n, CHUNK) rows, sliced for every chunk
    inputs = [np.zeros((min(n, CHUNK), width)) if x is None else _states(x, width)
              for x, width in ((v, 4), (a, 4), (force, 3))]
    out = np.empty((n, 4))
    for part, half_tan in _half_tangents(qs):
        m = part.stop - part.start
        chunk = [x[part] if x.shape[0] == n else x[:m] for x in inputs]
        _paper_kernel.tau(half_tan, *chunk, cf.relative, load, cf.velocity, out[part])
    return out.reshape(q.shape[:-1] + (4,))


# --------------------------------------------------------------------------
# The backend protocol (4 DOF, swing first)


def _embed_vector(x3: np.ndarray) -> np.ndarray:
    out = np.zeros(x3.shape[:-1] + (4,))
    out[..., 1:] = x3
    return out


def mass_matrix(chain, q):
    """M(q), shape (B..., 4, 4): the printed 3x3 M, swing row and column 0, by the compiled loop."""
    cf = _closed_form(chain)
    q = np.asarray(q, dtype=float)
    qs = _states(q, 4)
    out = np.empty((qs.shape[0], 4, 4))
    for part, half_tan in _half_tangents(qs):
        _paper_kernel.mass_matrix(half_tan, cf.relative, out[part])
    return out.reshape(q.shape[:-1] + (4, 4))


def gravity(chain, q):
    """dV/dq, shape (B..., 4), swing 0 (the printed G with its sign corrected)."""
    return _batched(chain, q)


def velocity_term(chain, q, v):
    """H(θ, θ̇) θ̇ with θ̇ = v[..., 1:], shape (B..., 4), swing 0 (v[..., 0] ignored)."""
    return _batched(chain, q, v, gravity=False)


def inverse_dynamics(chain, q, v, a, tip_force=None):
    """M a + H θ̇ + G - Jᵀ F with the swing at rest, shape (B..., 4), swing 0.

    The tip force enters as -Jᵀ F (eq. 14 switched off), its out-of-plane
    component ignored (it gives no torque on joints 2-4).
    """
    return _batched(chain, q, v, a, tip_force)


def inverse_dynamics_eq14(chain, q, v, a, load: SoilLoad, printed_gravity: bool = False,
                          printed_velocity_vector: bool = False):
    """Eq. (43) with the load vector of eq. (14) as printed, shape (..., 4), swing 0.

    ``printed_gravity`` uses G as printed (g = +|g|, i.e. -dV/dθ) instead of
    dV/dθ; ``printed_velocity_vector`` multiplies H by (θ̇2, θ̇3, θ̇2).
    """
    terms = printed_terms(chain, q, v, a, load, printed_velocity_vector)
    g = terms["G_printed"] if printed_gravity else terms["G"]
    return _embed_vector(terms["M_a"] + terms["H_v"] + g + terms["load_eq14"])


def printed_terms(chain, q, v, a, load: SoilLoad = None,
                  printed_velocity_vector: bool = False) -> dict:
    """The terms of eq. (43) for joints 2-4, each shape (..., 3), N·m.

    Keys: ``M_a``, ``H_v`` (H θ̇; with ``printed_velocity_vector`` the printed
    (θ̇2, θ̇3, θ̇2)), ``G`` (dV/dθ), ``G_printed`` (as printed, g = +|g|) and,
    with a load, ``load_eq14`` (eq. 14 as printed) and ``load_jtf``
    (-Jᵀ F of the same soil force).
    """
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    pp = paper_parameters(chain)
    theta = q[..., 1:]
    out = {"M_a": np.einsum("...ij,...j->...i", mass_matrix_3(pp, theta), a[..., 1:]),
           "H_v": velocity_term_3(pp, theta, v[..., 1:], printed_velocity_vector),
           "G": gravity_3(pp, theta), "G_printed": printed_gravity_3(pp, theta)}
    if load is not None:
        out["load_eq14"] = paper_load_vector(theta, tuple(pp.length), load)
        force = boom_plane_force(chain, q, soil_force_at(chain, q, load))
        out["load_jtf"] = load_torque_3(pp, theta, force)
    return out
