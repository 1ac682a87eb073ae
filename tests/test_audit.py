"""`backhoe audit`: each number against an independent computation here.

The references are Pinocchio (crba, nle, generalized gravity, frame
Jacobian, evaluated in this file), Table I, the published torques, hand
formulas (eq. 14, λ, the planar inertia shift) and numpy's least squares;
never the audit's own output or the ``paper`` backend.
"""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest
from conftest import pinocchio_reference

import backhoe
from backhoe import cli
from backhoe.model.presets import TABLE_I
from backhoe.paper.state import PAPER_A, PAPER_Q, PAPER_V, PUBLISHED_TAU
from backhoe.reports import audit
from backhoe.soil import PAPER_LOAD

# the audit runs the sympy check (seconds, once per process: with the other tests that need it, on one worker)
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("sympy_proof")]

Q, V, A = (np.array(x) for x in (PAPER_Q, PAPER_V, PAPER_A))
LINKS = ("boom", "arm", "bucket")
RTOL = 1e-10
READINGS = ["patel2014", "patel2014-literal"]


@pytest.fixture(scope="module")
def report():
    return audit.audit_report()


@pytest.fixture(scope="module")
def data(report):
    return report.data


# --------------------------------------------------------------------------
# Independent references


def soil_force():
    """docs/DESIGN.md's soil force at the paper state (swing at 0: forward = world x), world frame."""
    ft = PAPER_LOAD.resistive_force * math.cos(PAPER_LOAD.eta)
    fn = PAPER_LOAD.resistive_force * math.sin(PAPER_LOAD.eta)
    rho = PAPER_LOAD.digging_angle
    return np.array([ft * math.cos(rho) - fn * math.sin(rho), 0.0, ft * math.sin(rho) + fn * math.cos(rho)])


def pinocchio_at(name, q=Q, v=V):
    """M, h, g (joints 2-4) and the teeth Jacobian (3, 3) at the paper state, by Pinocchio."""
    ref = pinocchio_reference(backhoe.load_model(name), q, v)
    return {"M": ref["M"][1:, 1:], "h": ref["h"][1:], "g": ref["g"][1:], "J": ref["J"][:, 1:]}


def h_matrix_fd(name, step=1e-5):
    """The Christoffel H matrix (joints 2-4) from central differences of Pinocchio's M."""
    dm = []
    for k in range(1, 4):
        e = np.zeros(4)
        e[k] = step
        dm.append((pinocchio_at(name, Q + e)["M"] - pinocchio_at(name, Q - e)["M"]) / (2 * step))
    dm = np.array(dm)
    c = 0.5 * (np.einsum("kij->ijk", dm) + np.einsum("jik->ijk", dm) - dm)
    return np.einsum("ijk,k->ij", c, V[1:])


def eq14_by_hand():
    t2, t3, t4 = Q[1:]
    a2, a3, a4 = (TABLE_I[n]["length"] for n in LINKS)
    ft = PAPER_LOAD.resistive_force * math.cos(PAPER_LOAD.eta)
    fn = PAPER_LOAD.resistive_force * math.sin(PAPER_LOAD.eta)
    rho = PAPER_LOAD.digging_angle
    lam = t2 + t3 + t4 - 3 * math.pi - rho
    return np.array([a2 * (ft * math.sin(t2 - rho) - fn * math.cos(t2 - rho)),
                     a3 * (ft * math.sin(t2 + t3 - rho) - fn * math.cos(t2 + t3 - rho)),
                     a4 * (-ft * math.sin(lam) + fn * math.cos(lam))])


def expected_terms(name):
    ref = pinocchio_at(name)
    h_matrix = h_matrix_fd(name)
    printed_vector = np.array([V[1], V[2], V[1]])
    return {"M_a": ref["M"] @ A[1:], "H_v": ref["h"], "H_v_printed_vector": h_matrix @ printed_vector,
            "G": ref["g"], "G_printed": -ref["g"], "load_eq14": eq14_by_hand(),
            "load_jtf": -ref["J"].T @ soil_force()}


@pytest.fixture(scope="module")
def terms_by_reading():
    return {name: expected_terms(name) for name in READINGS}


def close(x, y, rtol=RTOL, atol=1e-9):
    np.testing.assert_allclose(np.asarray(x, dtype=float), np.asarray(y, dtype=float), rtol=rtol, atol=atol)


# --------------------------------------------------------------------------
# Published numbers and the state


def test_published_torques_and_state(data):
    for name, values in PUBLISHED_TAU.items():
        close(data["published"][name], values, rtol=0, atol=0)
    close(data["state"]["theta"], Q[1:], 0, 0)
    close(data["state"]["theta_dot"], V[1:], 0, 0)
    close(data["state"]["theta_ddot"], A[1:], 0, 0)
    assert data["state"]["resistive_force_N"] == 7626.0
    assert data["state"]["digging_angle_deg"] == pytest.approx(75.82, abs=1e-12)


# --------------------------------------------------------------------------
# Terms and totals per reading


@pytest.mark.parametrize("name", READINGS)
def test_each_term_of_eq43(data, terms_by_reading, name):
    got = data["readings"][name]["terms"]
    expected = terms_by_reading[name]
    assert set(got) == set(expected)
    for key, value in expected.items():
        rtol = 1e-6 if key == "H_v_printed_vector" else RTOL  # finite differences
        close(got[key], value, rtol=rtol, atol=1e-6 if key == "H_v_printed_vector" else 1e-9)


@pytest.mark.parametrize("name", READINGS)
def test_totals_and_their_distance_to_the_published_torques(data, terms_by_reading, name):
    t = terms_by_reading[name]
    expected = {"as_printed": t["M_a"] + t["H_v_printed_vector"] + t["G_printed"] + t["load_eq14"],
                "corrected_eq14": t["M_a"] + t["H_v"] + t["G"] + t["load_eq14"],
                "corrected_gprinted_eq14": t["M_a"] + t["H_v"] + t["G_printed"] + t["load_eq14"],
                "corrected_jtf": t["M_a"] + t["H_v"] + t["G"] + t["load_jtf"]}
    sec = data["readings"][name]
    assert set(sec["totals"]) == set(expected)
    for key, value in expected.items():
        close(sec["totals"][key], value, rtol=1e-9, atol=1e-6)
        for pub, values in PUBLISHED_TAU.items():
            diff = value - np.array(values)
            entry = sec["versus_published"][key][pub]
            close(entry["difference"], diff, rtol=1e-9, atol=1e-6)
            assert entry["norm"] == pytest.approx(np.linalg.norm(diff), rel=1e-9)
            assert entry["relative"] == pytest.approx(np.linalg.norm(diff) / np.linalg.norm(values), rel=1e-9)


def test_correct_model_total_is_what_pinocchio_gives_with_the_soil_force(data):
    bh = backhoe.load_model("patel2014")
    tau = backhoe.inverse_dynamics(bh, Q, V, A, method="pinocchio", tip_force=soil_force())
    close(data["readings"]["patel2014"]["totals"]["corrected_jtf"], tau[1:])


# --------------------------------------------------------------------------
# Physical consistency


@pytest.mark.parametrize("name", READINGS)
def test_planar_consistency_from_table_i(data, name):
    planar = data["readings"][name]["consistency"]["planar"]
    for k, link in enumerate(LINKS):
        row = TABLE_I[link]
        x_bar, y_bar = row["com"]
        if name == "patel2014":  # Izz is about the COM already
            expected = row["izz"]
        else:  # Izz about frame {i}, COM (x̄, ȳ) from it
            expected = row["izz"] - row["mass"] * (x_bar ** 2 + y_bar ** 2)
        assert planar[k]["link"] == link
        assert planar[k]["izz_com"] == pytest.approx(expected, rel=1e-9)
        assert planar[k]["consistent"] == (expected > 0)
    failing = {c["link"] for c in planar if not c["consistent"]}
    assert failing == (set() if name == "patel2014" else {"boom", "bucket"})


def test_three_d_findings_name_the_failing_links(data):
    assert data["readings"]["patel2014"]["consistency"]["findings"] == []
    findings = data["readings"]["patel2014-literal"]["consistency"]["findings"]
    assert {f["link"] for f in findings} == {"boom_link", "bucket_link"}
    assert all("not positive definite" in f["condition"] for f in findings)


# --------------------------------------------------------------------------
# The single force at the teeth


@pytest.mark.parametrize("name", READINGS)
def test_least_squares_force(data, terms_by_reading, name):
    ref = pinocchio_at(name)
    jac = ref["J"][[0, 2]]  # forward (world x at swing 0) and up rows
    t = terms_by_reading[name]
    bases = {"correct": t["M_a"] + t["H_v"] + t["G"],
             "as_printed": t["M_a"] + t["H_v_printed_vector"] + t["G_printed"]}
    for variant, base in bases.items():
        for pub, values in PUBLISHED_TAU.items():
            target = base - np.array(values)  # Jᵀ F should equal this
            force, *_ = np.linalg.lstsq(jac.T, target, rcond=None)
            residual = np.linalg.norm(jac.T @ force - target)
            got = data["readings"][name]["least_squares"][variant][pub]
            rtol = 1e-6 if variant == "as_printed" else 1e-9
            close(got["force"], force, rtol=rtol, atol=1e-6)
            assert got["magnitude"] == pytest.approx(np.hypot(*force), rel=rtol)
            assert got["angle_deg"] == pytest.approx(math.degrees(math.atan2(force[1], force[0])), rel=rtol)
            assert got["residual_norm"] == pytest.approx(residual, rel=rtol)
            assert got["residual_relative"] == pytest.approx(residual / np.linalg.norm(values), rel=rtol)
            # No force reproduces the published torques: more than 10 N·m are left.
            assert residual > 10.0


# --------------------------------------------------------------------------
# Eq. (14) against -Jᵀ F


def test_load_vector_and_what_its_difference_is_made_of(data):
    load = data["load_vector"]
    jtf = -pinocchio_at("patel2014")["J"].T @ soil_force()
    eq14 = eq14_by_hand()
    close(load["eq14"], eq14)
    close(load["minus_jt_f"], jtf)
    close(load["difference"], eq14 - jtf, atol=1e-8)
    # -Jᵀ F at joint i is the moment through link i plus -Jᵀ F at joint i+1.
    outer = np.array([jtf[1], jtf[2], 0.0])
    close(load["outer_links_moment"], outer)
    close(load["segment_moments"], jtf - outer)
    close(load["eq14_minus_own_link"], eq14 - (jtf - outer), atol=1e-8)
    assert load["decomposition_residual"] < 1e-8
    close(load["force_world"], soil_force())


def test_lambda(data):
    lam = math.degrees(sum(PAPER_Q[1:]) - 3 * math.pi - math.radians(75.82))
    assert data["load_vector"]["lambda_deg"] == pytest.approx(lam, rel=1e-12)
    assert data["load_vector"]["lambda_tabulated_deg"] == 54.63


# --------------------------------------------------------------------------
# The L-E / N-E claim, the closed form against Pinocchio


def test_le_vs_ne(data):
    le_ne = data["le_vs_ne"]
    le, ne = (np.array(PUBLISHED_TAU[n]) for n in ("lagrange_euler", "koivo_newton_euler"))
    close(le_ne["published_percent"], 100 * np.abs(le - ne) / np.abs(le))
    np.testing.assert_allclose(le_ne["claimed_percent"], le_ne["published_percent"], atol=0.005)
    bh = backhoe.load_model("patel2014")
    tau = backhoe.inverse_dynamics(bh, Q, V, A, method="pinocchio", tip_force=soil_force())[1:]
    close(le_ne["ours"]["lagrange_euler"], tau)
    close(le_ne["ours"]["newton_euler"], tau)
    assert le_ne["ours_max_abs_diff"] < 1e-8
    assert np.all(np.asarray(le_ne["ours_percent"]) < 1e-10)


def test_closed_form_agrees_with_pinocchio(data):
    assert data["paper_vs_pinocchio"]["no_load"] < 1e-10
    assert data["paper_vs_pinocchio"]["load_minus_jt_f"] < 1e-10


def test_symbolic_section(data):
    pytest.importorskip("sympy")
    groups = data["symbolic"]["groups"]
    assert groups["M"]["summary"] == {"identical": 9}
    assert groups["H"]["summary"] == {"identical": 9}
    assert groups["G"]["summary"] == {"opposite sign": 3}
    assert data["symbolic"]["christoffel_equals_trace"] is True


# --------------------------------------------------------------------------
# Findings and renderings


def test_findings_are_one_sentence_each(data):
    ids = [f["id"] for f in data["findings"]]
    assert ids == ["reproduction", "consistency", "gravity_sign", "velocity_vector", "load_vector",
                   "single_force", "le_vs_ne", "closed_form_vs_pinocchio", "symbolic", "lambda"]
    for f in data["findings"]:
        text = f["verdict"]
        assert text.endswith(".") and "\n" not in text


def test_findings_quote_independent_numbers(data, terms_by_reading):
    verdicts = {f["id"]: f["verdict"] for f in data["findings"]}
    diff = eq14_by_hand() - (-pinocchio_at("patel2014")["J"].T @ soil_force())
    assert f"{diff[0]:,.1f}" in verdicts["load_vector"] and f"{diff[1]:,.1f}" in verdicts["load_vector"]
    g = terms_by_reading["patel2014"]["G"]
    assert f"{2 * abs(g[0]):,.1f}" in verdicts["gravity_sign"]
    for link in ("boom", "bucket"):  # the links the literal reading makes impossible
        row = TABLE_I[link]
        izz_com = row["izz"] - row["mass"] * (row["com"][0] ** 2 + row["com"][1] ** 2)
        assert izz_com < 0 and f"{izz_com:.3f}" in verdicts["consistency"]
    assert "Not reproduced" in verdicts["reproduction"]


def test_cli_renders_table_json_and_csv(capsys):
    assert cli.main(["audit", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["findings"] and out["published"]["lagrange_euler"] == list(PUBLISHED_TAU["lagrange_euler"])
    assert cli.main(["audit", "--format", "csv"]) == 0
    rows = list(csv.reader(io.StringIO(capsys.readouterr().out)))
    assert rows[0] == ["section", "reading", "quantity", "boom", "arm", "bucket"]
    assert ["published", "", "lagrange_euler", "-10518.0", "-5346.0", "-3788.0"] in rows
    assert cli.main(["audit"]) == 0
    text = capsys.readouterr().out
    assert "backhoe audit" in text and "## Findings" in text


def test_report_is_deterministic(report):
    from backhoe.reports.report import render
    again = audit.audit_report()
    for fmt in ("table", "json", "csv"):
        assert render(again, fmt) == render(report, fmt)
