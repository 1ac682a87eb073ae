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
checked on random angles) and applied to all states with BLAS products
(:class:`_ClosedForm`).  The printed functions stay the only statement of
the formulas; the audit and :func:`printed_terms` call them directly.

Departures from the print, and how they are resolved
----------------------------------------------------
Checked term by term against the trace formulation by
:mod:`backhoe.symbolic`:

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
   the moment arm of its own link (see :mod:`backhoe.audit`).  It is kept as
   printed in :func:`inverse_dynamics_eq14`, not used by the backend.
8. **Table I**: λ = θ234 - 3π - ρ evaluates to 54.65° from the tabulated
   angles, printed 54.63° (rounding of the inputs).

Apart from these, the printed M and H are identical to the trace
formulation term by term, and the printed G is its exact negative
(:func:`backhoe.symbolic.check`, tested when sympy is installed).
"""

from __future__ import annotations

import functools

from dataclasses import dataclass

import numpy as np

from ..soil import SoilLoad, paper_load_vector, soil_force_at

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
# backend applies them to all states with one BLAS product per group.
RELATIVE = ("3", "4", "34")
ABSOLUTE = ("2", "23", "234")
CHUNK = 8192  # states per pass (the work arrays of a pass stay in cache)


def cos_sin(q, out_cos=None, out_sin=None):
    """cos q and sin q, from t = tan(q/2): cos = (1 - t²)/(1 + t²), sin = 2t/(1 + t²).

    numpy evaluates ``tan`` with SIMD code and ``sin``, ``cos`` one element at
    a time (about 1.5 against 5-15 ns per angle here); the result is within
    3e-16 of ``np.cos``, ``np.sin``.
    """
    t = np.tan(0.5 * q)
    u = t * t
    u += 1.0
    np.divide(2.0, u, out=u)
    out_cos = np.subtract(u, 1.0, out=out_cos)
    out_sin = np.multiply(t, u, out=out_sin)
    return out_cos, out_sin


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
    multiplies (P, Q, R)_f; ``pass_coefficients``: the same, arranged for
    :func:`_pass` (:func:`_pass_coefficients`).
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
        self.pass_coefficients = _pass_coefficients(self)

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


def _velocity_products(d, out=None):
    """(d2², d3², d4², d2 d3, d3 d4, d4 d2) of rows d (3, N), shape (6, N)."""
    out = np.empty((6,) + d.shape[1:]) if out is None else out
    np.multiply(d, d, out=out[0:3])
    np.multiply(d[0:2], d[1:3], out=out[3:5])
    np.multiply(d[2], d[0], out=out[5])
    return out


@functools.lru_cache(maxsize=8)
def _closed_form(chain) -> _ClosedForm:
    """The chain's constants, built on first use (chains are immutable, hashed by identity)."""
    return _ClosedForm(chain)


# The work of one pass lives in preallocated buffers (:class:`_Work`), so that
# a pass allocates nothing.  The terms of a pass sit in one array of rows
# (``_Work.terms``), in the order ``TERM_ROWS``: the swing's cos and sin, the
# relative terms (rows 2-8), the absolute ones (rows 8-14), then the force
# features (an absolute term times F_forward or F_up), each block one operand
# of a BLAS product: G - Jᵀ F is one product over rows 8 onwards.
TERM_ROWS = ("cs", "ss", "c3", "c4", "s3", "s4", "c34", "s34", "1", "c2", "s2", "c23", "s23", "c234", "s234")
_RELATIVE_ROWS = slice(2, 9)
_ABSOLUTE_ROWS = slice(8, 15)


def _columns_in_rows(coefficients, keys, rows):
    """Coefficients on (1, cos keys..., sin keys...) rearranged onto the term rows ``rows`` (0 elsewhere)."""
    names = ["1"] + [f"c{k}" for k in keys] + [f"s{k}" for k in keys]
    out = np.zeros((coefficients.shape[0], len(rows)))
    for column, name in enumerate(names):
        out[:, rows.index(name)] = coefficients[:, column]
    return out


@dataclass(frozen=True)
class _PassCoefficients:
    """The coefficients of :func:`_pass`, read off a :class:`_ClosedForm` (:func:`_pass_coefficients`).

    ``relative`` (12, 7): M[:, 0..2], P, Q, R on the relative term rows.
    ``features``: (term row, component) pairs, component 0 for F_forward and
    1 for F_up, the products of an absolute term and a force component that
    -Jᵀ F is made of; ``load`` (3, 7 + len(features)): G on the absolute
    term rows, then -Jᵀ F on the features; ``unloaded`` the same without
    the features, ``load_only`` without G.  H θ̇ as ``combinations`` (k, 6),
    the distinct rows (up to sign) of ``cf.velocity``, and
    ``velocity_terms``, tuples (i, f, j, sign): (H θ̇)_i has
    sign · (P, Q, R)_f · (combinations @ products)_j.
    """

    relative: np.ndarray
    features: tuple
    load: np.ndarray
    unloaded: np.ndarray
    load_only: np.ndarray
    combinations: np.ndarray
    velocity_terms: tuple


def _pass_coefficients(cf: _ClosedForm) -> _PassCoefficients:
    """:class:`_PassCoefficients` of ``cf``."""
    relative = _columns_in_rows(cf.relative, RELATIVE, TERM_ROWS[_RELATIVE_ROWS])
    gravity = _columns_in_rows(cf.gravity, ABSOLUTE, TERM_ROWS[_ABSOLUTE_ROWS])
    jacobian = _columns_in_rows(cf.jacobian, ABSOLUTE, TERM_ROWS[_ABSOLUTE_ROWS]).reshape(2, 3, -1)
    features, columns = [], []
    for component in range(2):                          # -Jᵀ F = -sum J[component] F[component]
        for r in range(jacobian.shape[2]):
            if jacobian[component, :, r].any():
                features.append((_ABSOLUTE_ROWS.start + r, component))
                columns.append(-jacobian[component, :, r])
    load_part = np.stack(columns, axis=1)
    combinations, velocity_terms = [], []
    for f in range(3):
        for i in range(3):
            row = cf.velocity[3 * f + i]
            if not row.any():
                continue
            for j, combination in enumerate(combinations):
                if np.array_equal(row, combination) or np.array_equal(row, -combination):
                    velocity_terms.append((i, f, j, 1.0 if np.array_equal(row, combination) else -1.0))
                    break
            else:
                velocity_terms.append((i, f, len(combinations), 1.0))
                combinations.append(row)
    return _PassCoefficients(relative, tuple(features), np.hstack([gravity, load_part]), gravity,
                             np.hstack([np.zeros_like(gravity), load_part]),
                             np.array(combinations).reshape(-1, 6), tuple(velocity_terms))


class _Work:
    """The buffers of passes of ``n`` states for coefficients ``c`` (:class:`_PassCoefficients`)."""

    def __init__(self, n, c: _PassCoefficients):
        self.half = np.empty((4, n))        # q / 2, then tan(q / 2)
        self.scale = np.empty((4, n))       # 2 / (1 + tan²(q / 2))
        self.terms = np.empty((len(TERM_ROWS) + len(c.features), n))
        self.terms[TERM_ROWS.index("1")] = 1.0
        self.row = np.empty(n)
        self.m_pqr = np.empty((12, n))      # M[:, 0], M[:, 1], M[:, 2], P, Q, R
        self.products = np.empty((6, n))    # the velocity products
        self.combinations = np.empty((len(c.combinations), n))
        self.tau = np.empty((3, n))
        self.input = np.empty((3, n))       # θ̇ or θ̈ as rows


def _fill_terms(w: _Work, q):
    """The term rows of ``w`` for angles q (N, 4) (any strides): cos, sin by :func:`cos_sin`'s formula."""
    half, scale, t = w.half, w.scale, w.terms
    np.multiply(q.T, 0.5, out=half)                                  # rows swing, θ2, θ3, θ4
    np.tan(half, out=half)
    np.multiply(half, half, out=scale)
    scale += 1.0
    np.divide(2.0, scale, out=scale)
    np.subtract(scale[2:4], 1.0, out=t[2:4])                          # c3, c4
    np.multiply(half[2:4], scale[2:4], out=t[4:6])                    # s3, s4
    np.subtract(scale[1::-1], 1.0, out=t[9::-9])                      # c2, c(swing)
    np.multiply(half[1::-1], scale[1::-1], out=t[10::-9])             # s2, s(swing)
    c3, c4, s3, s4, c2, s2 = t[2], t[3], t[4], t[5], t[9], t[10]
    row = w.row
    # cos and sin of θ34, θ23, θ234 by the addition formulas
    for (ca, sa), (cb, sb), (c, s) in (((c3, s3), (c4, s4), (t[6], t[7])),
                                       ((c2, s2), (c3, s3), (t[11], t[12])),
                                       ((t[11], t[12]), (c4, s4), (t[13], t[14]))):
        np.multiply(ca, cb, out=c)
        c -= np.multiply(sa, sb, out=row)
        np.multiply(sa, cb, out=s)
        s += np.multiply(ca, sb, out=row)


def _pass(c: _PassCoefficients, w: _Work, q, v=None, a=None, force=None, gravity=True):
    """M a + H θ̇ + G - Jᵀ F for joints 2-4 on one pass: q (N, 4), θ̇, θ̈ (N, 3), force (N, 3), any strides.

    Rows (3, N), in a buffer of ``w``.  ``v``, ``a``, ``force`` may be None
    (terms left out); ``gravity=False`` leaves out G.  G - Jᵀ F is one
    product over the absolute terms and the force features, M a is summed
    as M[:, j] θ̈_j, H θ̇ as its terms (P, Q, R)_f times combinations of the
    velocity products.
    """
    N = q.shape[0]
    _fill_terms(w, q)
    t, tau = w.terms, w.tau
    if force is not None:                              # the features, F in the boom plane
        forward = np.multiply(t[0], force[:, 0], out=w.input[0])
        forward += np.multiply(t[1], force[:, 1], out=w.row)
        for k, (r, component) in enumerate(c.features):
            np.multiply(t[r], forward if component == 0 else force[:, 2], out=t[len(TERM_ROWS) + k])
        np.matmul(c.load if gravity else c.load_only, t[_ABSOLUTE_ROWS.start:], out=tau)
    elif gravity:
        np.matmul(c.unloaded, t[_ABSOLUTE_ROWS], out=tau)
    else:
        tau[...] = 0.0
    if a is None and v is None:
        return tau
    np.matmul(c.relative, t[_RELATIVE_ROWS], out=w.m_pqr)
    if a is not None:                                  # M a = sum_j M[:, j] θ̈_j
        m_a = w.m_pqr[:9].reshape(3, 3, N)
        np.copyto(w.input, a.T)                        # as rows: contiguous operands are faster
        m_a *= w.input[:, None]
        tau += m_a[0]
        tau += m_a[1]
        tau += m_a[2]
    if v is not None:                                  # H θ̇ = sum of sign (P, Q, R)_f combination_j
        np.copyto(w.input, v.T)
        np.matmul(c.combinations, _velocity_products(w.input, out=w.products), out=w.combinations)
        pqr, row = w.m_pqr[9:12], w.row
        for i, f, j, sign in c.velocity_terms:
            np.multiply(pqr[f], w.combinations[j], out=row)
            if sign > 0:
                tau[i] += row
            else:
                tau[i] -= row
    return tau


def _batched(chain, arrays, **options):
    """tau (B..., 4) of :func:`_pass` over batches: arrays q, v, a, force (B..., k) or None."""
    cf = _closed_form(chain)
    coefficients = cf.pass_coefficients
    q = np.asarray(arrays[0], dtype=float)
    batch = q.shape[:-1]
    flat = [None if x is None else np.asarray(x, dtype=float).reshape(-1, x.shape[-1]) for x in arrays]
    n = flat[0].shape[0]
    out = np.empty((n, 4))
    out[:, 0] = 0.0
    work = _Work(min(CHUNK, n), coefficients)
    for start in range(0, n, CHUNK):
        part = slice(start, start + CHUNK)
        if n - start < CHUNK and start > 0:
            work = _Work(n - start, coefficients)
        # all of q, the last three of v and a (the swing is at rest), the force
        rows = [None if x is None else (x[part, 1:] if k in (1, 2) else x[part]) for k, x in enumerate(flat)]
        out[part, 1:] = _pass(coefficients, work, *rows, **options).T
    return out.reshape(batch + (4,))


# --------------------------------------------------------------------------
# The backend protocol (4 DOF, swing first)


def _embed_vector(x3: np.ndarray) -> np.ndarray:
    out = np.zeros(x3.shape[:-1] + (4,))
    out[..., 1:] = x3
    return out


def mass_matrix(chain, q):
    """M(q), shape (B..., 4, 4): the printed 3x3 M, swing row and column 0."""
    cf = _closed_form(chain)
    coefficients = cf.pass_coefficients
    relative = coefficients.relative[:9]
    q = np.asarray(q, dtype=float)
    qs = q.reshape(-1, 4)
    n = qs.shape[0]
    out = np.zeros((n, 4, 4))
    work = _Work(min(CHUNK, n), coefficients)
    for start in range(0, n, CHUNK):
        part = slice(start, start + CHUNK)
        if n - start < CHUNK and start > 0:
            work = _Work(n - start, coefficients)
        _fill_terms(work, qs[part])
        columns = relative @ work.terms[_RELATIVE_ROWS]                # M[:, j], j = 0..2
        out[part, 1:, 1:] = columns.reshape(3, 3, -1).transpose(2, 1, 0)
    return out.reshape(q.shape[:-1] + (4, 4))


def gravity(chain, q):
    """dV/dq, shape (B..., 4), swing 0 (the printed G with its sign corrected)."""
    return _batched(chain, [q])


def velocity_term(chain, q, v):
    """H(θ, θ̇) θ̇ with θ̇ = v[..., 1:], shape (B..., 4), swing 0 (v[..., 0] ignored)."""
    return _batched(chain, [q, v], gravity=False)


def inverse_dynamics(chain, q, v, a, tip_force=None):
    """M a + H θ̇ + G - Jᵀ F with the swing at rest, shape (B..., 4), swing 0.

    The tip force enters as -Jᵀ F (eq. 14 switched off), its out-of-plane
    component ignored (it gives no torque on joints 2-4).
    """
    return _batched(chain, [q, v, a, tip_force])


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
