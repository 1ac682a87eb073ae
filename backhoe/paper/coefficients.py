"""The printed closed form of one chain as coefficient tables, and their numpy application.

Every printed entry of M, and P, Q, R (hence H), is a fixed combination of
the *relative* terms r = (1, cos θ3, cos θ4, cos θ34, sin θ3, sin θ4,
sin θ34); each entry of G and of the teeth Jacobian one of the *absolute*
terms b = (1, cos θ2, cos θ23, cos θ234, sin θ2, sin θ23, sin θ234) (the
coefficients are sums of products of a_i, m_i, x̄_i, ȳ_i, Izz_i, g).
:class:`Coefficients` reads them off the one transcription of the print
(:mod:`backhoe.paper.closed_form`), by evaluating it with one term at 1 and
the others at 0, and checks them on random angles.  Two paths apply the
same tables to a batch of states: the compiled loop of
``backhoe/dynamics/_paper_kernel.c`` and :func:`tau_numpy` /
:func:`mass_matrix_numpy` here (method ``paper`` uses the loop when it is
built, :mod:`backhoe.dynamics.paper`).  Neither holds a formula.
"""

from __future__ import annotations

import numpy as np

from backhoe.geometry import cos_sin
from backhoe.paper import closed_form, printed
from backhoe.paper.parameters import paper_parameters

RELATIVE = ("3", "4", "34")
ABSOLUTE = ("2", "23", "234")
N_TERMS = 7          # 1, then cos and sin of three angles
CHUNK = 4096         # states per pass (a chunk's work arrays stay in cache)


def _terms_basis(keys) -> dict:
    """``trig`` for 7 samples: all terms 0 in sample 0; in sample 1 + k term k of (cos..., sin...) is 1."""
    out = {}
    for k, key in enumerate(keys):
        cos, sin = np.zeros(N_TERMS), np.zeros(N_TERMS)
        cos[1 + k] = sin[1 + len(keys) + k] = 1.0
        out[key] = (cos, sin)
    return out


def terms(trig: dict, keys) -> np.ndarray:
    """(1, cos..., sin...) of the angles ``keys`` from ``trig``, shape (7, ...)."""
    cos = [trig[k][0] for k in keys]
    return np.stack([np.ones_like(cos[0])] + cos + [trig[k][1] for k in keys])


def _coefficients(values: np.ndarray) -> np.ndarray:
    """Coefficients (rows, 7) of affine expressions from their values (rows, 7) on :func:`_terms_basis`."""
    out = values - values[:, :1]
    out[:, 0] = values[:, 0]
    return out


def _h_times_velocity(pqr, d) -> np.ndarray:
    """H θ̇ as printed, for P, Q, R = ``pqr`` and θ̇ = ``d`` (3,)."""
    rows = closed_form.h_matrix_rows(*pqr, *d)
    return np.array([sum(h * x for h, x in zip(row, d)) for row in rows])


def _quadratic_map(f) -> np.ndarray:
    """C, shape (3, 6), with f(d) = C @ velocity_products(d) for a quadratic f of d (3,)."""
    e = np.eye(3)
    columns = [f(e[k]) for k in range(3)]
    columns += [f(e[i] + e[j]) - f(e[i]) - f(e[j]) for i, j in ((0, 1), (1, 2), (2, 0))]
    return np.stack(columns, axis=1)


def velocity_products(d) -> np.ndarray:
    """(d2², d3², d4², d2 d3, d3 d4, d4 d2) of rows d (3, ...), shape (6, ...): the loop's order."""
    d2, d3, d4 = d
    return np.stack([d2 * d2, d3 * d3, d4 * d4, d2 * d3, d3 * d4, d4 * d2])


class Coefficients:
    """The printed expressions of one chain as coefficients of their trig terms.

    Attributes
    ----------
    pp : PaperParameters
    relative : ndarray (12, 7)
        On the relative terms: rows 3j .. 3j+2 the column M[:, j], then P, Q, R.
    gravity : ndarray (3, 7)
        dV/dθ2..4 (the printed G, sign corrected) on the absolute terms.
    jacobian : ndarray (6, 7)
        The teeth Jacobian's forward row, then its up row, on the absolute terms.
    velocity : ndarray (9, 6)
        Row 3f + i, times the velocity products, is the part of (H θ̇)_i that
        multiplies (P, Q, R)_f.
    load : ndarray (3, 21)
        Row i: G_i, then -Jᵀ's forward and up rows of joint i, so that
        ``tau_i = load[i] · (b, b F_forward, b F_up)``, b the absolute terms.
    load_without_gravity : ndarray (3, 21)
        ``load`` with G at 0.
    """

    def __init__(self, chain):
        pp = self.pp = paper_parameters(chain)
        relative = _terms_basis(RELATIVE)
        m = printed.matrix(closed_form.mass_matrix_rows(pp, relative), (N_TERMS,))  # (7, 3, 3)
        self.relative = _coefficients(np.vstack([m.transpose(2, 1, 0).reshape(9, N_TERMS),
                                                 np.stack(closed_form.pqr(pp, relative))]))
        absolute = _terms_basis(ABSOLUTE)
        self.gravity = _coefficients(-np.stack(closed_form.printed_gravity(pp, absolute)))
        jacobian = printed.matrix(closed_form.tip_jacobian_rows(pp, absolute), (N_TERMS,))  # (7, 2, 3)
        self.jacobian = _coefficients(jacobian.reshape(N_TERMS, 6).T)
        self.velocity = np.vstack([_quadratic_map(lambda d, f=f: _h_times_velocity(f, d)) for f in np.eye(3)])
        self._check()
        # C order: the compiled loop reads them as plain arrays
        self.load = np.ascontiguousarray(np.hstack([self.gravity, -self.jacobian[:3], -self.jacobian[3:]]))
        self.load_without_gravity = self.load.copy()
        self.load_without_gravity[:, :N_TERMS] = 0.0

    def _check(self):
        """The coefficients reproduce the printed functions on random angles (else they are not affine)."""
        rng = np.random.default_rng(0)
        theta, theta_dot = rng.uniform(-4.0, 4.0, (5, 3)), rng.uniform(-1.0, 1.0, (5, 3))
        trig = printed.trig(theta)
        m_columns, pqr = np.split(self.relative @ terms(trig, RELATIVE), [9])
        absolute = terms(trig, ABSOLUTE)
        h = (self.velocity @ velocity_products(theta_dot.T)).reshape(3, 3, -1)
        pairs = [(m_columns, printed.mass_matrix_3(self.pp, theta).transpose(2, 1, 0).reshape(9, -1)),
                 (pqr, np.stack(closed_form.pqr(self.pp, trig))),
                 (self.gravity @ absolute, printed.gravity_3(self.pp, theta).T),
                 (self.jacobian @ absolute, printed.tip_jacobian(self.pp, theta).reshape(-1, 6).T),
                 ((h * pqr[:, None]).sum(axis=0), printed.velocity_term_3(self.pp, theta, theta_dot).T)]
        for ours, direct in pairs:
            if not np.allclose(ours, direct, rtol=1e-12, atol=1e-12 * np.max(np.abs(direct))):
                raise ValueError("the printed expressions are not affine in their trig terms")


def coefficients(chain) -> Coefficients:
    """The chain's tables, built on first use and kept with the (immutable) chain."""
    return chain.derived(Coefficients)


# --------------------------------------------------------------------------
# The numpy path: the tables applied to rows of states (N, 4), swing first


def _state_terms(q):
    """(relative terms (7, N), absolute terms (7, N), cos ψ, sin ψ) of states q (N, 4)."""
    cos, sin = cos_sin(np.ascontiguousarray(q.T))  # from tan(q/2), as the compiled loop does
    c_swing, c2, c3, c4 = cos
    s_swing, s2, s3, s4 = sin
    trig = {"3": (c3, s3), "4": (c4, s4), "34": (c3 * c4 - s3 * s4, s3 * c4 + c3 * s4), "2": (c2, s2)}
    c23, s23 = c2 * c3 - s2 * s3, s2 * c3 + c2 * s3
    c34, s34 = trig["34"]
    trig["23"] = (c23, s23)
    trig["234"] = (c2 * c34 - s2 * s34, s2 * c34 + c2 * s34)
    return terms(trig, RELATIVE), terms(trig, ABSOLUTE), c_swing, s_swing


def tau_numpy(tables: Coefficients, q, v, a, force, gravity: bool = True) -> np.ndarray:
    """M θ̈ + H θ̇ + G - Jᵀ F of rows of states, shape (N, 4), swing 0.

    q, v, a (N, 4) and force (N, 3) are float64 rows; v, a or force None
    leave their term out, ``gravity=False`` leaves out G.
    """
    load = tables.load if gravity else tables.load_without_gravity
    out = np.zeros((q.shape[0], 4))
    for start in range(0, q.shape[0], CHUNK):
        part = slice(start, start + CHUNK)
        relative, absolute, c_swing, s_swing = _state_terms(q[part])
        m_pqr = tables.relative @ relative                                  # (12, n)
        tau = load[:, :N_TERMS] @ absolute                                  # G
        if force is not None:
            f = force[part].T
            forward = c_swing * f[0] + s_swing * f[1]
            tau += (load[:, N_TERMS:2 * N_TERMS] @ absolute) * forward + (load[:, 2 * N_TERMS:] @ absolute) * f[2]
        if a is not None:
            tau += np.einsum("jin,jn->in", m_pqr[:9].reshape(3, 3, -1), a[part, 1:].T)
        if v is not None:
            h = (tables.velocity @ velocity_products(v[part, 1:].T)).reshape(3, 3, -1)
            tau += np.einsum("fin,fn->in", h, m_pqr[9:])
        out[part, 1:] = tau.T
    return out


def mass_matrix_numpy(tables: Coefficients, q) -> np.ndarray:
    """M of rows of states q (N, 4), shape (N, 4, 4), the swing's row and column 0."""
    out = np.zeros((q.shape[0], 4, 4))
    for start in range(0, q.shape[0], CHUNK):
        part = slice(start, start + CHUNK)
        relative, _, _, _ = _state_terms(q[part])
        columns = (tables.relative[:9] @ relative).reshape(3, 3, -1)     # [j, i, n] = M[i, j]
        out[part, 1:, 1:] = columns.transpose(2, 1, 0)
    return out
