"""Symbolic check of the printed closed form (needs the optional extra ``symbolic``: sympy).

Derives M, H and G of the paper's planar 3-DOF chain (boom, arm, bucket;
DH frames Rot(z, θ_i) Trans(x, a_i), base = frame {1} at the boom foot,
y up) from the trace formulation of section VI, and compares them with the
expressions printed in section VIII-F (:func:`printed`: the one
transcription of :mod:`backhoe.paper.closed_form`, evaluated on symbols),
term by term (:func:`check`):

* ``M_ij = Σ_{p >= max(i,j)} Tr(d_pj J_p d_piᵀ)`` (eq. 11), with
  ``d_pj = 1T_{j-1} Q j-1T_p = ∂(1T_p)/∂θ_j`` (eq. 15) and the
  pseudo-inertia J_p of eq. (7) (:func:`mass_matrix`; eq. (6) as printed
  with ``tensor="eq6_diagonal"`` or ``"eq6"``);
* ``h_ijk`` as the Christoffel symbols of M (eq. 12 with ∂M_ik/∂θ_j in the
  middle), and independently from the second derivatives of the transforms,
  ``h_ijk = Σ_p Tr(∂²T_p/∂θ_j∂θ_k J_p d_piᵀ)`` (eq. 16); the two must agree;
* ``H_ij = Σ_k h_ijk θ̇_k`` (eq. 33);
* ``G_i = -Σ_p m_p gᵀ d_pi r̄_p`` with gᵀ = (0, -g, 0, 0) (eq. 8; eq. 13
  with the sign that eq. 8 gives), i.e. dV/dθ with g the magnitude.

Angles enter only as C_i = cos θ_i, S_i = sin θ_i (sums by the addition
formulas), so every expression is a polynomial.  Two expressions are
compared through a canonical form (:func:`canonical`: S_i² replaced by
1 - C_i²), so "identical" is exact; where they differ, the differing terms
are listed per monomial of the parameters (m_i, x̄_i, ȳ_i, Izz_i, a_i, g,
θ̇_i) with the printed and the derived trigonometric coefficient.

sympy is imported when this module is imported; import it lazily
(``from backhoe.paper import symbolic`` inside a function).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from typing import Any

import sympy as sp

from backhoe.paper import closed_form
from backhoe.paper.parameters import PaperParameters

LINKS = (2, 3, 4)


# --------------------------------------------------------------------------
# Symbols


@cache
def symbols() -> dict:
    """The symbols, by name (all real): C2, S2, ... (cos and sin of θ2, θ3, θ4),
    dtheta2.., m2.., xbar2.., ybar2.., zbar2.., Izz2.., Ixx2.., Iyy2.., a2.., g.

    Angles enter only through C_i = cos θ_i and S_i = sin θ_i, so that every
    expression is a polynomial; ∂/∂θ_i = C_i ∂/∂S_i - S_i ∂/∂C_i.
    """
    out = {"g": sp.Symbol("g", positive=True)}
    for i in LINKS:
        for base in ("C", "S", "dtheta", "xbar", "ybar", "zbar"):
            out[f"{base}{i}"] = sp.Symbol(f"{base}{i}", real=True)
        for base in ("m", "a", "Izz", "Ixx", "Iyy"):
            out[f"{base}{i}"] = sp.Symbol(f"{base}{i}", positive=True)
    return out


def _s(name):
    return symbols()[name]


@cache
def _cos_sin(digits: str):
    """(cos, sin) of θ_digits as polynomials in C_i, S_i (angle-sum formulas)."""
    first = digits[0]
    cos, sin = _s(f"C{first}"), _s(f"S{first}")
    for d in digits[1:]:
        cd, sd = _s(f"C{d}"), _s(f"S{d}")
        cos, sin = sp.expand(cos * cd - sin * sd), sp.expand(sin * cd + cos * sd)
    return cos, sin


def c(digits: str):
    """cos(θ_digits), e.g. c("34") = cos(θ3 + θ4), as a polynomial in C_i, S_i."""
    return _cos_sin(digits)[0]


def s(digits: str):
    """sin(θ_digits), as a polynomial in C_i, S_i."""
    return _cos_sin(digits)[1]


def d_theta(expr, i: int):
    """∂expr/∂θ_i of a polynomial in C_i, S_i."""
    cos, sin = _s(f"C{i}"), _s(f"S{i}")
    return sp.expand(cos * sp.diff(expr, sin) - sin * sp.diff(expr, cos))


# --------------------------------------------------------------------------
# The trace formulation


def _dh(i: int) -> sp.Matrix:
    """i-1T_i = Rot(z, θ_i) Trans(x, a_i)."""
    cos, sin, a = _s(f"C{i}"), _s(f"S{i}"), _s(f"a{i}")
    return sp.Matrix([[cos, -sin, 0, a * cos], [sin, cos, 0, a * sin],
                      [0, 0, 1, 0], [0, 0, 0, 1]])


Q = sp.Matrix([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])


def _between(j: int, p: int) -> sp.Matrix:
    """jT_p (frames j <= p, frame 1 the base), a product of DH matrices."""
    out = sp.eye(4)
    for i in range(j + 1, p + 1):
        out = (out * _dh(i)).applyfunc(sp.expand)
    return out


def d_matrix(p: int, j: int) -> sp.Matrix:
    """d_pj = 1T_{j-1} Q j-1T_p = ∂(1T_p)/∂θ_j for j <= p, else 0 (eq. 15)."""
    if j > p:
        return sp.zeros(4, 4)
    return (_between(1, j - 1) * Q * _between(j - 1, p)).applyfunc(sp.expand)


def d2_matrix(p: int, j: int, k: int) -> sp.Matrix:
    """∂²(1T_p)/∂θ_j∂θ_k (eq. 16 with Q_j, Q_k in their places), 0 if j or k > p."""
    if j > p or k > p:
        return sp.zeros(4, 4)
    lo, hi = min(j, k), max(j, k)
    out = _between(1, lo - 1) * Q * _between(lo - 1, hi - 1) * Q * _between(hi - 1, p)
    return out.applyfunc(sp.expand)


PSEUDO_INERTIA = ("eq7", "eq6_diagonal", "eq6")


def pseudo_inertia(p: int, tensor: str = "eq7") -> sp.Matrix:
    """J_p about the origin of frame {p}.

    ``"eq7"``: eq. (7).  ``"eq6_diagonal"``: eq. (7) with the third diagonal
    entry of eq. (6) as printed, ½(Ixx - Iyy + Izz).  ``"eq6"``: eq. (6) as
    printed, that entry and no (4, 4) entry (taken as 0).
    """
    ixx, iyy, izz, m = _s(f"Ixx{p}"), _s(f"Iyy{p}"), _s(f"Izz{p}"), _s(f"m{p}")
    x, y, z = _s(f"xbar{p}"), _s(f"ybar{p}"), _s(f"zbar{p}")
    third = (ixx + iyy - izz) / 2 if tensor == "eq7" else (ixx - iyy + izz) / 2
    last = 0 if tensor == "eq6" else m
    return sp.Matrix([[(-ixx + iyy + izz) / 2, 0, 0, m * x],
                      [0, (ixx - iyy + izz) / 2, 0, m * y],
                      [0, 0, third, m * z],
                      [m * x, m * y, m * z, last]])


def _idx(i: int) -> int:
    return i - LINKS[0]


def _trace_sum(left: dict, J: dict, d: dict, i: int, first: int):
    return sp.expand(sum((left[p] * J[p] * d[p, i].T).trace() for p in range(first, LINKS[-1] + 1)))


@cache
def mass_matrix(tensor: str = "eq7") -> sp.Matrix:
    """M_ij = Σ_{p >= max(i,j)} Tr(d_pj J_p d_piᵀ) (eq. 11), 3x3, pseudo-inertia ``tensor``."""
    J = {p: pseudo_inertia(p, tensor) for p in LINKS}
    d = {(p, j): d_matrix(p, j) for p in LINKS for j in LINKS}
    return sp.Matrix(3, 3, lambda r, col: _trace_sum({p: d[p, col + 2] for p in LINKS}, J, d, r + 2,
                                                     max(r, col) + 2))


@cache
def derive() -> dict:
    """M, h (Christoffel and trace forms), H and G from the trace formulation (eq. 7 tensor).

    Returns
    -------
    dict with ``M`` (3x3 Matrix), ``h`` and ``h_trace`` (dict (i, j, k) ->
    expression, i, j, k in 2..4), ``H`` (3x3 Matrix, linear in θ̇) and ``G``
    (3x1 Matrix), polynomials in C_i, S_i and the parameters.
    """
    J = {p: pseudo_inertia(p) for p in LINKS}
    d = {(p, j): d_matrix(p, j) for p in LINKS for j in LINKS}
    M = mass_matrix()
    h, h_trace = {}, {}
    for i in LINKS:
        for j in LINKS:
            for k in LINKS:
                h[i, j, k] = sp.expand((d_theta(M[_idx(i), _idx(j)], k) + d_theta(M[_idx(i), _idx(k)], j)
                                        - d_theta(M[_idx(j), _idx(k)], i)) / 2)
                h_trace[i, j, k] = _trace_sum({p: d2_matrix(p, j, k) for p in LINKS}, J, d, i,
                                              max(i, j, k))
    H = sp.Matrix(3, 3, lambda r, col: sum(h[r + 2, col + 2, k] * _s(f"dtheta{k}") for k in LINKS))
    gvec = sp.Matrix([[0, -_s("g"), 0, 0]])
    G = sp.Matrix([sp.expand(-sum(_s(f"m{p}") * (gvec * d[p, i] * _rbar(p))[0, 0]
                                  for p in range(i, LINKS[-1] + 1))) for i in LINKS])
    return {"M": M, "h": h, "h_trace": h_trace, "H": H, "G": G}


def _rbar(p: int) -> sp.Matrix:
    return sp.Matrix([_s(f"xbar{p}"), _s(f"ybar{p}"), _s(f"zbar{p}"), 1])


# --------------------------------------------------------------------------
# The expressions printed in section VIII-F, transcribed as printed


def paper_parameters() -> PaperParameters:
    """The parameters of the printed expressions as symbols (a2.., m2.., xbar2.., ybar2.., Izz2.., g)."""
    def three(base):
        return tuple(_s(f"{base}{i}") for i in LINKS)
    return PaperParameters(three("a"), three("m"), three("xbar"), three("ybar"), three("Izz"), _s("g"))


def trig() -> dict:
    """(cos, sin) of every angle of :data:`closed_form.ANGLES` as polynomials in C_i, S_i."""
    return {name: _cos_sin(name) for name in closed_form.ANGLES}


def printed() -> dict:
    """M, H (3x3 Matrices) and G (3x1) as printed in section VIII-F (G with the scalar g).

    Evaluated from :mod:`backhoe.paper.closed_form`, the transcription that
    method ``paper`` and the audit run, with symbols for the parameters and
    the angles.  Also ``velocity_vector``, the θ̇ printed there,
    (θ̇2, θ̇3, θ̇2), and ``J``, the teeth Jacobian (2x3, not printed in the
    paper).
    """
    pp, t = paper_parameters(), trig()
    d2, d3, d4 = (_s(f"dtheta{i}") for i in LINKS)
    p, q, r = closed_form.pqr(pp, t)
    return {"M": sp.Matrix(closed_form.mass_matrix_rows(pp, t)),
            "H": sp.Matrix(closed_form.h_matrix_rows(p, q, r, d2, d3, d4)),
            "G": sp.Matrix(closed_form.printed_gravity(pp, t)),
            "J": sp.Matrix(closed_form.tip_jacobian_rows(pp, t)),
            "velocity_vector": sp.Matrix([d2, d3, d2])}


def teeth_jacobian() -> sp.Matrix:
    """∂(forward, up)/∂θ of the teeth, the translation of 1T_4 (DH chain), 2x3."""
    position = _between(1, LINKS[-1])[:2, 3]
    return sp.Matrix(2, 3, lambda r, col: d_theta(position[r], LINKS[col]))


# --------------------------------------------------------------------------
# Term-by-term comparison


def _parameters():
    names = [f"{b}{i}" for i in LINKS for b in
             ("m", "xbar", "ybar", "zbar", "Izz", "Ixx", "Iyy", "a", "dtheta")] + ["g"]
    return [_s(n) for n in names]


def _trig_symbols():
    return [_s(f"{b}{i}") for i in LINKS for b in ("C", "S")]


def _reduce(monom: tuple, coeff, n_par: int) -> dict:
    """One monomial with S_i^e replaced by S_i^(e mod 2) (1 - C_i²)^(e // 2), as {monom: coeff}."""
    terms = {monom[:n_par] + tuple(monom[n_par:]): coeff}
    for k in range(len(LINKS)):
        ic, is_ = n_par + 2 * k, n_par + 2 * k + 1
        out: dict[tuple, Any] = {}
        for mon, co in terms.items():
            half, rest = divmod(mon[is_], 2)
            for j in range(half + 1):  # (1 - C²)^half = Σ_j binom(half, j) (-C²)^j
                new = list(mon)
                new[is_], new[ic] = rest, mon[ic] + 2 * j
                key = tuple(new)
                out[key] = out.get(key, 0) + co * sp.binomial(half, j) * (-1) ** j
        terms = out
    return terms


def canonical(expr) -> dict:
    """expr as {exponents: coefficient} over the generators ``_parameters() + C_i, S_i``,
    reduced modulo C_i² + S_i² = 1 (S_i of degree <= 1), zero coefficients dropped.

    A canonical form: two trigonometric polynomials are equal iff their
    canonical forms are.
    """
    gens = _parameters() + _trig_symbols()
    n_par = len(_parameters())
    out: dict[tuple, Any] = {}
    for monom, coeff in sp.Poly(sp.expand(expr), *gens).as_dict().items():
        for key, value in _reduce(monom, coeff, n_par).items():
            out[key] = out.get(key, 0) + value
    return {k: v for k, v in out.items() if v != 0}


def _subtract(x: dict, y: dict, scale=1) -> dict:
    out = dict(x)
    for k, v in y.items():
        out[k] = out.get(k, 0) - scale * v
    return {k: v for k, v in out.items() if v != 0}


def _grouped(poly: dict) -> dict:
    """parameter exponents -> {trigonometric exponents: coefficient}."""
    n_par = len(_parameters())
    out: dict[tuple, dict[tuple, Any]] = {}
    for monom, coeff in poly.items():
        out.setdefault(monom[:n_par], {})[monom[n_par:]] = coeff
    return out


def _monomial_text(exponents: tuple) -> str:
    return str(sp.Mul(*[g ** e for g, e in zip(_parameters(), exponents)]))


@cache
def _named_forms() -> tuple:
    """({trig exponents: coeff}, text) of cos and sin of the angle sums, for display."""
    forms = []
    for digits, text in (("2", "θ2"), ("3", "θ3"), ("4", "θ4"), ("23", "θ2+θ3"),
                         ("34", "θ3+θ4"), ("234", "θ2+θ3+θ4")):
        for expr, name in ((c(digits), f"cos({text})"), (s(digits), f"sin({text})")):
            n_par = len(_parameters())
            forms.append(({k[n_par:]: v for k, v in canonical(expr).items()}, name))
    return tuple(forms)


def show_trig(coeffs: dict) -> str:
    """A trigonometric coefficient {trig exponents: coeff} as text (k·cos(...) when it is one)."""
    if not coeffs:
        return "0"
    n_trig = 2 * len(LINKS)
    if set(coeffs) == {(0,) * n_trig}:
        return str(coeffs[(0,) * n_trig])
    for form, text in _named_forms():
        if set(form) != set(coeffs):
            continue
        key = next(iter(form))
        ratio = sp.nsimplify(coeffs[key] / form[key])
        if not _subtract(coeffs, form, ratio):
            return text if ratio == 1 else ("-" + text if ratio == -1 else f"{ratio}*{text}")
    expr = sp.Add(*[v * sp.Mul(*[g ** e for g, e in zip(_trig_symbols(), k)]) for k, v in coeffs.items()])
    return str(expr)


@dataclass
class EntryCheck:
    """One entry (e.g. ``M23``): ``status`` is identical, opposite sign or differs.

    ``differences`` lists (monomial, printed coefficient, derived coefficient)
    as strings, for the monomials whose coefficients differ.
    """

    entry: str
    status: str
    differences: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"entry": self.entry, "status": self.status,
                "differences": [{"monomial": m, "printed": p, "derived": d}
                                for m, p, d in self.differences]}


def compare_expressions(entry: str, printed_expr, derived_expr) -> EntryCheck:
    """Term-by-term comparison of a printed and a derived expression."""
    p_poly, d_poly = canonical(printed_expr), canonical(derived_expr)
    if not _subtract(p_poly, d_poly):
        return EntryCheck(entry, "identical")
    p_terms, d_terms = _grouped(p_poly), _grouped(d_poly)
    keys = sorted(set(p_terms) | set(d_terms), key=_monomial_text)
    diffs = [(_monomial_text(k), show_trig(p_terms.get(k, {})), show_trig(d_terms.get(k, {})))
             for k in keys if _subtract(p_terms.get(k, {}), d_terms.get(k, {}))]
    status = "opposite sign" if not _subtract(p_poly, d_poly, -1) else "differs"
    return EntryCheck(entry, status, diffs)


def _names(prefix: str):
    return [(r, col, f"{prefix}{r + 2}{col + 2}") for r in range(3) for col in range(3)]


def _h_eq12_as_printed(M) -> sp.Matrix:
    """H_ij = Σ_k h_ijk θ̇_k with eq. (12) as printed: ½(∂M_ij/∂θ_k + ∂M_ik/∂θ_i - ∂M_jk/∂θ_i)."""
    def h(i, j, k):
        return (d_theta(M[_idx(i), _idx(j)], k) + d_theta(M[_idx(i), _idx(k)], i)
                - d_theta(M[_idx(j), _idx(k)], i)) / 2
    return sp.Matrix(3, 3, lambda r, col: sp.expand(sum(h(r + 2, col + 2, k) * _s(f"dtheta{k}")
                                                        for k in LINKS)))


# (group, what is compared with the trace formulation)
GROUPS = {
    "M": "M_ij printed in section VIII-F",
    "H": "H_ij printed in section VIII-F (coefficients of θ̇_k)",
    "G": "G_i printed in section VIII-F (scalar g = |g|)",
    "H_v printed vector": "H θ̇ with the printed velocity vector (θ̇2, θ̇3, θ̇2)",
    "H eq. 12 as printed": "H_ij from eq. (12) as printed (∂M_ik/∂θ_i in the middle)",
    "M eq. 6 diagonal": "M_ij from eq. (6)'s third diagonal entry ½(Ixx - Iyy + Izz)",
    "M eq. 6 no m": "M_ij from eq. (6) as printed, without the (4, 4) entry m_i",
}


@cache
def check() -> dict:
    """Compare every printed entry with the trace formulation.

    Returns
    -------
    dict with ``entries``: group (a key of :data:`GROUPS`) -> list of
    :class:`EntryCheck`; and ``christoffel_equals_trace``: whether the
    Christoffel symbols of M (eq. 12, corrected) equal the second-derivative
    trace form (eq. 16) for every h_ijk.
    """
    der, pri = derive(), printed()
    dtheta = sp.Matrix([_s(f"dtheta{i}") for i in LINKS])
    h_true = der["H"] * dtheta
    h_printed_vector = pri["H"] * pri["velocity_vector"]
    h_eq12 = _h_eq12_as_printed(der["M"])
    upper = [(r, col, n) for r, col, n in _names("M") if r <= col]
    entries = {
        "M": [compare_expressions(n, pri["M"][r, col], der["M"][r, col]) for r, col, n in _names("M")],
        "H": [compare_expressions(n, pri["H"][r, col], der["H"][r, col]) for r, col, n in _names("H")],
        "G": [compare_expressions(f"G{i}", pri["G"][_idx(i)], der["G"][_idx(i)]) for i in LINKS],
        "H_v printed vector": [compare_expressions(f"(H θ̇)_{i}", h_printed_vector[_idx(i)], h_true[_idx(i)])
                               for i in LINKS],
        "H eq. 12 as printed": [compare_expressions(n, h_eq12[r, col], der["H"][r, col])
                                for r, col, n in _names("H")],
        "M eq. 6 diagonal": [compare_expressions(n, mass_matrix("eq6_diagonal")[r, col], der["M"][r, col])
                             for r, col, n in upper],
        "M eq. 6 no m": [compare_expressions(n, mass_matrix("eq6")[r, col], der["M"][r, col])
                         for r, col, n in upper],
    }
    same = all(not canonical(der["h"][key] - der["h_trace"][key]) for key in der["h"])
    return {"entries": entries, "christoffel_equals_trace": same}


def check_report() -> dict:
    """:func:`check` as plain data (for JSON): entries as dicts."""
    result = check()
    return {"groups": {g: {"description": GROUPS[g], "entries": [e.as_dict() for e in entries]}
                       for g, entries in result["entries"].items()},
            "christoffel_equals_trace": result["christoffel_equals_trace"]}
