"""The symbolic check of the printed closed form (runs when sympy is installed).

* The verdicts of :func:`backhoe.paper.symbolic.check` (which printed terms are
  right, which differ, and how).
* The derivation itself, numerically: the derived M, H θ̇ and G against
  Pinocchio on the physical preset (so the reference is not the print).
* The print is transcribed once (:mod:`backhoe.paper.closed_form`): the
  symbolic check reads that very code (a change to it changes the verdict),
  and its sympy and numpy evaluations agree.
* The teeth Jacobian of the closed form is the derivative of the DH chain's
  teeth position.
* The canonical form on identities of its own.
"""

from __future__ import annotations

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

from conftest import pinocchio_reference as pinocchio_at_state  # noqa: E402

import backhoe  # noqa: E402
from backhoe.paper import closed_form  # noqa: E402
from backhoe.paper import printed as numeric  # noqa: E402
from backhoe.paper.parameters import paper_parameters  # noqa: E402

symbolic = pytest.importorskip("backhoe.paper.symbolic")
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("sympy_proof")]  # sympy: the proof once per process


@pytest.fixture(scope="module")
def result():
    return symbolic.check()


def statuses(result, group):
    return [e.status for e in result["entries"][group]]


def test_printed_m_and_h_are_the_trace_formulation(result):
    assert statuses(result, "M") == ["identical"] * 9
    assert statuses(result, "H") == ["identical"] * 9


def test_printed_g_is_the_negative_of_dv_dtheta_term_by_term(result):
    assert statuses(result, "G") == ["opposite sign"] * 3
    for entry in result["entries"]["G"]:
        assert entry.differences
        for _, printed, derived in entry.differences:
            assert printed == ("-" + derived if not derived.startswith("-") else derived[1:])


def test_printed_velocity_vector_changes_only_the_theta4_terms(result):
    assert statuses(result, "H_v printed vector") == ["differs", "differs", "identical"]
    for entry in result["entries"]["H_v printed vector"][:2]:
        for monomial, _, _ in entry.differences:
            # Only H_i4 (the last column, all m4 terms) meets the wrong θ̇2 instead of θ̇4.
            assert "m4" in monomial and ("dtheta4" in monomial or "dtheta2" in monomial)


def test_eq12_as_printed_would_change_the_off_diagonal_h(result):
    got = dict(zip(["H22", "H23", "H24", "H32", "H33", "H34", "H42", "H43", "H44"],
                   statuses(result, "H eq. 12 as printed")))
    assert {k for k, s in got.items() if s == "identical"} == {"H22", "H33", "H44"}


def test_eq6_third_diagonal_is_harmless_but_missing_mass_is_not(result):
    assert statuses(result, "M eq. 6 diagonal") == ["identical"] * 6
    assert statuses(result, "M eq. 6 no m") == ["differs"] * 6
    for entry in result["entries"]["M eq. 6 no m"]:
        for monomial, printed, _ in entry.differences:
            # Without the (4,4) m, exactly the m a_i a_j terms vanish.
            assert printed == "0" and "bar" not in monomial and "Izz" not in monomial


def test_christoffel_symbols_equal_the_second_derivative_trace_form(result):
    assert result["christoffel_equals_trace"]


def test_out_of_plane_parameters_cancel():
    names = {str(x) for x in symbolic.derive()["M"].free_symbols}
    assert not names & {"Ixx2", "Iyy2", "Ixx3", "Iyy3", "Ixx4", "Iyy4", "zbar2", "zbar3", "zbar4"}


def test_check_report_is_plain_data():
    import json
    data = symbolic.check_report()
    json.dumps(data)
    assert set(data["groups"]) == set(symbolic.GROUPS)


# --------------------------------------------------------------------------
# Numbers


def substitutions(pp, theta, theta_dot):
    """sympy symbol -> number for a parameter set in the paper's convention and one state."""
    out = {symbolic.symbols()["g"]: pp.g}
    for k, i in enumerate(symbolic.LINKS):
        values = {"m": pp.mass[k], "xbar": pp.x_bar[k], "ybar": pp.y_bar[k], "zbar": 0.0,
                  "Izz": pp.izz[k], "Ixx": 1.0, "Iyy": 2.0, "a": pp.length[k],
                  "C": np.cos(theta[k]), "S": np.sin(theta[k]), "dtheta": theta_dot[k]}
        out.update({symbolic.symbols()[f"{name}{i}"]: float(x) for name, x in values.items()})
    return out


def evaluate(expr, subs):
    symbols = list(subs)
    return np.array(sp.lambdify(symbols, expr, "numpy")(*[subs[x] for x in symbols]), dtype=float)


def pinocchio_reference(bh, q, v):
    ref = pinocchio_at_state(bh, q, v)
    return ref["M"][1:, 1:], ref["h"][1:], ref["g"][1:]


def test_derived_expressions_match_pinocchio():
    bh = backhoe.load_model("patel2014")
    pp = paper_parameters(bh.chain)
    der = symbolic.derive()
    dtheta = sp.Matrix([symbolic.symbols()[f"dtheta{i}"] for i in symbolic.LINKS])
    rng = np.random.default_rng(4)
    for _ in range(3):
        q = np.array([0.0, *rng.uniform(-2.0, 2.0, 3)])
        v = np.array([0.0, *rng.normal(size=3)])
        subs = substitutions(pp, q[1:], v[1:])
        mass, h, grav = pinocchio_reference(bh, q, v)
        np.testing.assert_allclose(evaluate(der["M"], subs), mass, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(evaluate(der["H"] * dtheta, subs).ravel(), h, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(evaluate(der["G"], subs).ravel(), grav, rtol=1e-12, atol=1e-10)


def test_sympy_and_numpy_evaluate_the_one_transcription_alike():
    bh = backhoe.load_model("patel2014-literal")
    pp = paper_parameters(bh.chain)
    pri = symbolic.printed()
    rng = np.random.default_rng(7)
    for _ in range(3):
        theta, theta_dot = rng.uniform(-3, 3, 3), rng.normal(size=3)
        subs = substitutions(pp, theta, theta_dot)
        np.testing.assert_allclose(evaluate(pri["M"], subs), numeric.mass_matrix_3(pp, theta), rtol=1e-12)
        np.testing.assert_allclose(evaluate(pri["H"], subs), numeric.h_matrix_3(pp, theta, theta_dot),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(evaluate(pri["G"], subs).ravel(), numeric.printed_gravity_3(pp, theta),
                                   rtol=1e-12)
        np.testing.assert_allclose(evaluate(pri["J"], subs), numeric.tip_jacobian(pp, theta), rtol=1e-12)
        printed_vector = evaluate(pri["velocity_vector"], subs).ravel()
        np.testing.assert_allclose(printed_vector, theta_dot[[0, 1, 0]])


def test_the_symbolic_check_reads_the_code_that_runs(monkeypatch):
    """A term slipped into closed_form's M23 (and so into method paper) shows up in the proof."""
    entries = closed_form.mass_matrix_entries
    a2 = symbolic.symbols()["a2"]

    def with_a_slip(pp, trig):
        m22, m23, *rest = entries(pp, trig)
        return (m22, m23 + pp.mass[2] * pp.length[0] * pp.length[2] * trig["3"][0], *rest)
    monkeypatch.setattr(closed_form, "mass_matrix_entries", with_a_slip)
    derived = symbolic.derive()["M"]
    slipped = symbolic.compare_expressions("M23", symbolic.printed()["M"][0, 1], derived[0, 1])
    assert slipped.status == "differs"
    assert [m for m, _, _ in slipped.differences] == [str(a2 * symbolic.symbols()["a4"] * symbolic.symbols()["m4"])]
    monkeypatch.undo()
    assert symbolic.compare_expressions("M23", symbolic.printed()["M"][0, 1], derived[0, 1]).status == "identical"


def test_teeth_jacobian_is_the_derivative_of_the_dh_chain():
    jac = symbolic.printed()["J"]
    expected = symbolic.teeth_jacobian()
    for r in range(2):
        for col in range(3):
            assert symbolic.canonical(jac[r, col] - expected[r, col]) == {}


def test_canonical_form_knows_the_identities():
    S = symbolic.symbols()
    assert symbolic.canonical(S["S2"] ** 2 + S["C2"] ** 2 - 1) == {}
    assert symbolic.canonical(symbolic.c("34") - (S["C3"] * S["C4"] - S["S3"] * S["S4"])) == {}
    assert symbolic.canonical(symbolic.s("234") ** 2 + symbolic.c("234") ** 2 - 1) == {}
    assert symbolic.canonical(S["S3"] ** 2) != {}
    assert symbolic.show_trig({k[-6:]: v for k, v in symbolic.canonical(-2 * symbolic.c("23")).items()}) \
        == "-2*cos(θ2+θ3)"
