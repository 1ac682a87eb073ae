"""The validation layer and the shared geometry helpers, one malformed input at a time.

* :mod:`backhoe.validation`: states (shape, non-finite entries named with
  their index), broadcasting (both shapes named), the tip force, results that
  overflowed, sample labels, JSON numbers and objects.
* :mod:`backhoe.geometry`: cos_sin against numpy, wrap_angle (range,
  identity), the planar rotation, the URDF roll-pitch-yaw, the tip position
  against the chain's frame positions and against the preset's lengths.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import backhoe
from backhoe import geometry
from backhoe.exceptions import MISSING, ParameterError, ResultError, StateError
from backhoe.model import params, presets
from backhoe.validation import (
    as_state,
    as_tip_force,
    broadcast_states,
    finite_result,
    json_number,
    json_object,
    non_finite_entries,
    sample_label,
    sample_name,
    sum_is_finite,
)

# --------------------------------------------------------------------------
# States


def test_a_valid_state_is_float64_and_float64_input_is_not_copied():
    state = np.array([0.1, 0.2, 0.3, 0.4])
    assert as_state(state, "q", 4) is state
    assert as_state([1, 2, 3, 4], "q", 4).dtype == np.float64


@pytest.mark.parametrize("value, found", [
    ([0.0, 0.0, 0.0], r"shape \(3,\)"),
    (np.zeros((2, 5)), r"shape \(2, 5\)"),
    (1.0, r"shape \(\)"),
])
def test_a_state_of_the_wrong_shape_names_the_field_and_the_shape(value, found):
    with pytest.raises(StateError, match=rf"^q: got {found}, expected shape \(\.\.\., 4\), one value per joint$"):
        as_state(value, "q", 4)


def test_a_state_that_is_not_numbers_is_named():
    with pytest.raises(StateError, match=r"^v: got 'fast', expected numbers, shape \(\.\.\., 4\)$"):
        as_state("fast", "v", 4)


def test_what_the_last_axis_holds_is_in_the_message():
    with pytest.raises(StateError, match=r"expected shape \(\.\.\., 3\), a world force"):
        as_state([1.0, 2.0], "tip_force", 3, per="a world force (Fx, Fy, Fz) in N")


def test_a_non_finite_entry_is_named_with_its_index():
    q = np.zeros((2, 4))
    q[1, 2] = np.nan
    with pytest.raises(StateError, match=r"^q: got non-finite values \(nan at \(1, 2\)\), expected finite numbers$"):
        as_state(q, "q", 4)


def test_only_the_first_three_non_finite_entries_are_listed():
    a = np.full(4, np.inf)
    with pytest.raises(StateError, match=r"\(inf at \(0,\), inf at \(1,\), inf at \(2,\), \.\.\.\)"):
        as_state(a, "a", 4)


def test_large_finite_entries_whose_sum_overflows_are_valid():
    big = np.full(4, 1e308)
    assert not sum_is_finite(big)  # the quick test fails: the exact one decides
    assert as_state(big, "q", 4) is big
    assert non_finite_entries(big) == ""


def test_the_quick_finite_test_on_few_and_many_entries():
    assert sum_is_finite(np.zeros(4)) and sum_is_finite(np.zeros(1000))
    assert not sum_is_finite(np.array([0.0, np.nan])) and not sum_is_finite(np.r_[np.zeros(999), np.inf])


# --------------------------------------------------------------------------
# Broadcasting and the tip force


def test_states_of_one_shape_are_returned_as_they_are():
    q, v = np.zeros((3, 4)), np.ones((3, 4))
    batch, (q_out, v_out) = broadcast_states({"q": q, "v": v}, 4)
    assert batch == (3,) and q_out is q and v_out is v


def test_states_broadcast_to_one_batch_shape():
    batch, (q, v) = broadcast_states({"q": np.zeros((2, 1, 4)), "v": np.zeros((5, 4))}, 4)
    assert batch == (2, 5) and q.shape == v.shape == (2, 5, 4)


def test_a_broadcast_failure_names_both_shapes():
    with pytest.raises(StateError, match=r"^state: got q \(2, 4\), v \(3, 4\), expected batch shapes that broadcast"):
        broadcast_states({"q": np.zeros((2, 4)), "v": np.zeros((3, 4))}, 4)


def test_one_bad_state_of_several_is_the_one_named():
    with pytest.raises(StateError, match=r"^a: got shape \(3,\)"):
        broadcast_states({"q": np.zeros(4), "v": np.zeros(4), "a": np.zeros(3)}, 4)


def test_no_tip_force_stays_none():
    assert as_tip_force(None, (7,)) is None


def test_one_tip_force_broadcasts_to_the_batch():
    force = as_tip_force([1.0, 2.0, 3.0], (2, 5))
    assert force.shape == (2, 5, 3) and np.all(force[1, 4] == [1.0, 2.0, 3.0])


@pytest.mark.parametrize("batch, shape, allowed", [
    ((), (2, 3), r"\(3,\)"),
    ((4,), (2, 3), r"\(3,\) or \(4, 3\)"),
])
def test_a_tip_force_of_the_wrong_batch_shape_is_named(batch, shape, allowed):
    with pytest.raises(StateError, match=rf"^tip_force: got shape \({shape[0]}, 3\), expected shape {allowed} "
                                         r"to match the state$"):
        as_tip_force(np.zeros(shape), batch)


def test_a_tip_force_of_the_wrong_length_is_named():
    with pytest.raises(StateError, match=r"^tip_force: got shape \(2,\), expected shape \(\.\.\., 3\)"):
        as_tip_force([1.0, 2.0], ())


def test_the_actuation_and_dynamics_functions_word_a_tip_force_alike():
    """One as_tip_force behind both: the same message for the same mistake."""
    model = backhoe.load_model("patel2014")
    q = np.zeros((4, 4))
    messages = []
    for call in (backhoe.inverse_dynamics, backhoe.cylinder_forces):
        with pytest.raises(StateError) as error:
            call(model, q, q, q, tip_force=np.zeros((3, 3)))
        messages.append(str(error.value))
    assert messages[0] == messages[1] == "tip_force: got shape (3, 3), expected shape (3,) or (4, 3) to match the state"


# --------------------------------------------------------------------------
# Results


def test_a_finite_result_is_returned_itself():
    tau = np.array([1.0, -2.0])
    assert finite_result(tau, "tau", "newton_euler", [tau]) is tau


def test_a_non_finite_result_names_the_quantity_the_method_the_entry_and_the_largest_input():
    tau = np.array([[1.0, 2.0], [np.inf, 3.0]])
    with pytest.raises(ResultError, match=r"^tau by method 'lagrange_euler': got non-finite values \(inf at \(1, 0\)\)"
                                          r".*largest input magnitude 1e\+300\)$"):
        finite_result(tau, "tau", "lagrange_euler", [np.array([1e300, 0.0]), None])


# --------------------------------------------------------------------------
# Sample labels


@pytest.mark.parametrize("index, name", [
    (3, "sample 3"),
    (np.int64(3), "sample 3"),
    ((3,), "sample 3"),
    (np.array([3]), "sample 3"),
    ((1, 2), "sample (1, 2)"),
    (np.array([1, 2]), "sample (1, 2)"),
])
def test_a_sample_is_named_by_its_index(index, name):
    assert sample_name(index) == name
    assert sample_label(index, batched=True) == name + ": "


def test_a_single_state_has_no_sample_label():
    assert sample_label((0,), batched=False) == ""


# --------------------------------------------------------------------------
# JSON fields


def test_a_json_number_is_a_float():
    assert json_number(3, "links.boom.mass") == 3.0 and isinstance(json_number(3, "x"), float)
    assert json_number(-1.5, "x") == -1.5
    assert json_number(None, "x", nullable=True) is None


@pytest.mark.parametrize("value, kwargs, expected", [
    (MISSING, {}, "got missing, expected a number$"),
    (None, {}, "got null, expected a number$"),
    ("3", {}, "got '3', expected a number$"),
    (True, {}, "got True, expected a number$"),
    ([1.0], {}, r"got \[1\.0\], expected a number$"),
    (math.nan, {}, "got nan, expected a finite number$"),
    (math.inf, {"positive": True}, "got inf, expected a finite number$"),
    (0.0, {"positive": True}, "got 0.0, expected a number > 0$"),
    (-2, {"positive": True}, r"got -2\.0, expected a number > 0$"),
    ("big", {"nullable": True}, "got 'big', expected a number or null$"),
    (-1.0, {"positive": True, "nullable": True}, "got -1.0, expected a number > 0 or null$"),
])
def test_a_malformed_json_number_names_the_field_and_the_value(value, kwargs, expected):
    with pytest.raises(ParameterError, match="^links.boom.mass: " + expected) as error:
        json_number(value, "links.boom.mass", **kwargs)
    assert error.value.field == "links.boom.mass"


def test_a_json_object_with_its_fields_is_returned_itself():
    value = {"lower": 0.0, "upper": 1.0}
    assert json_object(value, "limits", ("lower",), ("upper",)) is value


@pytest.mark.parametrize("value, field, expected", [
    ([1, 2], "joint", r"^joint: got \[1, 2\], expected an object with fields lower, upper$"),
    ([1, 2], "", r"^\(top level\): got \[1, 2\], expected an object"),
    ({"upper": 1.0}, "joint", r"^joint\.lower: got missing, expected a value \(every field is required\)$"),
    ({"upper": 1.0}, "", r"^lower: got missing"),
    ({"lower": 0.0, "upper": 1.0, "middle": 0.5}, "joint",
     r"^joint\.middle: got 0\.5, expected no such field \(known fields: lower, upper\)$"),
])
def test_a_malformed_json_object_names_the_field(value, field, expected):
    with pytest.raises(ParameterError, match=expected):
        json_object(value, field, ("lower", "upper"))


def test_the_parameter_and_actuator_files_check_numbers_alike():
    """params and actuators share json_number: the same words for a non-positive mass and bore."""
    data = params.to_dict(presets.preset("patel2014"))
    data["links"]["boom"]["mass"] = 0
    with pytest.raises(ParameterError, match=r"^links\.boom\.mass: got 0\.0, expected a number > 0$"):
        params.from_dict(data)
    data = params.to_dict(presets.preset("patel2014"))
    data["actuators"]["cylinders"]["boom"]["bore"] = -0.1
    with pytest.raises(ParameterError, match=r"\.boom\.bore: got -0\.1, expected a number > 0 or null$"):
        params.from_dict(data)


# --------------------------------------------------------------------------
# Shared geometry

SPECIAL_ANGLES = np.array([0.0, -0.0, np.pi, -np.pi, np.pi / 2, -np.pi / 2, 2 * np.pi, 3 * np.pi, 1e-300,
                           5.1569, 6.2832, np.nextafter(np.pi, 4.0), np.nextafter(np.pi, 0.0)])


def test_cos_sin_is_numpys_within_4e_16_returned_or_written():
    q = np.concatenate([SPECIAL_ANGLES, np.random.default_rng(3).uniform(-50.0, 50.0, 5000)])
    returned = geometry.cos_sin(q)
    out = (np.empty(q.shape), np.empty(q.shape))
    written = geometry.cos_sin(q, out=out)
    assert written is out
    for c, s in (returned, written):
        assert np.max(np.abs(c - np.cos(q))) <= 4e-16
        assert np.max(np.abs(s - np.sin(q))) <= 4e-16
    np.testing.assert_array_equal(returned[0], written[0])  # one formula: the same bits either way
    np.testing.assert_array_equal(returned[1], written[1])


def test_cos_sin_of_one_number_and_of_a_list():
    c, s = geometry.cos_sin(0.5)
    assert c == pytest.approx(math.cos(0.5), abs=4e-16) and s == pytest.approx(math.sin(0.5), abs=4e-16)
    c, s = geometry.cos_sin([0, 1])
    np.testing.assert_allclose(c, np.cos([0.0, 1.0]), atol=4e-16)


def test_wrap_angle_lands_in_the_half_open_interval_and_keeps_the_angle_mod_two_pi():
    angles = np.concatenate([SPECIAL_ANGLES, np.random.default_rng(5).uniform(-40.0, 40.0, 2000)])
    for reference in (0.0, 1.3, -2.0):
        wrapped = geometry.wrap_angle(angles, reference)
        assert np.all(wrapped > reference - np.pi - 1e-12) and np.all(wrapped <= reference + np.pi + 1e-12)
        turns = (angles - wrapped) / (2.0 * np.pi)
        np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)


def test_wrap_angle_leaves_an_angle_in_range_unchanged():
    inside = np.random.default_rng(6).uniform(-np.pi + 1e-9, np.pi, 1000)
    np.testing.assert_array_equal(geometry.wrap_angle(inside), inside)
    assert geometry.wrap_angle(np.pi) == np.pi and geometry.wrap_angle(-np.pi) == np.pi  # (-pi, pi]
    np.testing.assert_array_equal(geometry.wrap_angle(inside + 1.0, 1.0), inside + 1.0)


def test_planar_rotation_is_counter_clockwise_seen_from_minus_y():
    x, z = geometry.rotate_planar(np.pi / 2, (1.0, 0.0))  # x forward turns to z up
    assert x == pytest.approx(0.0, abs=4e-16) and z == pytest.approx(1.0)  # cos_sin is within 4e-16
    angles = np.random.default_rng(8).uniform(-3.0, 3.0, 50)
    x, z = geometry.rotate_planar(angles, (0.3, -0.7))
    np.testing.assert_allclose(x, 0.3 * np.cos(angles) + 0.7 * np.sin(angles), atol=1e-15)
    np.testing.assert_allclose(z, 0.3 * np.sin(angles) - 0.7 * np.cos(angles), atol=1e-15)


def test_rpy_round_trip_through_rotations():
    rng = np.random.default_rng(9)
    x, y, z = np.eye(3)
    for roll, pitch, yaw in rng.uniform(-1.5, 1.5, (30, 3)):
        rot = geometry.rotation(z, yaw) @ geometry.rotation(y, pitch) @ geometry.rotation(x, roll)
        np.testing.assert_allclose(geometry.rpy_from_matrix(rot), (roll, pitch, yaw), atol=1e-12)


@pytest.mark.parametrize("vector", [(1.0, 0.0, 0.0), (0.0, 0.0, -2.0), (0.3, -0.4, 1.2), (0.5, 0.5, 0.0)])
def test_rotation_taking_x_to_a_vector(vector):
    rot = geometry.rotation_taking_x_to(np.array(vector))
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-15)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    np.testing.assert_allclose(rot[:, 0], np.array(vector) / np.linalg.norm(vector), atol=1e-15)


@pytest.fixture(scope="module")
def chain():
    return backhoe.load_model("patel2014").chain


def test_tip_position_at_rest_is_the_boom_foot_plus_the_link_lengths(chain):
    """q = 0 stretches the arm out horizontally: the teeth are the boom foot (0.20, 0.40) m (the preset's
    choice) plus the boom, arm and bucket lengths of Table I (1.34658, 0.72296, 0.547 m) along x."""
    np.testing.assert_allclose(geometry.tip_position(chain, np.zeros(4)),
                               (0.20 + 1.34658 + 0.72296 + 0.547, 0.0, 0.40), atol=1e-15)
    up = geometry.tip_position(chain, [0.0, np.pi / 2, 0.0, 0.0])  # the boom straight up (about -y)
    np.testing.assert_allclose(up, (0.20, 0.0, 0.40 + 1.34658 + 0.72296 + 0.547), atol=1e-14)


def test_tip_position_is_the_last_frame_position_bit_for_bit(chain):
    q = np.random.default_rng(10).uniform(-3.0, 3.0, (3, 7, 4))
    tip = geometry.tip_position(chain, q)
    assert tip.shape == (3, 7, 3)
    np.testing.assert_array_equal(tip, geometry.frame_positions(chain, q)[..., -1, :])


def test_the_teeth_height_along_the_cycle_is_the_tip_position(chain):
    from backhoe.motion.cycle import teeth_height_at
    from backhoe.motion.trajectory import paper_cycle

    cycle = paper_cycle()
    t = np.linspace(0.0, 2.0 * cycle.breakout_time, 11)
    q = cycle.trajectory.evaluate(t)[0]
    np.testing.assert_array_equal(teeth_height_at(chain, cycle, t), geometry.tip_position(chain, q)[:, 2])
