"""The generated URDF: committed copies up to date, valid, same kinematics in yourdfpy and Pinocchio."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import backhoe
from backhoe import geometry
from backhoe.model import chain, presets, urdf, urdf_read
from backhoe.model.load import _shipped_urdf

ROOT = Path(__file__).resolve().parent.parent


def _generator():
    spec = importlib.util.spec_from_file_location("generate_urdf", ROOT / "scripts" / "generate_urdf.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_committed_urdfs_equal_generator_output():
    for path, text in _generator().expected_files().items():
        assert path.read_text(encoding="utf-8") == text, f"{path} is stale: run scripts/generate_urdf.py"


def test_both_committed_copies_are_checked():
    folders = {path.parent for path in _generator().expected_files()}
    assert folders == {ROOT / "urdf", ROOT / "backhoe" / "data"}


def test_shipped_urdf_found_through_importlib_resources():
    shipped = _shipped_urdf("patel2014")
    assert shipped == urdf.to_xml(chain.from_params(presets.preset("patel2014")))
    assert backhoe.load_model("patel2014").urdf_xml == shipped


def test_generation_is_deterministic():
    first = urdf.to_xml(chain.from_params(presets.preset("patel2014")))
    second = urdf.to_xml(chain.from_params(presets.preset("patel2014")))
    assert first.encode() == second.encode()


def test_yourdfpy_validates_the_urdf():
    import yourdfpy  # here: it imports trimesh (0.7 s), which the other tests of this module do not need
    robot = yourdfpy.URDF.load(str(ROOT / "urdf" / "backhoe_patel2014.urdf"), load_meshes=False)
    assert robot.validate()
    assert [j.name for j in robot.robot.joints] == ["swing", "boom", "arm", "bucket", "bucket_teeth_joint"]


def test_yourdfpy_and_pinocchio_agree_on_the_teeth_position():
    path = ROOT / "urdf" / "backhoe_patel2014.urdf"
    import yourdfpy  # here: it imports trimesh (0.7 s), which the other tests of this module do not need
    robot = yourdfpy.URDF.load(str(path), load_meshes=False)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    frame = model.getFrameId("bucket_teeth")
    rng = np.random.default_rng(3)
    for q in rng.uniform(-np.pi, np.pi, (25, 4)):
        robot.update_cfg(q)
        pin.framesForwardKinematics(model, data, q)
        expected = robot.get_transform("bucket_teeth", "base_link")
        np.testing.assert_allclose(data.oMf[frame].homogeneous, expected, atol=1e-12)


def test_teeth_at_q0_are_where_the_link_lengths_put_them():
    # Hand calculation: arm stretched out, teeth at boom foot + (a2 + a3 + a4) forward.
    preset = presets.preset("patel2014")
    forward, up = preset.boom_foot
    reach = sum(preset.links[n].length for n in ("boom", "arm", "bucket"))
    model = pin.buildModelFromXML(backhoe.load_model("patel2014").urdf_xml)
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(4))
    np.testing.assert_allclose(data.oMf[model.getFrameId("bucket_teeth")].translation,
                               [forward + reach, 0.0, up], atol=1e-15)


def test_positive_boom_angle_raises_the_arm():
    # docs/DESIGN.md: boom, arm and bucket turn about -y, so a positive angle lifts (counter-clockwise seen from -y).
    model = pin.buildModelFromXML(backhoe.load_model("patel2014").urdf_xml)
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.array([0.0, 0.3, 0.0, 0.0]))
    assert data.oMf[model.getFrameId("bucket_teeth")].translation[2] > 0.4


@pytest.mark.parametrize("preset", ["patel2014", "patel2014-literal"])
def test_urdf_round_trip_gives_the_same_chain(preset):
    original = chain.from_params(presets.preset(preset))
    parsed = urdf_read.from_urdf_string(urdf.to_xml(original, allow_unphysical=True))
    assert parsed.joint_names == original.joint_names
    for a, b in zip(original.joints, parsed.joints):
        np.testing.assert_array_equal(a.origin, b.origin)
        np.testing.assert_array_equal(a.axis, b.axis)
        assert a.limits == b.limits
    for a, b in zip(original.bodies, parsed.bodies):
        assert (a.name, a.mass) == (b.name, b.mass)
        np.testing.assert_array_equal(a.com, b.com)
        np.testing.assert_array_equal(a.inertia, b.inertia)
    np.testing.assert_array_equal(parsed.tip_origin, original.tip_origin)
    assert parsed.tip_frame == "bucket_teeth"


def test_unphysical_model_is_refused_unless_allowed():
    literal = chain.from_params(presets.preset("patel2014-literal"))
    with pytest.raises(backhoe.UnphysicalModelError, match="boom_link.*pass allow_unphysical=True"):
        urdf.to_xml(literal)
    assert "<robot" in urdf.to_xml(literal, allow_unphysical=True)


def test_rpy_round_trip_on_random_rotations():
    rng = np.random.default_rng(7)
    for rpy in rng.uniform(-3.0, 3.0, (50, 3)):
        rpy[1] = np.clip(rpy[1], -1.5, 1.5)
        rot = pin.rpy.rpyToMatrix(*rpy)
        np.testing.assert_allclose(pin.rpy.rpyToMatrix(*geometry.rpy_from_matrix(rot)), rot, atol=1e-12)
