"""The ``backhoe audit`` report: the reproduction report on Patel & Prajapati (2014) laid out.

The computations, and what each section holds, are in
:mod:`backhoe.reports.audit_data` (:func:`~backhoe.reports.audit_data.audit_data`); this
module turns them into the table text, the CSV rows and the
:class:`~backhoe.reports.report.Report`.
"""

from __future__ import annotations

from backhoe.reports.audit_data import COMMAND, JOINTS, PUBLISHED, TERMS, TOTALS, audit_data
from backhoe.reports.report import Report, table


def _row(label, values, unit="N·m"):
    return [label] + [float(x) for x in values] + [unit]


def _parameters_text(pp: dict) -> str:
    rows = [_row("a_i", pp["a"], "m"), _row("m_i", pp["m"], "kg"),
            _row("x_bar_i (from frame {i})", pp["x_bar"], "m"), _row("y_bar_i", pp["y_bar"], "m"),
            _row("Izz_i (about frame {i})", pp["izz"], "kg·m²")]
    return table(["paper convention", *JOINTS, "unit"], rows, "{:.6g}")


def _terms_text(sec: dict) -> str:
    rows = [_row(TERMS[k], sec["terms"][k]) for k in TERMS]
    rows += [_row(f"total: {TOTALS[k][0]}", sec["totals"][k]) for k in TOTALS]
    text = table(["term of eq. (43)", *JOINTS, "unit"], rows, "{:.2f}")
    vs = [[f"{TOTALS[k][0]} vs {n}", e["norm"], 100 * e["relative"]]
          for k in TOTALS for n, e in sec["versus_published"][k].items()]
    return text + "\n" + table(["total vs published", "|difference| [N·m]", "[% of |published|]"], vs, "{:.2f}")


def _consistency_text(cons: dict) -> str:
    planar = [[c["link"], c["izz_frame"], c["m_r2"], c["izz_com"], "yes" if c["consistent"] else "NO"]
              for c in cons["planar"]]
    text = table(["link", "Izz_i [kg·m²]", "m(x_bar²+y_bar²)", "Izz about COM", "physical"], planar, "{:.4f}")
    return text + "".join(f"  3-D check: link {f['link']!r}: {f['condition']}: {f['detail']}\n"
                          for f in cons["findings"])


def _lsq_text(lsq: dict) -> str:
    rows = [[f"{variant} vs {n}", *e["force"], e["magnitude"], e["angle_deg"], e["residual_norm"],
             100 * e["residual_relative"]] for variant, per in lsq.items() for n, e in per.items()]
    return "Single force at the teeth (least squares over joints 2-4):\n" + table(
        ["model vs published", "F_fwd [N]", "F_up [N]", "|F| [N]", "angle [deg]", "residual [N·m]", "[%]"],
        rows, "{:.1f}")


def _reading_text(name: str, sec: dict) -> str:
    return "\n".join([f"\n## Reading {name}: {sec['reading']}\n" + _parameters_text(sec["paper_parameters"]),
                      _terms_text(sec), _consistency_text(sec["consistency"]), _lsq_text(sec["least_squares"])])


def _load_text(load: dict) -> str:
    rows = [_row("eq. (14) as printed", load["eq14"]), _row("-Jᵀ F", load["minus_jt_f"]),
            _row("eq. (14) - (-Jᵀ F)", load["difference"]),
            _row("moment through own link t_i", load["segment_moments"]),
            _row("eq. (14) - t_i", load["eq14_minus_own_link"]),
            _row("outer links' moment Σ_{k>i} t_k", load["outer_links_moment"])]
    text = "\n## Load vector: eq. (14) against -Jᵀ F (Fr = 7626 N, ρ = 75.82°, η = 0.1 rad)\n"
    text += table(["", *JOINTS, "unit"], rows, "{:.2f}")
    text += (f"eq. (14) - (-Jᵀ F) + outer links' moment = 0 to {load['decomposition_residual']:.1e} N·m; "
             f"λ = {load['lambda_deg']:.3f}° (Table I: {load['lambda_tabulated_deg']}°)\n")
    return text


def _le_ne_text(le_ne: dict, pin_cmp: dict) -> str:
    rows = [["claimed by the paper [%]", *le_ne["claimed_percent"]],
            ["from the published torques [%]", *le_ne["published_percent"]],
            ["our L-E [N·m]", *le_ne["ours"]["lagrange_euler"]],
            ["our N-E [N·m]", *le_ne["ours"]["newton_euler"]],
            ["our L-E vs N-E [%]", *le_ne["ours_percent"]]]
    text = f"\n## L-E against N-E (ours on {le_ne['model']}, paper state and load)\n"
    text += table(["", *JOINTS], rows, "{:.6g}")
    text += (f"\nclosed form (corrected) vs Pinocchio, {pin_cmp['samples']} random states of "
             f"{pin_cmp['model']}: max rel diff {pin_cmp['no_load']:.2e} without load, "
             f"{pin_cmp['load_minus_jt_f']:.2e} with -Jᵀ F\n")
    return text


def _symbolic_text(sym) -> str:
    if sym is None:
        return "\n## Symbolic check: skipped (sympy not installed)\n"
    rows = [[g, ", ".join(f"{n} {s}" for s, n in sec["summary"].items())]
            for g, sec in sym["groups"].items()]
    text = "\n## Symbolic check against the trace formulation (backhoe.paper.symbolic)\n"
    text += table(["compared", "entries"], rows)
    text += ("Christoffel symbols of M equal the second-derivative trace form: "
             f"{sym['christoffel_equals_trace']}\n")
    return text


def audit_text(data: dict) -> str:
    st = data["state"]
    text = f"# Audit of {data['paper']}\n(regenerate with `{COMMAND}`)\n\n"
    rows = [["θ [rad]", *st["theta"]], ["θ' [rad/s]", *st["theta_dot"]], ["θ'' [rad/s²]", *st["theta_ddot"]]]
    rows += [[f"published {n} [N·m]", *data["published"][n]] for n in PUBLISHED]
    text += table(["state of Table I", *JOINTS], rows, "{:.6g}")
    for name, sec in data["readings"].items():
        text += _reading_text(name, sec)
    text += _load_text(data["load_vector"]) + _le_ne_text(data["le_vs_ne"], data["paper_vs_pinocchio"])
    text += _symbolic_text(data["symbolic"])
    text += "\n## Findings\n" + "".join(f"- {f['id']}: {f['verdict']}\n" for f in data["findings"])
    return text


def _reading_rows(name: str, sec: dict) -> list:
    rows = [["term", name, k, *sec["terms"][k]] for k in TERMS]
    rows += [["total", name, k, *sec["totals"][k]] for k in TOTALS]
    rows += [["least_squares_force", name, f"{v} vs {n} (F_fwd, F_up, residual)", *e["force"],
              e["residual_norm"]] for v, per in sec["least_squares"].items() for n, e in per.items()]
    rows.append(["izz_about_com", name, "Izz_i - m_i(x_bar²+y_bar²)",
                 *[c["izz_com"] for c in sec["consistency"]["planar"]]])
    return rows


def audit_rows(data: dict) -> list:
    """CSV rows of the main numbers: section, reading, quantity, joints 2-4."""
    rows = [["section", "reading", "quantity", *JOINTS]]
    rows += [["published", "", n, *data["published"][n]] for n in PUBLISHED]
    for name, sec in data["readings"].items():
        rows += _reading_rows(name, sec)
    load = data["load_vector"]
    rows += [["load_vector", "", k, *load[k]]
             for k in ("eq14", "minus_jt_f", "difference", "outer_links_moment")]
    le = data["le_vs_ne"]
    rows += [["le_vs_ne", le["model"], k, *le[k]] for k in ("claimed_percent", "published_percent", "ours_percent")]
    return rows


def audit_report() -> Report:
    """The reproduction report: data for JSON, table text, CSV rows of the main numbers."""
    data = audit_data()
    return Report(data, audit_text(data), audit_rows(data))
