"""Trajectories: v and a are the derivatives of q; the paper's cycle honours section IX."""

from __future__ import annotations

import math

import numpy as np
import pytest

import backhoe
from backhoe.motion import trajectory as tj
from backhoe.paper.state import PAPER_A, PAPER_Q, PAPER_V

H_V = 1e-5   # s, central difference of q for v
H_A = 1e-4   # s, second difference of q for a


def _times_away_from_breaks(traj, n: int, seed: int, margin: float = 3 * H_A) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = rng.uniform(traj.start - 0.5, traj.end + 0.5, 4 * n)
    breaks = np.concatenate([p.breaks for p in traj.paths])
    keep = np.min(np.abs(t[:, None] - breaks[None, :]), axis=1) > margin
    return t[keep][:n]


def assert_consistent(traj, seed: int = 0, n: int = 300):
    """v and a match central finite differences of q at random times (breaks avoided)."""
    t = _times_away_from_breaks(traj, n, seed)
    q, v, a = traj.evaluate(t)
    q_plus, q_minus = traj.evaluate(t + H_V)[0], traj.evaluate(t - H_V)[0]
    v_fd = (q_plus - q_minus) / (2 * H_V)
    q_p, q_m = traj.evaluate(t + H_A)[0], traj.evaluate(t - H_A)[0]
    a_fd = (q_p - 2 * q + q_m) / H_A ** 2
    v_scale = max(1.0, float(np.max(np.abs(v))))
    a_scale = max(1.0, float(np.max(np.abs(a))))
    assert np.max(np.abs(v - v_fd)) < 1e-8 * v_scale
    assert np.max(np.abs(a - a_fd)) < 1e-6 * a_scale
    assert q.shape == v.shape == a.shape == (len(t), traj.nq)


def _derivatives(coeffs, tau, orders):
    """d^k/dtau^k of sum c_n tau^n for k in orders."""
    poly = np.polynomial.Polynomial(coeffs)
    return [poly.deriv(k)(tau) if k else poly(tau) for k in orders]


def assert_continuous(traj, order: int):
    """At every interior break the two segments agree in derivatives 0..order."""
    for path in traj.paths:
        for k in range(1, len(path.coeffs)):
            h = path.breaks[k] - path.breaks[k - 1]
            left = _derivatives(path.coeffs[k - 1], h, range(order + 1))
            right = _derivatives(path.coeffs[k], 0.0, range(order + 1))
            np.testing.assert_allclose(left, right, rtol=1e-9, atol=1e-9)


# --------------------------------------------------------------------------
# Building blocks


def test_quintic_rest_to_rest_is_the_textbook_polynomial():
    path = tj.quintic(0.3, -1.2, 2.5, start=1.0)
    s = np.linspace(0.0, 1.0, 11)
    q, v, a = path.evaluate(1.0 + 2.5 * s)
    expected = 0.3 + (-1.5) * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
    np.testing.assert_allclose(q, expected, atol=1e-14)
    assert v[0] == pytest.approx(0.0, abs=1e-14) and v[-1] == pytest.approx(0.0, abs=1e-12)
    assert a[0] == pytest.approx(0.0, abs=1e-14) and a[-1] == pytest.approx(0.0, abs=1e-12)


def test_quintic_with_end_velocities_and_accelerations():
    path = tj.quintic(0.0, 1.0, 2.0, v0=0.5, v1=-0.2, a0=0.1, a1=0.3)
    q0, v0, a0 = path.evaluate(0.0)
    q1, v1, a1 = path.evaluate(2.0)
    assert (q0, v0, a0) == pytest.approx((0.0, 0.5, 0.1), abs=1e-13)
    assert (q1, v1, a1) == pytest.approx((1.0, -0.2, 0.3), abs=1e-12)


def test_path_holds_outside_its_breaks():
    path = tj.quintic(0.2, 0.9, 1.0, start=2.0)
    q, v, a = path.evaluate(np.array([0.0, 1.99, 3.01, 10.0]))
    np.testing.assert_allclose(q, [0.2, 0.2, 0.9, 0.9], atol=1e-13)
    assert np.all(v == 0.0) and np.all(a == 0.0)


def test_point_to_point_each_joint_its_own_duration():
    traj = tj.point_to_point([0.0, 1.0, -0.5], [1.0, -1.0, 0.5], [1.0, 2.0, 3.0],
                             start_times=[0.0, 0.5, 0.2], joint_names=("a", "b", "c"))
    assert traj.start == 0.0 and traj.end == pytest.approx(3.2)
    assert [p.end for p in traj.paths] == pytest.approx([1.0, 2.5, 3.2])
    assert_consistent(traj)
    np.testing.assert_allclose(traj.evaluate(traj.end)[0], [1.0, -1.0, 0.5], atol=1e-12)


def test_sample_shapes():
    traj = tj.point_to_point([0.0, 0.0], [1.0, 2.0], 2.0)
    time, q, v, a = traj.sample(7)
    assert time.shape == (7,) and q.shape == v.shape == a.shape == (7, 2)
    assert time[0] == traj.start and time[-1] == traj.end


@pytest.mark.parametrize("given", ["none", "velocities", "both"])
def test_waypoints_hit_positions_and_are_consistent(given):
    times = [0.0, 1.0, 2.5, 3.0, 4.2]
    positions = np.array([[0.0, 1.0], [0.5, 0.2], [-0.3, 0.4], [0.1, 0.1], [1.0, -0.5]])
    velocities = accelerations = None
    if given in ("velocities", "both"):
        velocities = np.array([[0.0, 0.0], [0.2, np.nan], [np.nan, 0.1], [-0.4, 0.0], [0.0, 0.0]])
    if given == "both":
        accelerations = np.array([[0.0, 0.0], [0.1, -0.2], [0.3, 0.0], [0.0, 0.2], [0.0, 0.0]])
    traj = tj.waypoints(times, positions, velocities, accelerations, joint_names=("x", "y"))
    np.testing.assert_allclose(traj.evaluate(np.array(times))[0], positions, atol=1e-12)
    if velocities is not None:
        v = traj.evaluate(np.array(times))[1]
        known = np.isfinite(velocities)
        np.testing.assert_allclose(v[known], velocities[known], atol=1e-12)
    if accelerations is not None:
        np.testing.assert_allclose(traj.evaluate(np.array(times))[2], accelerations, atol=1e-12)
    assert_consistent(traj, seed=1)
    assert_continuous(traj, order={"none": 4, "velocities": 3, "both": 2}[given])


def test_waypoints_per_joint_times():
    times = np.array([[0.0, 1.0], [1.0, 2.0], [2.0, 4.0]])
    traj = tj.waypoints(times, [[0.0, 0.0], [1.0, 1.0], [0.0, 2.0]])
    assert [p.breaks.tolist() for p in traj.paths] == [[0.0, 1.0, 2.0], [1.0, 2.0, 4.0]]
    assert_consistent(traj, seed=2)


# --------------------------------------------------------------------------
# Malformed input, one at a time


@pytest.mark.parametrize("kwargs, match", [
    (dict(times=[0.0, 1.0, 1.0], positions=[0, 1, 2]), "strictly increasing"),
    (dict(times=[0.0], positions=[0]), "at least 2 waypoints"),
    (dict(times=[0.0, 1.0], positions=[0, 1, 2]), r"positions: got shape \(3,\)"),
    (dict(times=[0.0, np.nan], positions=[0, 1]), "times: got non-finite"),
    (dict(times=[0.0, 1.0], positions=[0, np.inf]), "positions: got non-finite"),
    (dict(times=[0.0, 1.0], positions=[0, 1], velocities=[np.nan, 0.0]), "end points"),
    (dict(times=[0.0, 1.0], positions=[0, 1], velocities=[0.0, 0.0, 0.0]), r"velocities: got shape \(3,\)"),
])
def test_through_waypoints_rejects(kwargs, match):
    with pytest.raises(backhoe.StateError, match=match):
        tj.through_waypoints(**kwargs)


def test_quintic_rejects_non_positive_duration():
    with pytest.raises(backhoe.StateError, match="duration"):
        tj.quintic(0.0, 1.0, 0.0)


def test_point_to_point_rejects_mismatched_shapes():
    with pytest.raises(backhoe.StateError, match=r"q_end: got shape \(3,\)"):
        tj.point_to_point([0.0, 1.0], [1.0, 2.0, 3.0], 1.0)
    with pytest.raises(backhoe.StateError, match="durations"):
        tj.point_to_point([0.0, 1.0], [1.0, 2.0], [1.0, 2.0, 3.0])


def test_sample_rejects_fewer_than_two():
    traj = tj.point_to_point([0.0], [1.0], 1.0)
    with pytest.raises(backhoe.StateError, match="samples"):
        traj.sample(1)


# --------------------------------------------------------------------------
# The paper's digging cycle


@pytest.fixture(scope="module")
def cycle():
    return tj.paper_cycle()


def test_wrap_angle():
    np.testing.assert_allclose(tj.wrap_angle([5.1569, 6.2832, math.pi, -math.pi, 0.2618]),
                               [5.1569 - 2 * math.pi, 6.2832 - 2 * math.pi, math.pi, math.pi, 0.2618])


def test_paper_cycle_is_consistent_and_smooth(cycle):
    assert_consistent(cycle.trajectory, seed=3, n=500)
    assert_continuous(cycle.trajectory, order=2)


def test_paper_cycle_angles_and_durations(cycle):
    """Every number of section IX, per joint: motions, durations, breakout times."""
    traj, t_b = cycle.trajectory, cycle.breakout_time
    assert t_b == max(tj.PAPER_TIME_TO_BREAKOUT_S)
    for i, path in enumerate(traj.paths[1:]):
        start, end = path.start, path.end
        assert end - start == pytest.approx(tj.PAPER_TOTAL_DURATION_S[i], abs=1e-12)
        assert t_b - start == pytest.approx(tj.PAPER_TIME_TO_BREAKOUT_S[i], abs=1e-12)
        q_start, q_b, q_end = path.evaluate(np.array([start, t_b, end]))[0]
        assert math.degrees(q_end - q_start) == pytest.approx(tj.PAPER_TOTAL_MOTION_DEG[i], abs=1e-9)
        assert math.degrees(q_b - q_start) == pytest.approx(tj.PAPER_MOTION_TO_BREAKOUT_DEG[i], abs=1e-9)
        v_start, v_end = path.evaluate(np.array([start, end]))[1]
        assert v_start == pytest.approx(0.0, abs=1e-12) and v_end == pytest.approx(0.0, abs=1e-12)
    assert traj.start == 0.0 and traj.end == pytest.approx(13.07)


def test_paper_cycle_passes_table_i_state_at_breakout(cycle):
    q, v, a = cycle.trajectory.evaluate(cycle.breakout_time)
    np.testing.assert_allclose(q, tj.wrap_angle(PAPER_Q), atol=1e-12)
    turns = (q - np.asarray(PAPER_Q)) / (2 * math.pi)  # the same angles up to whole turns
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)
    np.testing.assert_allclose(v, PAPER_V, atol=1e-12)
    np.testing.assert_allclose(a, PAPER_A, atol=1e-12)


def test_paper_cycle_swing_at_rest(cycle):
    _, q, v, a = cycle.trajectory.sample(101)
    assert np.all(q[:, 0] == 0.0) and np.all(v[:, 0] == 0.0) and np.all(a[:, 0] == 0.0)


def test_paper_cycle_joint_limits_as_documented(cycle):
    """The reconstruction stays inside the preset's limits, which were chosen to contain it."""
    model = backhoe.load_model("patel2014")
    limits = [(j.limits.lower, j.limits.upper) for j in model.chain.joints]
    assert cycle.trajectory.limit_violations(limits) == []
    tight = [(lo, min(hi, 1.4)) if j == 1 else (lo, hi) for j, (lo, hi) in enumerate(limits)]
    found = {(j, side): excess for j, side, _, _, excess in cycle.trajectory.limit_violations(tight)}
    assert found[("boom", "upper")] == pytest.approx(1.5448 - 1.4, abs=1e-4)
