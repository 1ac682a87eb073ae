"""backhoe.geometry against hand calculations, identities and Pinocchio's forward kinematics."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import load_named

from backhoe import geometry
from backhoe.dynamics.pinocchio_ import state_of


def test_skew_is_the_cross_product():
    rng = np.random.default_rng(1)
    u, w = rng.normal(size=(2, 7, 3))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", geometry.skew(u), w), np.cross(u, w), atol=1e-15)
    assert geometry.skew(np.ones(3)).shape == (3, 3)


def test_rotation_turns_x_into_y_about_z_by_a_quarter_turn():
    turned = geometry.rotation(np.array([0.0, 0.0, 1.0]), math.pi / 2) @ np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(turned, [0.0, 1.0, 0.0], atol=1e-15)


def test_rotation_is_orthonormal_keeps_its_axis_and_batches():
    rng = np.random.default_rng(2)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angles = rng.uniform(-4.0, 4.0, (2, 5))
    rot = geometry.rotation(axis, angles)
    assert rot.shape == (2, 5, 3, 3)
    np.testing.assert_allclose(rot @ np.swapaxes(rot, -1, -2), np.broadcast_to(np.eye(3), rot.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-14)
    np.testing.assert_allclose(rot @ axis, np.broadcast_to(axis, (2, 5, 3)), atol=1e-15)


def test_parallel_axis_term_by_hand():
    # m = 2 kg at r = (1, 2, 0) m: Ixx = m y² = 8, Iyy = m x² = 2, Izz = m (x² + y²) = 10, Ixy = -m x y = -4
    expected = np.array([[8.0, -4.0, 0.0], [-4.0, 2.0, 0.0], [0.0, 0.0, 10.0]])
    np.testing.assert_array_equal(geometry.parallel_axis(2.0, [1.0, 2.0, 0.0]), expected)


@pytest.mark.parametrize("name", ["patel2014", "ur5", "kinova", "skewed_chain"])
def test_frame_positions_are_pinocchios_joint_and_tip_placements(name):
    bh = load_named(name)
    pm = state_of(bh)  # the backend's model, tip frame and configuration map
    data = pm.model.createData()
    rng = np.random.default_rng(3)
    q = rng.uniform(-math.pi, math.pi, (6, bh.nq))
    ours = geometry.frame_positions(bh.chain, q)
    assert ours.shape == (6, bh.nq + 1, 3)
    for k in range(6):
        pin.framesForwardKinematics(pm.model, data, pm.config(q[k]))
        joints = [data.oMi[j].translation for j in range(1, pm.model.njoints)]
        expected = np.array(joints + [data.oMf[pm.tip_id].translation])
        np.testing.assert_allclose(ours[k], expected, atol=1e-12)


def test_body_frames_give_the_first_body_alone():
    chain = load_named("patel2014").chain
    q = np.array([0.3, 0.0, 0.0, 0.0])
    (rot, origin), = geometry.body_frames(chain, q, bodies=1)
    np.testing.assert_allclose(rot[:, 0], [math.cos(0.3), math.sin(0.3), 0.0], atol=1e-15)
    np.testing.assert_array_equal(origin, np.zeros(3))
