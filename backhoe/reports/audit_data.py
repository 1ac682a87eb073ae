"""``backhoe audit``: a reproduction report on Patel & Prajapati (2014).

Everything is computed at the state of Table I (:mod:`backhoe.model.presets`)
under both readings of Table I (``patel2014``: COM from the proximal joint,
Izz about the COM; ``patel2014-literal``: as printed, COM from the distal
frame, Izz about its origin).  The only numbers taken from the paper are
its inputs (Table I, in :mod:`backhoe.model.presets` and :mod:`backhoe.soil`), its
published torques, and three quoted values: the L-E/N-E differences it
claims (section IX) and the λ it tabulates.

Sections of the report (keys of ``Report.data``):

``published``       the published torques (L-E and Koivo's N-E).
``readings``        per reading: the paper-convention parameters, each term
                    of eq. (43) (M θ̈, H θ̇, G, load) and the totals, as
                    printed and with the misprints corrected, against the
                    published torques; its physical consistency; the least
                    squares force at the teeth that comes closest to each
                    published vector.
``load_vector``     eq. (14) against -Jᵀ F, and what the difference is made
                    of (the moments of the force through the outer links).
``le_vs_ne``        the paper's claimed 2-9 % L-E/N-E difference against our
                    L-E and N-E on one model.
``paper_vs_pinocchio``  the closed form (misprints corrected, -Jᵀ F) against
                    Pinocchio at random states.
``symbolic``        the term-by-term check of :mod:`backhoe.paper.symbolic`
                    (when sympy is installed).
``findings``        one verdict sentence per finding.
"""

from __future__ import annotations

import math

import numpy as np

from backhoe import api
from backhoe.exceptions import BackhoeError
from backhoe.metrics import pairwise
from backhoe.model.consistency import chain_findings
from backhoe.model.load import Model, load_model
from backhoe.model.params import ParameterSet
from backhoe.paper.eq14 import printed_terms
from backhoe.paper.parameters import paper_parameters
from backhoe.paper.printed import tip_jacobian
from backhoe.paper.state import PAPER_A, PAPER_Q, PAPER_V, PUBLISHED_TAU
from backhoe.sampling import random_states
from backhoe.soil import PAPER_LOAD, soil_force_at

READINGS = ("patel2014", "patel2014-literal")
PUBLISHED = ("lagrange_euler", "koivo_newton_euler")
JOINTS = ("boom", "arm", "bucket")
COMMAND = "backhoe audit"
# Quoted from the paper (section IX and Table I), to be checked, not used as results.
CLAIMED_LE_NE_PERCENT = (8.93, 6.84, 2.36)
TABULATED_LAMBDA_DEG = 54.63
# Terms of eq. (43) as reported, with how each is evaluated (table labels avoid combining
# accents, which break the column alignment: θ' = dθ/dt, θ'' = d²θ/dt²).
TERMS = {
    "M_a": "M θ'' (printed M)",
    "H_v": "H θ' (printed H, θ' = (θ'2, θ'3, θ'4))",
    "H_v_printed_vector": "H θ' with the printed θ' = (θ'2, θ'3, θ'2)",
    "G": "G = dV/dθ (printed G, sign corrected)",
    "G_printed": "G as printed, g = +9.81",
    "load_eq14": "F_load, eq. (14) as printed",
    "load_jtf": "-Jᵀ F of the same soil force",
}
# Totals: name -> (description, terms summed).
TOTALS = {
    "as_printed": ("exactly as printed (θ' misprint, G sign, eq. 14)",
                   ("M_a", "H_v_printed_vector", "G_printed", "load_eq14")),
    "corrected_eq14": ("misprints corrected, load by eq. (14)", ("M_a", "H_v", "G", "load_eq14")),
    "corrected_gprinted_eq14": ("θ' corrected, G as printed, load by eq. (14)",
                                ("M_a", "H_v", "G_printed", "load_eq14")),
    "corrected_jtf": ("misprints corrected, load as -Jᵀ F (the correct model)",
                      ("M_a", "H_v", "G", "load_jtf")),
}
LSQ_MODELS = {"correct": ("M_a", "H_v", "G"), "as_printed": ("M_a", "H_v_printed_vector", "G_printed")}


def _state():
    return tuple(np.array(x, dtype=float) for x in (PAPER_Q, PAPER_V, PAPER_A))


def _fmt(x, digits: int = 1) -> str:
    return f"{x:,.{digits}f}"


# --------------------------------------------------------------------------
# Terms and totals per reading


def reading_terms(model) -> dict:
    """Every term of :data:`TERMS` at the paper state, shape (3,) each, N·m."""
    q, v, a = _state()
    terms = printed_terms(model.chain, q, v, a, PAPER_LOAD)
    terms["H_v_printed_vector"] = printed_terms(
        model.chain, q, v, a, None, printed_velocity_vector=True)["H_v"]
    return {k: terms[k] for k in TERMS}


def totals(terms: dict) -> dict:
    """Each total of :data:`TOTALS`, shape (3,), N·m."""
    return {name: sum(terms[t] for t in parts) for name, (_, parts) in TOTALS.items()}


def versus_published(tau: np.ndarray) -> dict:
    """Difference tau - published, its norm and the norm relative to |published|."""
    out = {}
    for name in PUBLISHED:
        pub = np.array(PUBLISHED_TAU[name])
        diff = tau - pub
        out[name] = {"difference": diff, "norm": float(np.linalg.norm(diff)),
                     "relative": float(np.linalg.norm(diff) / np.linalg.norm(pub))}
    return out


# --------------------------------------------------------------------------
# Physical consistency


def planar_consistency(model) -> list:
    """Per link: Izz about the COM in the boom plane, Izz_O - m (x̄² + ȳ²) (must be > 0)."""
    pp = paper_parameters(model.chain)
    out = []
    for k, name in enumerate(JOINTS):
        shift = float(pp.mass[k] * (pp.x_bar[k] ** 2 + pp.y_bar[k] ** 2))
        izz_com = float(pp.izz[k]) - shift
        out.append({"link": name, "izz_frame": float(pp.izz[k]), "m_r2": shift,
                    "izz_com": izz_com, "consistent": izz_com > 0.0})
    return out


def consistency(model) -> dict:
    """Planar margins and the toolkit's 3-D findings (pseudo-inertia) of a model."""
    return {"planar": planar_consistency(model),
            "findings": [{"link": f.link, "condition": f.condition, "detail": f.detail}
                         for f in chain_findings(model.chain)]}


# --------------------------------------------------------------------------
# The single force at the teeth that best explains a published vector


def least_squares_force(model, base: np.ndarray, published: np.ndarray) -> dict:
    """F = (forward, up) minimising |base - Jᵀ F - published| over joints 2-4.

    ``base`` is the model's torque without load.  The residual lies along
    the joint motion that does not move the teeth (the null space of J).
    """
    q, _, _ = _state()
    jac = tip_jacobian(paper_parameters(model.chain), q[1:])
    force, *_ = np.linalg.lstsq(jac.T, base - published, rcond=None)
    residual = base - jac.T @ force - published
    return {"force": force, "magnitude": float(np.hypot(*force)),
            "angle_deg": float(np.degrees(np.arctan2(force[1], force[0]))),
            "residual": residual, "residual_norm": float(np.linalg.norm(residual)),
            "residual_relative": float(np.linalg.norm(residual) / np.linalg.norm(published))}


def least_squares(model, terms: dict) -> dict:
    """model variant -> published name -> :func:`least_squares_force`."""
    return {variant: {name: least_squares_force(model, sum((terms[t] for t in parts), np.zeros(3)),
                                                np.array(PUBLISHED_TAU[name]))
                      for name in PUBLISHED}
            for variant, parts in LSQ_MODELS.items()}


def _parameter_set(model: Model) -> ParameterSet:
    """The parameter set of a preset's model (a preset always has one)."""
    if model.params is None:
        raise BackhoeError(f"model {model.name!r} has no parameter set (it was read from a URDF)")
    return model.params


def reading_section(name: str) -> dict:
    model = load_model(name)
    pp = paper_parameters(model.chain)
    terms = reading_terms(model)
    tot = totals(terms)
    return {"reading": _parameter_set(model).description,
            "paper_parameters": {"a": pp.length, "m": pp.mass, "x_bar": pp.x_bar,
                                 "y_bar": pp.y_bar, "izz": pp.izz, "g": pp.g},
            "terms": terms, "totals": tot,
            "versus_published": {k: versus_published(t) for k, t in tot.items()},
            "consistency": consistency(model), "least_squares": least_squares(model, terms)}


# --------------------------------------------------------------------------
# Eq. (14) against -Jᵀ F


def segment_moments(theta, lengths, load) -> np.ndarray:
    """t_k = a_k [Ft sin(θ_2..k - ρ) - Fn cos(θ_2..k - ρ)], k = 2, 3, 4, shape (3,), N·m.

    -Jᵀ F at joint i is Σ_{k >= i} t_k: the moment of the soil force
    through the segment of link k of the lever from joint i to the teeth.
    """
    phi = np.cumsum(np.asarray(theta, dtype=float)) - load.digging_angle
    return np.asarray(lengths) * (load.tangential * np.sin(phi) - load.normal * np.cos(phi))


def load_vector_section(terms: dict, lengths) -> dict:
    """Eq. (14) against -Jᵀ F at the paper state, and the difference decomposed."""
    q, _, _ = _state()
    seg = segment_moments(q[1:], lengths, PAPER_LOAD)
    eq14, jtf = terms["load_eq14"], terms["load_jtf"]
    missing = np.array([seg[i + 1:].sum() for i in range(3)])  # outer links' moments
    lam = float(np.sum(q[1:]) - 3.0 * math.pi - PAPER_LOAD.digging_angle)
    return {"eq14": eq14, "minus_jt_f": jtf, "difference": eq14 - jtf,
            "segment_moments": seg, "eq14_minus_own_link": eq14 - seg, "outer_links_moment": missing,
            "decomposition_residual": float(np.max(np.abs(eq14 - jtf + missing))),
            "lambda_deg": math.degrees(lam), "lambda_tabulated_deg": TABULATED_LAMBDA_DEG,
            "force_world": _paper_force(), "tangential": PAPER_LOAD.tangential,
            "normal": PAPER_LOAD.normal}


def _paper_force() -> np.ndarray:
    model = load_model(READINGS[0])
    return soil_force_at(model.chain, _state()[0], PAPER_LOAD)


# --------------------------------------------------------------------------
# The L-E / N-E claim, and the closed form against Pinocchio


def le_vs_ne_section() -> dict:
    """Published L-E vs N-E percentages against our L-E vs N-E on one model (physical, paper load)."""
    pub_le, pub_ne = (np.array(PUBLISHED_TAU[n]) for n in PUBLISHED)
    published_percent = 100.0 * np.abs(pub_le - pub_ne) / np.abs(pub_le)
    model = load_model(READINGS[0])
    q, v, a = _state()
    force = _paper_force()
    ours = {m: api.inverse_dynamics(model, q, v, a, method=m, tip_force=force)[1:]
            for m in ("lagrange_euler", "newton_euler")}
    diff = np.abs(ours["lagrange_euler"] - ours["newton_euler"])
    return {"claimed_percent": np.array(CLAIMED_LE_NE_PERCENT), "published_percent": published_percent,
            "model": model.name, "ours": ours,
            "ours_percent": 100.0 * diff / np.abs(ours["lagrange_euler"]),
            "ours_max_abs_diff": float(np.max(diff))}


def paper_vs_pinocchio_section(samples: int = 100, seed: int = 0) -> dict:
    """Max relative difference of ``paper`` and ``pinocchio`` at seeded random states (physical preset)."""
    model = load_model(READINGS[0])
    q, v, a, forces = random_states(model, samples, seed, swing_at_rest=True)
    out = {"samples": samples, "seed": seed, "model": model.name}
    for label, f in (("no_load", None), ("load_minus_jt_f", forces)):
        tau = {m: api.inverse_dynamics(model, q, v, a, method=m, tip_force=f) for m in ("paper", "pinocchio")}
        out[label] = pairwise(tau, batch_ndim=1, model=model)["paper vs pinocchio"]["rel"]
    return out


def symbolic_section():
    """The term-by-term symbolic check, summarised per group; None without sympy."""
    try:
        from backhoe.paper import symbolic  # lazy, for speed: it imports sympy (optional, seconds to load)
    except ImportError:
        return None
    data = symbolic.check_report()
    for group in data["groups"].values():
        statuses = [e["status"] for e in group["entries"]]
        group["summary"] = {s: statuses.count(s) for s in sorted(set(statuses))}
    return data


# --------------------------------------------------------------------------
# Findings: one verdict sentence each


def _closest(readings: dict):
    """(reading, total, entry) of the total closest to the published L-E torques."""
    best = min(((r, t, sec["versus_published"][t]["lagrange_euler"]) for r, sec in readings.items()
                for t in TOTALS), key=lambda x: x[2]["norm"])
    return best


def _finding_reproduction(readings) -> str:
    reading, total, entry = _closest(readings)
    return (f"Not reproduced: no reading and no variant of the printed equations gives the published "
            f"L-E torques; the closest ({reading}, {TOTALS[total][0]}) misses them by "
            f"{_fmt(entry['norm'])} N·m ({100 * entry['relative']:.1f} % of their norm).")


def _finding_consistency(readings) -> str:
    parts = []
    for name, sec in readings.items():
        bad = [c for c in sec["consistency"]["planar"] if not c["consistent"]]
        if bad:
            shown = " and ".join(f"{c['link']} (Izz about the COM {c['izz_com']:.3f} kg·m²)" for c in bad)
            parts.append(f"{name} makes {shown} physically impossible")
        else:
            parts.append(f"{name} is physically consistent")
    return "Table I: " + "; ".join(parts) + "."


def _finding_gravity(readings) -> str:
    g = readings[READINGS[0]]["terms"]["G"]
    return (f"Gravity sign misprint: the printed G with g = +9.81 is -dV/dθ (gravity pointing up); "
            f"at the paper state this shifts the boom torque by {_fmt(2 * abs(g[0]))} N·m "
            f"({READINGS[0]}).")


def _finding_velocity(readings) -> str:
    worst = max(float(np.max(np.abs(sec["terms"]["H_v"] - sec["terms"]["H_v_printed_vector"])))
                for sec in readings.values())
    _, v, _ = _state()
    return (f"Velocity vector misprint (θ̇2, θ̇3, θ̇2): at most {worst:.2f} N·m at the paper state, "
            f"where θ̇4 - θ̇2 is only {v[3] - v[1]:.4f} rad/s, but wrong whenever θ̇4 differs from θ̇2.")


def _finding_load(load) -> str:
    d = load["difference"]
    return (f"Eq. (14) is not -Jᵀ F: each row keeps only its own link's lever, so it matches at the "
            f"bucket but misses the outer links' moments at the boom ({_fmt(d[0])} N·m) and arm "
            f"({_fmt(d[1])} N·m).")


def _finding_lsq(readings) -> str:
    fits = [(r, n, sec["least_squares"]["correct"][n]) for r, sec in readings.items() for n in PUBLISHED]
    best = min(fits, key=lambda x: x[2]["residual_norm"])
    return (f"No single force at the teeth reproduces the published torques: the best least-squares "
            f"fit ({best[0]}, {best[1]}, {_fmt(best[2]['magnitude'], 0)} N at "
            f"{best[2]['angle_deg']:.1f}°) leaves {_fmt(best[2]['residual_norm'])} N·m "
            f"({100 * best[2]['residual_relative']:.1f} %).")


def _finding_le_ne(le_ne) -> str:
    return (f"The claimed L-E/N-E gap ({', '.join(f'{x:g}' for x in le_ne['claimed_percent'])} %) is "
            f"not a difference between the methods: our L-E and N-E on one model differ by at most "
            f"{le_ne['ours_max_abs_diff']:.1e} N·m.")


def _finding_pinocchio(pin_cmp) -> str:
    worst = max(pin_cmp["no_load"], pin_cmp["load_minus_jt_f"])
    return (f"With its misprints corrected and -Jᵀ F for the load, the printed closed form agrees "
            f"with Pinocchio to {worst:.1e} (relative, {pin_cmp['samples']} random states).")


def _finding_symbolic(sym) -> str:
    if sym is None:
        return "Symbolic check skipped (install the extra `symbolic`: sympy)."
    groups = sym["groups"]
    ok = all(e["status"] == "identical" for g in ("M", "H") for e in groups[g]["entries"])
    g_sign = all(e["status"] == "opposite sign" for e in groups["G"]["entries"])
    return (f"Symbolically, the printed M and H are {'identical' if ok else 'NOT identical'} to the "
            f"trace formulation term by term and the printed G is "
            f"{'its exact negative' if g_sign else 'not simply of opposite sign'}.")


def _finding_lambda(load) -> str:
    return (f"Table I's λ = θ234 - 3π - ρ evaluates to {load['lambda_deg']:.2f}° from the tabulated "
            f"angles (tabulated {load['lambda_tabulated_deg']:.2f}°): rounding, no consequence.")


def findings(data: dict) -> list:
    """(id, verdict) for every finding of the report."""
    r, load = data["readings"], data["load_vector"]
    return [("reproduction", _finding_reproduction(r)), ("consistency", _finding_consistency(r)),
            ("gravity_sign", _finding_gravity(r)), ("velocity_vector", _finding_velocity(r)),
            ("load_vector", _finding_load(load)), ("single_force", _finding_lsq(r)),
            ("le_vs_ne", _finding_le_ne(data["le_vs_ne"])),
            ("closed_form_vs_pinocchio", _finding_pinocchio(data["paper_vs_pinocchio"])),
            ("symbolic", _finding_symbolic(data["symbolic"])), ("lambda", _finding_lambda(load))]


# --------------------------------------------------------------------------
# The report


def audit_data() -> dict:
    """Every section of the audit as plain data (numpy arrays included)."""
    q, v, a = _state()
    readings = {name: reading_section(name) for name in READINGS}
    data = {"paper": "Patel & Prajapati (2014), Dynamics of Mini Hydraulic Backhoe Excavator: "
                     "A Lagrange-Euler (L-E) Approach",
            "command": COMMAND, "joints": list(JOINTS),
            "state": {"theta": q[1:], "theta_dot": v[1:], "theta_ddot": a[1:],
                      "resistive_force_N": PAPER_LOAD.resistive_force,
                      "digging_angle_deg": math.degrees(PAPER_LOAD.digging_angle), "eta_rad": PAPER_LOAD.eta},
            "published": {n: np.array(PUBLISHED_TAU[n]) for n in PUBLISHED},
            "readings": readings,
            "load_vector": load_vector_section(readings[READINGS[0]]["terms"],
                                               readings[READINGS[0]]["paper_parameters"]["a"]),
            "le_vs_ne": le_vs_ne_section(), "paper_vs_pinocchio": paper_vs_pinocchio_section(),
            "symbolic": symbolic_section()}
    data["findings"] = [{"id": i, "verdict": text} for i, text in findings(data)]
    return data
