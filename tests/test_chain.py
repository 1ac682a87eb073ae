"""The neutral chain from URDFs: folding of fixed joints, and the errors of unsupported trees."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import backhoe
from backhoe.model import chain
from backhoe.model.consistency import massless_warnings
from conftest import TEST_URDFS, erd_urdf


def _urdf(body: str) -> str:
    return f'<?xml version="1.0"?>\n<robot name="t">\n{body}\n</robot>\n'


LINK = '<link name="{0}"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
JOINT = ('<joint name="{0}" type="{1}"><parent link="{2}"/><child link="{3}"/>'
         '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')


def test_fixed_links_are_folded_into_their_parent():
    # Total mass of the moving bodies is the URDF's total less what is fixed to the world (pedestal 7 kg).
    parsed = chain.from_urdf(str(TEST_URDFS["skewed_chain"]), tip_frame="tool")
    assert parsed.joint_names == ("j1", "j2", "j3")
    assert [b.name for b in parsed.bodies] == ["l1", "l2", "l3"]
    np.testing.assert_allclose([b.mass for b in parsed.bodies], [3.2 + 1.1, 2.0, 1.5 + 0.4])
    # Pinocchio folds the same way: compare the composite mass properties per joint.
    model = pin.buildModelFromUrdf(str(TEST_URDFS["skewed_chain"]))
    for body, inertia in zip(parsed.bodies, model.inertias[1:]):
        assert body.mass == pytest.approx(inertia.mass, rel=1e-14)
        np.testing.assert_allclose(body.com, inertia.lever, atol=1e-14)
        np.testing.assert_allclose(body.inertia, inertia.inertia, atol=1e-14)


def test_default_tip_frame_is_the_last_moving_link():
    assert chain.from_urdf(str(erd_urdf("ur5"))).tip_frame == "wrist_3_link"
    assert backhoe.load_model("patel2014").tip_frame == "bucket_teeth"


def test_tip_frame_on_a_fixed_link_rides_on_its_moving_parent():
    parsed = chain.from_urdf(str(erd_urdf("ur5")), tip_frame="tool0")
    assert parsed.tip_body == 5 and np.linalg.norm(parsed.tip_origin[:3, 3]) > 0


def test_unknown_tip_frame_lists_the_frames():
    with pytest.raises(backhoe.UnknownNameError, match="unknown tip frame 'gripper'; available: .*wrist_3_link"):
        chain.from_urdf(str(erd_urdf("ur5")), tip_frame="gripper")


def test_missing_file(tmp_path):
    with pytest.raises(backhoe.URDFError, match="no such file"):
        backhoe.load_model(urdf=tmp_path / "absent.urdf")


def test_not_xml(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text("this is not xml <")
    with pytest.raises(backhoe.URDFError, match="is not well-formed XML .*line 1"):
        backhoe.load_model(urdf=path)


def test_branching_tree_is_refused():
    xml = _urdf(LINK.format("base") + LINK.format("a") + LINK.format("b")
                + JOINT.format("ja", "revolute", "base", "a") + JOINT.format("jb", "revolute", "base", "b"))
    with pytest.raises(backhoe.URDFError, match="branching tree: link 'base' carries moving joints 'ja', 'jb'"):
        chain.from_urdf_string(xml)


def test_branching_through_a_fixed_link_is_refused():
    xml = _urdf(LINK.format("base") + LINK.format("a") + LINK.format("f") + LINK.format("b")
                + JOINT.format("ja", "revolute", "base", "a") + JOINT.format("jf", "fixed", "base", "f")
                + JOINT.format("jb", "revolute", "f", "b"))
    with pytest.raises(backhoe.URDFError, match="branching tree"):
        chain.from_urdf_string(xml)


@pytest.mark.parametrize("kind", ["prismatic", "floating", "planar"])
def test_unsupported_joint_types(kind):
    xml = _urdf(LINK.format("base") + LINK.format("a") + JOINT.format("ja", kind, "base", "a"))
    with pytest.raises(backhoe.URDFError, match=f"joint 'ja' is of type '{kind}'; supported types: revolute, continuous, fixed"):
        chain.from_urdf_string(xml)


def test_no_moving_joint():
    xml = _urdf(LINK.format("base") + LINK.format("a") + JOINT.format("ja", "fixed", "base", "a"))
    with pytest.raises(backhoe.URDFError, match="no revolute or continuous joint"):
        chain.from_urdf_string(xml)


def test_negative_mass_is_an_error():
    xml = _urdf(LINK.format("base") + LINK.format("a").replace('value="1"', 'value="-2"')
                + JOINT.format("ja", "revolute", "base", "a"))
    with pytest.raises(backhoe.URDFError, match="link 'a' has mass -2.0, expected >= 0"):
        chain.from_urdf_string(xml)


def test_massless_moving_part_is_a_warning_not_an_error():
    xml = _urdf(LINK.format("base") + LINK.format("a") + '<link name="b"/>'
                + JOINT.format("ja", "revolute", "base", "a") + JOINT.format("jb", "revolute", "a", "b"))
    parsed = chain.from_urdf_string(xml)
    assert massless_warnings(parsed) == [
        "joint 'jb': its link and everything beyond it have no mass; without a tip force its torque is always 0"]
