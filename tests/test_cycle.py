"""`backhoe cycle`: soil profile, agreement of the methods along the cycle, JSON, CSV, PNG."""

from __future__ import annotations

import csv
import io
import json
import math
import sys

import numpy as np
import pytest
from conftest import run as run_cli

import backhoe
from backhoe.motion import cycle as cy
from backhoe.motion.trajectory import paper_cycle
from backhoe.paper.state import PAPER_A, PAPER_Q, PAPER_V
from backhoe.progress import Progress
from backhoe.reports.compare import compare_report, default_methods
from backhoe.reports.cycle_eval import evaluate_cycle
from backhoe.soil import PAPER_LOAD

SAMPLES = 120


@pytest.fixture(scope="module")
def model():
    return backhoe.load_model("patel2014")


@pytest.fixture(scope="module")
def result(model):
    return evaluate_cycle(model, default_methods(model), SAMPLES, progress=Progress(enabled=False))


def run(capsys, *argv):
    return run_cli(capsys, "cycle", *argv)


# --------------------------------------------------------------------------
# The soil force profile


def test_soil_profile_contact_is_where_the_teeth_are_below_ground(model):
    cycle = paper_cycle()
    profile = cy.soil_profile(model.chain, cycle)
    assert profile.contact_start < profile.breakout_time < profile.contact_end
    # the crossings are on the ground plane
    for t in (profile.contact_start, profile.contact_end):
        assert cy.teeth_height_at(model.chain, cycle, np.array(t)) == pytest.approx(profile.ground_z, abs=1e-9)
    t = np.linspace(cycle.trajectory.start, cycle.trajectory.end, 2001)
    z = cy.teeth_height_at(model.chain, cycle, t)
    inside = (t > profile.contact_start) & (t < profile.contact_end)
    assert np.all(z[inside] < profile.ground_z)


def test_soil_force_zero_outside_contact_full_at_breakout(model):
    cycle = paper_cycle()
    profile = cy.soil_profile(model.chain, cycle)
    t = np.linspace(cycle.trajectory.start, cycle.trajectory.end, 3001)
    q = cycle.trajectory.evaluate(t)[0]
    force = profile.force(model.chain, t, q)
    outside = (t < profile.contact_start) | (t > profile.contact_end)
    assert np.all(force[outside] == 0.0)
    magnitude = np.linalg.norm(force, axis=-1)
    assert np.all(magnitude <= PAPER_LOAD.resistive_force * (1 + 1e-12))
    t_b = np.array(cycle.breakout_time)
    f_b = profile.force(model.chain, t_b, cycle.trajectory.evaluate(t_b)[0])
    assert np.linalg.norm(f_b) == pytest.approx(PAPER_LOAD.resistive_force, rel=1e-12)
    # continuous: the ramps start and end at zero
    factor = profile.factor(np.array([profile.contact_start, profile.contact_end]))
    np.testing.assert_allclose(factor, 0.0, atol=1e-12)


def test_soil_profile_needs_the_teeth_in_the_ground(model):
    with pytest.raises(backhoe.BackhoeError, match="above the ground"):
        cy.soil_profile(model.chain, paper_cycle(), ground_z=-1.0)


# --------------------------------------------------------------------------
# Evaluation


def test_methods_agree_along_the_cycle(result):
    if len(result.methods) < 2:
        pytest.skip(f"only {result.methods} available")
    assert result.max_rel_diff <= 1e-9
    for pair, diff in result.pairs.items():
        assert diff["rel"] <= 1e-9, pair


def test_breakout_torques_equal_compare_at_the_paper_state(model, result):
    """The cycle's breakout instant is Table I's state: same torques as `backhoe compare`."""
    report = compare_report(model, PAPER_Q, PAPER_V, PAPER_A, result.methods, PAPER_LOAD)
    for method in result.methods:
        expected = np.array(report.data["tau"][method])
        got = result.breakout["tau"][method]
        assert np.max(np.abs(got - expected)) <= 1e-9 * np.max(np.abs(expected))
    assert result.breakout["max_state_diff"] < 1e-12


def test_result_shapes(result):
    n, nq = SAMPLES, 4
    assert result.time.shape == (n,)
    assert result.q.shape == result.v.shape == result.a.shape == (n, nq)
    assert result.force.shape == (n, 3)
    assert all(t.shape == (n, nq) for t in result.tau.values())


def test_not_a_backhoe_is_refused():
    from conftest import erd_urdf
    try:
        path = erd_urdf("double_pendulum")
    except Exception:  # example-robot-data not installed
        pytest.skip("example-robot-data is not installed")
    other = backhoe.load_model(urdf=path)
    with pytest.raises(backhoe.BackhoeError, match="swing, boom, arm, bucket"):
        evaluate_cycle(other, ["newton_euler"], 10)


# --------------------------------------------------------------------------
# Progress


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_only_on_a_terminal(model):
    quiet, loud = io.StringIO(), _Terminal()
    Progress(quiet)("working")
    assert quiet.getvalue() == ""
    progress = Progress(loud)
    evaluate_cycle(model, ["newton_euler"], 1200, progress=progress)
    assert "cycle: newton_euler (1/1)" in loud.getvalue()
    assert loud.getvalue().endswith("\r\x1b[K")  # the status line is cleared at the end


def test_cli_is_silent_on_stderr_when_not_a_terminal(capsys):
    code, out, err = run(capsys, "--samples", "20")
    assert code == 0
    assert "cycle:" not in err and "\r" not in err


# --------------------------------------------------------------------------
# CLI: table, JSON, CSV


def test_cli_json(capsys, model):
    code, out, err = run(capsys, "--samples", "40", "--format", "json")
    assert code == 0
    data = json.loads(out)
    methods = list(default_methods(model))
    assert data["model"] == "patel2014" and data["methods"] == methods
    assert data["samples"] == 40
    assert data["duration_s"] == pytest.approx(13.07)
    assert data["breakout_time_s"] == pytest.approx(7.54)
    joints = data["joints"]
    assert joints == ["swing", "boom", "arm", "bucket"]
    for method in methods:
        for joint in joints:
            peak = data["peak_torque"][method][joint]
            assert set(peak) == {"tau_Nm", "time_s"}
            assert 0.0 <= peak["time_s"] <= data["duration_s"]
    if len(methods) > 1:
        assert data["max_rel_diff"] <= 1e-9
    assert data["max_abs_diff"] >= 0.0
    assert data["warnings"] == []
    assert data["csv_columns"][0] == "t"
    # the boom's peak is the largest: it carries the soil load the longest lever
    peaks = {j: abs(data["peak_torque"][methods[0]][j]["tau_Nm"]) for j in joints}
    assert max(peaks, key=peaks.get) == "boom"


def test_cli_table(capsys):
    code, out, err = run(capsys, "--samples", "30")
    assert code == 0
    assert "peak torque" in out and "max rel diff" in out and "at the breakout" in out
    for joint in ("boom", "arm", "bucket"):
        assert joint in out


def documented_columns(joints, methods):
    return (["t"] + [f"q_{j}" for j in joints] + [f"v_{j}" for j in joints] + [f"a_{j}" for j in joints]
            + ["Fx", "Fy", "Fz"] + [f"tau_{m}_{j}" for m in methods for j in joints]
            + ["F_boom", "F_arm", "F_bucket"]  # the model's cylinders (the preset declares bores)
            + [f"p_{side}_{c}" for c in ("boom", "arm", "bucket") for side in ("head", "rod")])


def test_cli_csv_file_parses_with_documented_columns(capsys, tmp_path, model):
    path = tmp_path / "cycle.csv"
    code, out, err = run(capsys, "--samples", "25", "--csv", str(path), "--format", "json")
    assert code == 0
    assert f"wrote {path}" in err
    joints, methods = list(model.joint_names), list(default_methods(model))
    with open(path, newline="") as stream:
        reader = csv.DictReader(stream)
        assert reader.fieldnames == documented_columns(joints, methods)
        rows = [{k: float(v) for k, v in row.items()} for row in reader]
    assert len(rows) == 25
    t = np.array([r["t"] for r in rows])
    assert t[0] == 0.0 and t[-1] == pytest.approx(13.07) and np.all(np.diff(t) > 0)
    # the columns are what they say: q matches the trajectory, F the soil profile
    cycle = paper_cycle()
    q = cycle.trajectory.evaluate(t)[0]
    for i, joint in enumerate(joints):
        np.testing.assert_allclose([r[f"q_{joint}"] for r in rows], q[:, i], rtol=0, atol=1e-15)
    force = np.array([[r["Fx"], r["Fy"], r["Fz"]] for r in rows])
    assert np.max(np.linalg.norm(force, axis=1)) <= PAPER_LOAD.resistive_force
    assert np.all(force[t < 3.0] == 0.0)
    data = json.loads(out)
    assert data["files"]["csv"] == str(path)
    for method in methods:  # peaks in the JSON are the largest of the CSV's and the breakout's
        for i, joint in enumerate(joints):
            column = np.array([r[f"tau_{method}_{joint}"] for r in rows]
                              + [data["breakout"]["tau"][method][i]])
            peak = data["peak_torque"][method][joint]
            assert peak["tau_Nm"] == column[np.argmax(np.abs(column))]
            assert peak["time_s"] == np.append(t, data["breakout_time_s"])[np.argmax(np.abs(column))]


def test_cli_csv_on_stdout_equals_the_file(capsys, tmp_path):
    path = tmp_path / "cycle.csv"
    code, out, _ = run(capsys, "--samples", "12", "--csv", str(path), "--format", "csv")
    assert code == 0
    assert out == path.read_text(encoding="utf-8")


def test_cli_csv_missing_folder(capsys, tmp_path):
    code, out, err = run(capsys, "--samples", "10", "--csv", str(tmp_path / "nowhere" / "x.csv"))
    assert code == 2
    assert "does not exist" in err and "Traceback" not in err


def test_cli_rejects_one_sample(capsys):
    code, _, err = run(capsys, "--samples", "1")
    assert code == 2 and "from 2 to 10,000,000" in err  # the range the help states


# --------------------------------------------------------------------------
# CLI: the plot


@pytest.mark.slow  # matplotlib
def test_cli_plot_png(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib.image as mpimg
    path = tmp_path / "cycle.png"
    code, out, err = run(capsys, "--samples", "80", "--plot", str(path))
    assert code == 0
    assert f"wrote {path}" in err
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 20_000
    image = mpimg.imread(str(path))
    assert image.ndim == 3 and image.shape[0] > 500 and image.shape[1] > 800
    assert float(np.var(image[..., :3])) > 1e-3  # not a single colour
    # deterministic: the same cycle gives the same bytes
    again = tmp_path / "again.png"
    assert run(capsys, "--samples", "80", "--plot", str(again))[0] == 0
    assert again.read_bytes() == data


def test_cli_plot_without_matplotlib_says_how_to_install(capsys, tmp_path, monkeypatch):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    csv_path = tmp_path / "c.csv"
    code, out, err = run(capsys, "--plot", str(tmp_path / "c.png"), "--csv", str(csv_path))
    assert code == 2
    assert "pip install backhoe[plot]" in err and "Traceback" not in err
    assert not csv_path.exists() and not (tmp_path / "c.png").exists()


def test_frame_positions_of_the_stretched_arm(model):
    """q = 0: every link along x, at the boom foot's height."""
    from backhoe.reports.plot import frame_positions
    p = frame_positions(model.chain, np.zeros(4))
    lengths = [0.0, 0.0, 1.34658, 0.72296, 0.547]
    np.testing.assert_allclose(p[:, 2], [0.0, 0.4, 0.4, 0.4, 0.4], atol=1e-12)
    np.testing.assert_allclose(p[1:, 0], 0.2 + np.cumsum(lengths)[1:], atol=1e-12)
    # boom raised by 90 degrees: the rest of the arm points up
    p = frame_positions(model.chain, np.array([0.0, math.pi / 2, 0.0, 0.0]))
    assert p[-1, 2] == pytest.approx(0.4 + 1.34658 + 0.72296 + 0.547)
    assert p[-1, 0] == pytest.approx(0.2, abs=1e-12)


# --------------------------------------------------------------------------
# The peak includes the breakout; the breakout's angles are shown as given


def test_peak_torque_is_at_least_the_breakout_torque(capsys, model):
    code, out, _ = run(capsys, "--samples", "200", "--format", "json")
    data = json.loads(out)
    for method in data["methods"]:
        for i, joint in enumerate(data["joints"]):
            peak = data["peak_torque"][method][joint]
            assert abs(peak["tau_Nm"]) >= abs(data["breakout"]["tau"][method][i])
    # on this cycle the boom's largest torque is the breakout's (the soil force peaks there)
    boom = data["peak_torque"][data["methods"][0]]["boom"]
    assert boom["time_s"] == data["breakout_time_s"]
    assert boom["tau_Nm"] == data["breakout"]["tau"][data["methods"][0]][1]


def test_breakout_angles_are_shown_as_table_i_gives_them(capsys):
    code, out, _ = run(capsys, "--samples", "20", "--format", "json")
    data = json.loads(out)
    assert data["breakout"]["q"] == list(PAPER_Q)  # 5.1569 and 6.2832, not wrapped
    np.testing.assert_allclose(np.array(data["breakout"]["cycle_q"])[2:] + 2 * np.pi, PAPER_Q[2:], atol=1e-12)
    code, out, _ = run(capsys, "--samples", "20")
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.split()[:1] in (["arm"], ["bucket"])}
    assert rows["arm"][1] == "5.1569" and rows["bucket"][1] == "6.2832"


def test_evaluate_cycle_prints_nothing_by_default(model, capsys):
    evaluate_cycle(model, ["newton_euler"], 600)
    assert capsys.readouterr().err == ""
