"""Bad actuator declarations and impossible poses: one clear error each, never a NaN; files and the CLI."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from conftest import DELETE, set_field

import backhoe
from backhoe.cli import main
from backhoe.exceptions import ActuatorPoseError, NoActuatorsError, ParameterError
from backhoe.model import params, presets


def _data(preset: str = "patel2014") -> dict:
    return params.to_dict(presets.preset(preset))


def _with(path: str, value, preset: str = "patel2014") -> dict:
    """The preset's data with one field set, or removed where ``value`` is KeyError."""
    return set_field(_data(preset), path, DELETE if value is KeyError else value)


BAD = [
    ("actuators.cylinders.boom.bore", KeyError, r"actuators\.cylinders\.boom\.bore: got missing"),
    ("actuators.cylinders.boom.colour", "red", r"actuators\.cylinders\.boom\.colour: got 'red', "
                                               r"expected no such field"),
    ("actuators.four_bar.assembly", "up", r"actuators\.four_bar\.assembly: got 'up', expected one of 'left', 'right'"),
    ("actuators.four_bar.length_JH", -0.2, r"actuators\.four_bar\.length_JH: got -0\.2, expected a number > 0"),
    ("actuators.cylinders.arm.rod_diameter", 0.06, r"actuators\.cylinders\.arm\.rod_diameter: got 0\.06, "
                                                   r"expected a number < bore"),
    ("actuators.cylinders.arm.bore", None, r"actuators\.cylinders\.arm\.bore: got null, "
                                           r"expected bore, rod_diameter and "
                                           r"working_pressure all numbers, or all null"),
    ("actuators.cylinders.arm.extended_length", 0.7, r"actuators\.cylinders\.arm\.extended_length: got 0\.7, "
                                                     r"expected a number > retracted_length"),
    ("actuators.cylinders.bucket.back_pressure", 25e6, r"back_pressure: got 25000000\.0, expected a number >= 0 "
                                                       r"and < working_pressure"),
    ("actuators.cylinders.boom.base_pin", [0.1], r"base_pin: got \[0\.1\], expected a point \[x, z\]"),
    ("actuators.cylinders.boom.working_pressure", float("nan"), r"working_pressure: got nan, expected a finite number"),
    ("actuators.cylinders.bucket.rod_pin", [0.0, 0.0], r"actuators\.cylinders\.bucket\.rod_pin: got \[0\.0, 0\.0\], "
                                                       r"expected no such field"),
    ("actuators.extra", {}, r"actuators\.extra: got \{\}, expected no such field"),
    # coinciding pins
    ("actuators.cylinders.boom.rod_pin", [0.0, 0.0], r"boom\.rod_pin: got \[0\.0, 0\.0\], expected a pin apart from "
                                                     r"the boom joint .* \(they coincide\)"),
    ("actuators.cylinders.arm.base_pin", [1.34658, 0.0], r"arm\.base_pin: .*apart from the arm joint"),
    ("actuators.four_bar.J", [0.72296, 0.0], r"four_bar\.J: .*apart from the bucket joint"),
    ("actuators.cylinders.bucket.base_pin", [0.637, -0.009], r"bucket\.base_pin: .*apart from the four-bar's J"),
    # a four-bar that never closes, one that closes over part of the range
    ("actuators.four_bar.length_HK", 2.0, r"actuators\.four_bar: .*closes somewhere in the bucket range "
                                          r".*closes nowhere"),
    # a cylinder that passes a dead point within its joint range: the boom's lines up C, B and D at 1.79 rad
    ("links.boom.joint_limits.upper", 2.0, r"actuators\.cylinders\.boom: .*moment arm keeps its sign over the boom "
                                           r"joint limits -1\.2\.\.2 rad \(it passes a dead point near 1\.79"),
    # strokes that contradict the joint limits
    ("actuators.cylinders.boom.extended_length", 1.2, r"actuators\.cylinders\.boom: got \[0\.785, 1\.2\], "
                                                      r"expected a stroke "
                                                      r"covering 0\.787.*1\.34.* boom joint limits -1\.2\.\.1\.6 rad"),
    ("links.arm.joint_limits.lower", -3.6, r"actuators\.cylinders\.arm: .*arm joint limits -3\.6\.\.-0\.3 rad"),
]


@pytest.mark.parametrize("path, value, message", BAD, ids=[b[0] + ("-" + str(b[1]))[:12] for b in BAD])
def test_each_bad_declaration_is_one_clear_error(path, value, message):
    with pytest.raises(ParameterError, match=message):
        params.from_dict(_with(path, value))


def _short_h_link() -> dict:
    """exactmpc with an H-link of 0.22 m: it cannot close at bucket angles 1.38..1.60 rad, beyond the limits."""
    data = _with("actuators.four_bar.length_HK", 0.22, preset="exactmpc")
    data["actuators"]["cylinders"]["bucket"].update(retracted_length=0.80, extended_length=1.30)
    return data


def test_a_four_bar_that_cannot_close_inside_the_joint_range_is_an_error():
    data = _short_h_link()
    data["links"]["bucket"]["joint_limits"]["upper"] = 1.5
    with pytest.raises(ParameterError, match=r"actuators\.four_bar: .*closes over the bucket range -2\.866\.\.1\.5 rad "
                                             r"\(it cannot close at bucket angles 1\.37.*\.\.1\.5 rad\)"):
        params.from_dict(data)


def test_errors_in_a_file_name_the_file(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(_with("actuators.cylinders.arm.bore", "wide")), encoding="utf-8")
    with pytest.raises(ParameterError, match=r"parameter file .*bad\.json: "
                                             r"actuators\.cylinders\.arm\.bore: got 'wide'"):
        params.load(path)


def test_actuators_are_optional_and_round_trip():
    data = _data()
    del data["actuators"]
    bare = params.from_dict(data)
    assert bare.actuators is None and "actuators" not in params.to_dict(bare)
    for preset in ("patel2014", "exactmpc"):
        full = presets.preset(preset)
        assert params.from_dict(json.loads(params.dumps(full))) == full


def test_back_pressure_may_be_left_out():
    data = _with("actuators.cylinders.arm.back_pressure", KeyError)
    assert params.from_dict(data).actuators.cylinder("arm").back_pressure == 0.0


def test_params_command_writes_the_actuators(tmp_path, capsys):
    out = tmp_path / "exactmpc.json"
    assert main(["params", "--preset", "exactmpc", "-o", str(out)]) == 0
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["actuators"]["cylinders"]["boom"]["bore"] is None
    assert data["actuators"]["four_bar"]["assembly"] == "left"
    bh = backhoe.load_model(params=str(out))
    np.testing.assert_allclose(backhoe.cylinder_lengths(bh, [0, 0.5, -1, -0.5]),
                               backhoe.cylinder_lengths(backhoe.load_model("exactmpc"), [0, 0.5, -1, -0.5]))


# --------------------------------------------------------------------------
# Impossible poses and models without actuators


def test_four_bar_that_cannot_close_names_the_samples():
    bh = backhoe.load_model(params=params.from_dict(_short_h_link()))
    q = np.zeros((4, 4))
    q[:, 3] = [-0.5, 1.45, -0.4, 1.5]  # beyond the bucket's upper limit 0.7839 rad, where the H-link is too short
    with pytest.raises(ActuatorPoseError, match=r"bucket cylinder: the bucket four-bar cannot close "
                                                r"\(sample 1: bucket = 1\.45 rad; sample 3: bucket = 1\.5 rad\)"):
        backhoe.cylinder_lengths(bh, q)
    with pytest.raises(ActuatorPoseError, match="cannot close"):
        backhoe.cylinder_forces(bh, q, q * 0, q * 0, method="force_balance")


def test_out_of_stroke_is_reported_per_sample_by_name():
    bh = backhoe.load_model("patel2014")
    q = np.array([[0.0, 0.2, -1.5, -0.5], [0.0, 1.9, -1.5, -0.5], [0.0, 0.2, -3.4, -0.5]])
    findings = backhoe.stroke_findings(bh, q)
    assert len(findings) == 2
    assert findings[0].startswith("sample 1: boom cylinder out of stroke: length 1.3")
    assert "(boom = 1.9 rad)" in findings[0]
    assert findings[1].startswith("sample 2: arm cylinder out of stroke") and "(arm = -3.4 rad)" in findings[1]
    forces = backhoe.cylinder_forces(bh, q, q * 0, q * 0)
    assert np.all(np.isfinite(forces))


def test_a_length_no_pose_has_is_named():
    bh = backhoe.load_model("patel2014")
    with pytest.raises(ActuatorPoseError, match=r"arm cylinder: no pose of the linkage "
                                                r"has a arm cylinder length of 5 m"):
        backhoe.joint_angles_from_lengths(bh, [1.0, 5.0, 0.6])


def test_a_dead_point_is_an_error_not_an_infinity():
    bh = backhoe.load_model("patel2014")
    # the boom cylinder C -> D is at a dead point when D, B and C line up: find that angle and ask there
    c, d = np.array([0.855 - 0.2, -0.44 - 0.4]), np.array([0.255, 0.12])
    dead = np.arctan2(c[1], c[0]) - np.arctan2(d[1], d[0]) + np.pi
    for method in ("newton_euler", "force_balance"):
        with pytest.raises(ActuatorPoseError, match=r"boom cylinder: moment arm .* m \(a dead point\)"):
            backhoe.cylinder_forces(bh, [0.0, dead, -1.5, -0.5], np.zeros(4), np.zeros(4), method=method)
    q = np.array([[0.0, 0.3, -1.5, -0.5], [0.0, dead, -1.5, -0.5]])
    with pytest.raises(ActuatorPoseError, match=r"moment arm .* m at sample 1 \(a dead point\)"):
        backhoe.cylinder_forces(bh, q, q * 0, q * 0, method="force_balance")


@pytest.mark.parametrize("call", [
    lambda bh: backhoe.cylinder_lengths(bh, np.zeros(bh.nq)),
    lambda bh: backhoe.joint_torque_limits(bh, np.zeros(bh.nq)),
    lambda bh: backhoe.tool_forces(bh),
])
def test_a_model_without_actuators_says_so(call):
    data = _data()
    del data["actuators"]
    bh = backhoe.load_model(params=params.from_dict(data))
    with pytest.raises(NoActuatorsError, match=r"model 'patel2014' \(parameters patel2014\) declares no actuators"):
        call(bh)


def test_bad_state_shapes_are_state_errors():
    bh = backhoe.load_model("patel2014")
    with pytest.raises(backhoe.StateError, match=r"q: got shape \(3,\), expected shape \(\.\.\., 4\)"):
        backhoe.cylinder_lengths(bh, [0.0, 0.1, 0.2])
    with pytest.raises(backhoe.StateError, match="tip_force"):
        backhoe.cylinder_forces(bh, np.zeros(4), np.zeros(4), np.zeros(4), tip_force=[1.0, 2.0])
    with pytest.raises(backhoe.UnknownNameError, match="force_balance"):
        backhoe.cylinder_forces(bh, np.zeros(4), np.zeros(4), np.zeros(4), method="virtual")


# --------------------------------------------------------------------------
# Command line


def _run(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_actuators_json_has_the_design_keys(capsys):
    code, out, err = _run(["actuators", "--state", "paper", "--load", "paper", "--format", "json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert set(data["cylinders"]) == {"boom", "arm", "bucket"}
    bare = {"length", "velocity", "moment_arm", "force", "pressure_head", "pressure_rod", "flow", "power"}  # deprecated
    with_unit = {"length_m", "velocity_m_s", "moment_arm_m", "force_N", "pressure_head_Pa", "pressure_rod_Pa",
                 "flow_m3_s", "power_W"}
    assert set(data["cylinders"]["boom"]) == bare | with_unit
    assert all(isinstance(x, float) for c in data["cylinders"].values() for x in c.values())
    assert all(len(f) == 3 for f in data["pins"].values()) and "boom_joint_B" in data["pins"]
    assert data["max_rel_diff"] <= 1e-9


def test_actuators_of_a_boreless_machine_give_null_pressures(capsys):
    code, out, _ = _run(["actuators", "--preset", "exactmpc", "--q", "0.3,0.5,-1,-0.5", "--v", "0.5,0.1,0.2,0.3",
                         "--soil-force", "3000", "--format", "json"], capsys)
    assert code == 0
    assert "NaN" not in out
    boom = json.loads(out)["cylinders"]["boom"]
    assert boom["pressure_head"] is None and boom["flow"] is None and boom["force"] != 0.0


def test_actuators_csv_and_table(capsys):
    code, out, _ = _run(["actuators", "--load", "paper", "--format", "csv"], capsys)
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == "item,quantity,unit,value"
    assert any(line.startswith("boom,pressure_rod,Pa,") for line in lines)
    code, out, _ = _run(["actuators", "--load", "paper"], capsys)
    assert code == 0 and "p_rod [bar]" in out and "max rel diff" in out


@pytest.mark.parametrize("argv, fragment", [
    (["actuators", "--urdf", "urdf/backhoe_patel2014.urdf"], "declares no actuators"),
    (["toolforces", "--preset", "exactmpc"], "need the bucket cylinder's bore and working pressure"),
    (["actuators", "--method", "nope"], "unknown method 'nope'"),
])
def test_cli_errors_are_one_line_exit_2(argv, fragment, capsys, monkeypatch):
    from pathlib import Path
    monkeypatch.chdir(Path(__file__).resolve().parent.parent)
    code, out, err = _run(argv, capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err, err


def test_cli_names_a_pose_where_the_four_bar_cannot_close(tmp_path, capsys):
    path = tmp_path / "short.json"
    path.write_text(json.dumps(_short_h_link()), encoding="utf-8")
    code, out, err = _run(["actuators", "--params", str(path), "--q", "0,0.5,-1,1.5"], capsys)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "bucket cylinder: the bucket four-bar cannot close (bucket = 1.5 rad)" in err


@pytest.mark.slow  # two PNGs through matplotlib
def test_toolforces_json_and_plot(tmp_path, capsys):
    png = tmp_path / "tf.png"
    code, out, err = _run(["toolforces", "--samples", "31", "--plot", str(png), "--format", "json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["paper_breakout_force_N"] == 7626.0
    assert data["bucket_cylinder"]["max_N"] == pytest.approx(data["bucket_max_over_paper"] * 7626.0)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = tmp_path / "again.png"
    _run(["toolforces", "--samples", "31", "--plot", str(again)], capsys)
    assert again.read_bytes() == png.read_bytes()  # deterministic


def test_actuators_output_is_deterministic(capsys):
    first = _run(["actuators", "--load", "paper", "--format", "json"], capsys)[1]
    assert _run(["actuators", "--load", "paper", "--format", "json"], capsys)[1] == first
    assert copy.deepcopy(json.loads(first)) == json.loads(first)
