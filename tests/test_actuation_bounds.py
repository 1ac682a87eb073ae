"""The actuation API at its bounds: plausible declarations, lengths the inverse can take, malformed inputs.

Every expected number here comes from the patel2014 preset's declaration
(backhoe/model/presets.py: strokes boom 0.785..1.345 m, arm 0.785..1.400 m,
bucket 0.490..0.830 m, joint limits boom -1.2..1.6, arm -3.1..-0.3, bucket
-2.8..0.8 rad, 20 MPa) or from the ranges of backhoe/model/actuators.py.
"""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import set_field

import backhoe
from backhoe.actuation import length_findings
from backhoe.cli import main
from backhoe.exceptions import ActuatorPoseError, NoActuatorsError, ParameterError, ResultError, StateError
from backhoe.model import actuators, params, presets

DESIGN = Path(__file__).resolve().parents[1] / "docs" / "DESIGN.md"
Q = [0.0, 0.3, -1.2, -0.8]  # a pose inside every joint range of patel2014


@pytest.fixture(scope="module")
def bh():
    return backhoe.load_model("patel2014")


def _with(path: str, value, preset: str = "patel2014") -> dict:
    return set_field(params.to_dict(presets.preset(preset)), path, value)


# --------------------------------------------------------------------------
# joint_angles_from_lengths: lengths > 0; out of stroke and past the limits are findings


@pytest.mark.parametrize("lengths, shown", [
    ([-1.0, -1.0, -0.6], r"-1 at \(0,\), -1 at \(1,\), -0\.6 at \(2,\)"),  # gave the angles of +1, +1, +0.6
    ([1.0, 1.0, 0.0], r"0 at \(2,\)"),
    ([[1.0, 1.0, 0.6], [1.0, -1.0, 0.6]], r"-1 at \(1, 1\)"),
])
def test_lengths_not_above_zero_are_refused_by_name(bh, lengths, shown):
    with pytest.raises(StateError, match=r"^lengths: got lengths <= 0 \(" + shown + r"\), "
                                         r"expected pin-to-pin lengths > 0 in m$"):
        backhoe.joint_angles_from_lengths(bh, lengths)
    with pytest.raises(StateError, match=r"^lengths: got lengths <= 0"):
        length_findings(bh, lengths)


def test_non_finite_lengths_are_refused_by_name(bh):
    with pytest.raises(StateError, match=r"^lengths: got non-finite values \(nan at \(1,\)\)"):
        backhoe.joint_angles_from_lengths(bh, [1.0, np.nan, 0.6])


def test_a_bucket_length_below_its_stroke_is_two_findings(bh):
    # 0.40 m is below the bucket stroke 0.49..0.83 m; the linkage still reaches it, at 1.85142 rad (the
    # inverse's own value, as before), past the bucket's upper limit 0.8 rad
    angles = backhoe.joint_angles_from_lengths(bh, [1.0, 1.0, 0.40])
    assert angles[2] == pytest.approx(1.85142, abs=1e-5)
    assert length_findings(bh, [1.0, 1.0, 0.40]) == [
        "bucket cylinder out of stroke: length 0.4 m outside 0.49..0.83 m",
        "bucket = 1.85142 rad outside its joint limits -2.8..0.8 rad (bucket cylinder length 0.4 m)"]


def test_lengths_in_stroke_past_the_joint_limits_are_findings(bh):
    # each stroke is a little longer than the lengths over its joint's range (0.1 mm rounding and more):
    # 0.786 m boom, 0.786 m arm and 0.491 m bucket are in stroke but just past a limit
    found = length_findings(bh, [0.786, 0.786, 0.491])
    assert [f.split(" = ")[0] for f in found] == ["boom", "arm", "bucket"]
    assert found[0].startswith("boom = -1.23089 rad outside its joint limits -1.2..1.6 rad")
    assert not any("out of stroke" in f for f in found)


def test_lengths_of_poses_within_the_limits_give_no_findings(bh):
    rng = np.random.default_rng(21)
    limits = [(j.limits.lower, j.limits.upper) for j in bh.chain.joints]
    q = np.column_stack([rng.uniform(lo, hi, 500) for lo, hi in limits])
    assert length_findings(bh, backhoe.cylinder_lengths(bh, q)) == []


def test_length_findings_name_the_samples_and_count_the_rest(bh):
    lengths = np.array([[1.0, 1.0, 0.6], [1.0, 1.0, 0.40], [1.0, 1.0, 0.40]])
    found = length_findings(bh, lengths, limit=2)
    assert found == ["sample 1: bucket cylinder out of stroke: length 0.4 m outside 0.49..0.83 m",
                     "sample 2: bucket cylinder out of stroke: length 0.4 m outside 0.49..0.83 m",
                     "... and 2 more samples out of stroke or past the joint limits"]


def test_a_huge_length_is_unreachable_without_a_numpy_warning(bh):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # it gave four RuntimeWarnings (overflow) before the error
        with pytest.raises(ActuatorPoseError, match=r"no pose of the linkage has a boom cylinder length of 1e\+308"):
            backhoe.joint_angles_from_lengths(bh, [1e308, 1.0, 0.6])


# --------------------------------------------------------------------------
# Plausible declarations


IMPLAUSIBLE = [
    ("actuators.cylinders.boom.bore", 1e6, r"bore: got 1000000\.0, expected a number in 0\.005\.\.1 m$"),
    ("actuators.cylinders.boom.bore", 75, r"bore: got 75\.0, expected a number in 0\.005\.\.1 m; "
                                          r"is it in mm\? 75 mm is 0\.075 m$"),
    ("actuators.cylinders.boom.bore", 0.001, r"bore: got 0\.001, expected a number in 0\.005\.\.1 m$"),
    ("actuators.cylinders.arm.rod_diameter", 35, r"rod_diameter: got 35\.0, expected a number in 0\.001\.\.1 m; "
                                                 r"is it in mm\?"),
    ("actuators.cylinders.arm.rod_diameter", 1e-4, r"rod_diameter: got 0\.0001, expected a number in 0\.001\.\.1 m$"),
    ("actuators.cylinders.boom.working_pressure", 200,
     r"working_pressure: got 200\.0, expected a number in 1e\+06\.\.1e\+08 Pa \(10\.\.1000 bar\); "
     r"is it in bar\? 200 bar is 2e\+07 Pa$"),
    ("actuators.cylinders.boom.working_pressure", 20,
     r"working_pressure: got 20\.0, expected .*; is it in bar or MPa\? 20 bar is 2e\+06 Pa, 20 MPa is 2e\+07 Pa$"),
    ("actuators.cylinders.boom.working_pressure", 2e9, r"working_pressure: got 2000000000\.0, expected a number in "
                                                       r"1e\+06\.\.1e\+08 Pa \(10\.\.1000 bar\)$"),
    ("actuators.cylinders.arm.extended_length", 1e5, r"arm\.extended_length: got 100000\.0, expected a number in "
                                                     r"0\.01\.\.50 m$"),
    ("actuators.cylinders.bucket.retracted_length", 490, r"bucket\.retracted_length: got 490\.0, expected a number "
                                                         r"in 0\.01\.\.50 m; is it in mm\? 490 mm is 0\.49 m$"),
    ("actuators.four_bar.length_JH", 224, r"four_bar\.length_JH: got 224\.0, expected a number in 0\.01\.\.50 m; "
                                          r"is it in mm\?"),
    ("actuators.four_bar.K", [75, 58], r"four_bar\.K\[0\]: got 75\.0, expected a coordinate in -50\.\.50 m; "
                                       r"is it in mm\?"),
    ("actuators.cylinders.boom.base_pin", [0.855, -1e6], r"boom\.base_pin\[1\]: got -1000000\.0, expected a "
                                                         r"coordinate in -50\.\.50 m$"),
]


@pytest.mark.parametrize("path, value, message", IMPLAUSIBLE, ids=[f"{p}={v}" for p, v, _ in IMPLAUSIBLE])
def test_an_implausible_declaration_is_refused_with_its_range(path, value, message):
    with pytest.raises(ParameterError, match=r"^actuators\..*" + message):
        params.from_dict(_with(path, value))


def test_a_boreless_machine_still_bounds_its_back_pressure():
    with pytest.raises(ParameterError, match=r"bucket\.back_pressure: got 1000000000\.0, expected a number >= 0 "
                                             r"and < 1e\+08 Pa$"):
        params.from_dict(_with("actuators.cylinders.bucket.back_pressure", 1e9, preset="exactmpc"))


def test_the_presets_lie_inside_every_range():
    for name in ("patel2014", "patel2014-literal", "exactmpc"):
        declared = presets.preset(name).actuators
        for c in declared.ordered:
            for value in (c.retracted_length, c.extended_length):
                assert actuators.LENGTH_RANGE[0] <= value <= actuators.LENGTH_RANGE[1]
            if c.bore is not None:
                assert actuators.BORE_RANGE[0] <= c.bore <= actuators.BORE_RANGE[1]
                assert c.working_pressure is not None
                lo, hi = actuators.WORKING_PRESSURE_RANGE
                assert lo <= c.working_pressure <= hi


def test_the_ranges_are_stated_in_the_design_notes():
    text = DESIGN.read_text(encoding="utf-8")
    section = text[text.index("## Actuation conventions"):text.index("## Simulation conventions")]
    for stated in ("5 mm", "1 m", "1 mm", "1..100 MPa", "10..1000 bar", "0.01..50 m", "±50 m", "back_pressure"):
        assert stated in section, stated


def test_the_cli_gives_one_line_for_a_pressure_in_bar(tmp_path, capsys):
    path = tmp_path / "bar.json"
    path.write_text(json.dumps(_with("actuators.cylinders.boom.working_pressure", 200)), encoding="utf-8")
    code = main(["actuators", "--params", str(path)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "working_pressure: got 200.0" in err and "is it in bar?" in err


# --------------------------------------------------------------------------
# Pin and four-bar errors name the offending values only (they gave the whole declaration, ~400 characters)


def test_a_four_bar_that_cannot_close_names_its_link_lengths_only():
    with pytest.raises(ParameterError) as caught:
        params.from_dict(_with("actuators.four_bar.length_HK", 2.0))
    message = str(caught.value)
    assert message.startswith("actuators.four_bar: got {'length_JH': 0.224, 'length_HK': 2.0}, expected a linkage "
                              "that closes somewhere in the bucket range -2.8..0.8 rad (it closes nowhere)")
    assert "assembly" not in message and len(message) < 200


def test_a_dead_point_names_the_cylinder_pins_only():
    with pytest.raises(ParameterError) as caught:
        params.from_dict(_with("links.boom.joint_limits.upper", 2.0))
    message = str(caught.value)
    assert message.startswith("actuators.cylinders.boom: got {'base_pin': [0.855, -0.44], 'rod_pin': [0.255, 0.12]}, "
                              "expected a cylinder whose moment arm keeps its sign")
    assert "bore" not in message and "working_pressure" not in message and len(message) < 250


# --------------------------------------------------------------------------
# The other public functions with malformed inputs


def _calls(model, state):
    """Each public actuation function asked at ``state`` (q, and v and a where it takes them)."""
    return {
        "cylinder_lengths": lambda: backhoe.cylinder_lengths(model, state),
        "cylinder_moment_arms": lambda: backhoe.cylinder_moment_arms(model, state),
        "cylinder_velocities": lambda: backhoe.cylinder_velocities(model, state, state),
        "cylinder_forces": lambda: backhoe.cylinder_forces(model, state, state, state),
        "force_balance": lambda: backhoe.cylinder_forces(model, state, state, state, method="force_balance"),
        "actuator_state": lambda: backhoe.actuator_state(model, state, state, state),
        "joint_torque_limits": lambda: backhoe.joint_torque_limits(model, state),
        "stroke_findings": lambda: backhoe.stroke_findings(model, state),
    }


@pytest.mark.parametrize("state, message", [
    ("abc", r"^q: got 'abc', expected numbers"),
    ([0.0, 0.3, -1.2], r"^q: got shape \(3,\), expected shape \(\.\.\., 4\)"),
    ([[0.0] * 4, [0.0] * 2], r"^q: got \[\[0\.0, 0\.0, 0\.0, 0\.0\], \[0\.0, 0\.0\]\], expected numbers"),
    ([0.0, np.nan, 0.0, 0.0], r"^q: got non-finite values \(nan at \(1,\)\)"),
    (None, r"^q: got shape \(\), expected shape"),
])
def test_every_function_refuses_a_malformed_state_by_name(bh, state, message):
    for call in _calls(bh, state).values():
        with pytest.raises(StateError, match=message):
            call()


def test_every_function_says_when_the_model_has_no_actuators():
    data = params.to_dict(presets.preset("patel2014"))
    del data["actuators"]
    bare = backhoe.load_model(params=params.from_dict(data))
    calls = _calls(bare, Q) | {"joint_angles_from_lengths": lambda: backhoe.joint_angles_from_lengths(bare, [1, 1, .6]),
                               "length_findings": lambda: length_findings(bare, [1.0, 1.0, 0.6])}
    for call in calls.values():
        with pytest.raises(NoActuatorsError, match="declares no actuators"):
            call()


@pytest.mark.parametrize("limit", ["10", None, -1, 2.5, True])
def test_a_bad_finding_limit_is_refused_by_name(bh, limit):
    # "10" and None gave a raw TypeError; -1, 2.5 and True were taken silently
    for call in (lambda: backhoe.stroke_findings(bh, Q, limit=limit),
                 lambda: length_findings(bh, [1.0, 1.0, 0.6], limit=limit)):
        with pytest.raises(StateError, match=r"^limit: got .*, expected an integer >= 0"):
            call()


def test_a_zero_limit_gives_only_the_count(bh):
    q = np.array([[0.0, 0.0, 3.0, 3.0]] * 2)  # arm 3 rad and bucket 3 rad: both cylinders out of stroke
    assert backhoe.stroke_findings(bh, q, limit=np.int64(0)) == ["... and 4 more samples out of stroke"]


@pytest.mark.parametrize("call, quantity", [
    # finite inputs whose results overflow float64: inf or NaN with RuntimeWarnings before, now one error
    (lambda bh: backhoe.cylinder_velocities(bh, [1e308] * 4, [1e308] * 4),  # the bucket's moment arm is 2 m there
     r"cylinder velocities by method 'linkage kinematics'"),
    (lambda bh: backhoe.cylinder_forces(bh, [1e308] * 4, [1e308] * 4, [1e308] * 4, method="force_balance"),
     r"cylinder forces by method 'force_balance'"),
    (lambda bh: backhoe.actuator_state(bh, Q, [1e150] * 4, np.zeros(4)), r"boom cylinder power by method 'hydraulics'"),
])
def test_results_that_overflow_are_one_error(bh, call, quantity):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ResultError, match="^" + quantity + r": got non-finite values"):
            call(bh)


def test_an_unknown_method_of_any_type_lists_the_methods(bh):
    for method in (["newton_euler"], None, "virtual"):
        with pytest.raises(backhoe.UnknownNameError, match=re.escape("force_balance")):
            backhoe.cylinder_forces(bh, Q, Q, Q, method=method)
