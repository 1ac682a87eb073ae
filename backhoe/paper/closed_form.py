"""The closed form printed in section VIII-F of Patel & Prajapati (2014), written once.

The paper's planar model of boom, arm and bucket (joints 2, 3, 4; the swing
is excluded)::

    tau = M(theta) theta_dd + H(theta, theta_d) theta_d + G(theta) + F_load   (43)

This module is the only transcription of the printed entries of M, of P, Q,
R (the three bracketed expressions the printed H is made of), of G, and of
the planar Jacobian of the teeth.  Each function takes

* ``pp``, the parameters in the paper's convention
  (:class:`backhoe.paper.parameters.PaperParameters`: ``length``, ``mass``,
  ``x_bar``, ``y_bar``, ``izz`` each a sequence (a2, a3, a4)-like of three,
  and ``g``), as numbers or as sympy symbols;
* ``trig``, a mapping from an angle name to its ``(cos, sin)``: the names
  are ``"2"``, ``"3"``, ``"4"``, ``"23"``, ``"34"``, ``"234"``
  (θ2, θ3, θ4, θ2 + θ3, θ3 + θ4, θ2 + θ3 + θ4), as numbers, numpy arrays
  or sympy expressions, supplied by the caller (:data:`ANGLES`).

and uses only ``+``, ``-`` and ``*`` on them, so that numpy
(:mod:`backhoe.paper.printed`), the coefficient tables of method ``paper``
(:mod:`backhoe.paper.coefficients`) and sympy (:mod:`backhoe.paper.symbolic`,
which proves the entries against the trace formulation) evaluate the very
same expressions.

Departures from the print, and how they are resolved
----------------------------------------------------
Checked term by term against the trace formulation by
:mod:`backhoe.paper.symbolic`:

1. **Joint velocity vector (section VIII-F)** printed as
   (θ̇2, θ̇3, θ̇2); it is (θ̇2, θ̇3, θ̇4).  We use (θ̇2, θ̇3, θ̇4);
   :func:`backhoe.paper.printed.velocity_term_3` with
   ``printed_velocity_vector=True`` gives the printed variant (the audit
   reports it).
2. **Gravity sign (eq. 13, section VIII-D/F).**  Eq. (13) drops the minus
   sign that follows from eq. (8) (G_i = dP_E/dθ_i = -Σ m_p gᵀ d_pi r̄_p),
   and the printed G_2..G_4 carry a leading minus with the scalar g; with
   g = +9.81 as in Table I they give -dV/dθ, i.e. gravity pointing up
   (right only if g is read as the y component, -9.81).  Method ``paper``
   uses dV/dθ; :func:`printed_gravity` is the printed expression with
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
   the moment arm of its own link (see :mod:`backhoe.reports.audit_data`).  It is
   kept as printed in :func:`backhoe.paper.eq14.paper_load_vector`, not used
   by method ``paper``.
8. **Table I**: λ = θ234 - 3π - ρ evaluates to 54.65° from the tabulated
   angles, printed 54.63° (rounding of the inputs).

Apart from these, the printed M and H are identical to the trace
formulation term by term, and the printed G is its exact negative
(:func:`backhoe.paper.symbolic.check`, tested when sympy is installed).

The teeth Jacobian is not printed in the paper; it is the derivative of the
teeth position Σ_k a_k (cos θ_2..k, sin θ_2..k) from joint 2, checked
symbolically against the DH chain of :mod:`backhoe.paper.symbolic`.
"""

from __future__ import annotations

# The angles whose cos and sin the expressions use (keys of ``trig``).
ANGLES = ("2", "3", "4", "23", "34", "234")


def mass_matrix_entries(pp, trig) -> tuple:
    """(M22, M23, M24, M33, M34, M44) as printed, kg·m² (M is symmetric)."""
    (a2, a3, a4), (m2, m3, m4) = pp.length, pp.mass
    (x2, x3, x4), (_, y3, y4), (i2, i3, i4) = pp.x_bar, pp.y_bar, pp.izz
    c3, s3 = trig["3"]
    c4, s4 = trig["4"]
    c34, s34 = trig["34"]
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
    m44 = i4 + m4 * (x4 * (2 * a4) + a4 ** 2)
    return m22, m23, m24, m33, m34, m44


def mass_matrix_rows(pp, trig) -> list:
    """M as printed, three rows of three entries, kg·m²."""
    m22, m23, m24, m33, m34, m44 = mass_matrix_entries(pp, trig)
    return [[m22, m23, m24], [m23, m33, m34], [m24, m34, m44]]


def pqr(pp, trig) -> tuple:
    """(P, Q, R), the bracketed expressions the printed H repeats, kg·m².

    P = -½ ∂M22/∂θ3, Q = -½ ∂M22/∂θ4, R = -½ ∂M33/∂θ4 (as printed in H;
    misprint 5 of the module docstring resolved in P).
    """
    (a2, a3, a4), (_, m3, m4) = pp.length, pp.mass
    (_, x3, x4), (_, y3, y4) = pp.x_bar, pp.y_bar
    c3, s3 = trig["3"]
    c4, s4 = trig["4"]
    c34, s34 = trig["34"]
    p = (m3 * x3 * (a2 * s3) + m3 * y3 * (a2 * c3) + m3 * (a2 * a3 * s3) + m4 * x4 * (a2 * s34)
         + m4 * y4 * (a2 * c34) + m4 * (a2 * a3 * s3 + a2 * a4 * s34))
    q = (m4 * x4 * (a2 * s34 + a3 * s4) + m4 * y4 * (a2 * c34 + a3 * c4)
         + m4 * (a3 * a4 * s4 + a2 * a4 * s34))
    r = m4 * x4 * (a3 * s4) + m4 * y4 * (a3 * c4) + m4 * (a3 * a4 * s4)
    return p, q, r


def h_matrix_rows(p, q, r, d2, d3, d4) -> list:
    """H as printed, three rows of three entries, from P, Q, R and θ̇ = (d2, d3, d4), kg·m²/s.

    Written as printed, zero coefficients included.
    """
    return [[0 * d2 - p * d3 - q * d4, -p * d2 - p * d3 - q * d4, -q * d2 - q * d3 - q * d4],
            [p * d2 + 0 * d3 - r * d4, 0 * d2 + 0 * d3 - r * d4, -r * d2 - r * d3 - r * d4],
            [q * d2 + r * d3 + 0 * d4, r * d2 + r * d3 + 0 * d4, 0 * d2 + 0 * d3 + 0 * d4]]


def printed_gravity(pp, trig) -> tuple:
    """(G2, G3, G4) as printed, with the scalar ``pp.g`` (Table I: +|g|), N·m.

    With g = +|g| this is -dV/dθ (misprint 2 of the module docstring).
    """
    (a2, a3, a4), (m2, m3, m4), g = pp.length, pp.mass, pp.g
    (x2, x3, x4), (y2, y3, y4) = pp.x_bar, pp.y_bar
    c2, s2 = trig["2"]
    c23, s23 = trig["23"]
    c234, s234 = trig["234"]
    g2 = -(m2 * g * (c2 * x2 - s2 * y2 + a2 * c2)
           + m3 * g * (c23 * x3 - s23 * y3 + a2 * c2 + a3 * c23)
           + m4 * g * (c234 * x4 - s234 * y4 + a2 * c2 + a3 * c23 + a4 * c234))
    g3 = -(m3 * g * (c23 * x3 - s23 * y3 + a3 * c23)
           + m4 * g * (c234 * x4 - s234 * y4 + a3 * c23 + a4 * c234))
    g4 = -(m4 * g * (c234 * x4 - s234 * y4 + a4 * c234))
    return g2, g3, g4


def teeth_position(pp, trig) -> tuple:
    """(forward, up) of the teeth from joint 2 in the boom plane, m."""
    a2, a3, a4 = pp.length
    c2, s2 = trig["2"]
    c23, s23 = trig["23"]
    c234, s234 = trig["234"]
    return a2 * c2 + a3 * c23 + a4 * c234, a2 * s2 + a3 * s23 + a4 * s234


def tip_jacobian_rows(pp, trig) -> list:
    """The teeth Jacobian ∂(forward, up)/∂(θ2, θ3, θ4): rows forward and up, m."""
    a2, a3, a4 = pp.length
    c2, s2 = trig["2"]
    c23, s23 = trig["23"]
    c234, s234 = trig["234"]
    forward = [-(a2 * s2 + a3 * s23 + a4 * s234), -(a3 * s23 + a4 * s234), -(a4 * s234)]
    up = [a2 * c2 + a3 * c23 + a4 * c234, a3 * c23 + a4 * c234, a4 * c234]
    return [forward, up]
