"""The neutral chain from URDFs: folding of fixed joints, and the errors of unsupported trees."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import TEST_URDFS, erd_urdf

import backhoe
from backhoe.model import urdf_read
from backhoe.model.consistency import massless_warnings


def _urdf(body: str) -> str:
    return f'<?xml version="1.0"?>\n<robot name="t">\n{body}\n</robot>\n'


LINK = ('<link name="{0}"><inertial><mass value="1"/>'
        '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>')
JOINT = ('<joint name="{0}" type="{1}"><parent link="{2}"/><child link="{3}"/>'
         '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')


def test_fixed_links_are_folded_into_their_parent():
    # Total mass of the moving bodies is the URDF's total less what is fixed to the world (pedestal 7 kg).
    parsed = urdf_read.from_urdf(str(TEST_URDFS["skewed_chain"]), tip_frame="tool")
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
    assert urdf_read.from_urdf(str(erd_urdf("ur5"))).tip_frame == "wrist_3_link"
    assert backhoe.load_model("patel2014").tip_frame == "bucket_teeth"


def test_tip_frame_on_a_fixed_link_rides_on_its_moving_parent():
    parsed = urdf_read.from_urdf(str(erd_urdf("ur5")), tip_frame="tool0")
    assert parsed.tip_body == 5 and np.linalg.norm(parsed.tip_origin[:3, 3]) > 0


def test_unknown_tip_frame_lists_the_frames():
    with pytest.raises(backhoe.UnknownNameError, match="unknown tip frame 'gripper'; available: .*wrist_3_link"):
        urdf_read.from_urdf(str(erd_urdf("ur5")), tip_frame="gripper")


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
        urdf_read.from_urdf_string(xml)


def test_branching_through_a_fixed_link_is_refused():
    xml = _urdf(LINK.format("base") + LINK.format("a") + LINK.format("f") + LINK.format("b")
                + JOINT.format("ja", "revolute", "base", "a") + JOINT.format("jf", "fixed", "base", "f")
                + JOINT.format("jb", "revolute", "f", "b"))
    with pytest.raises(backhoe.URDFError, match="branching tree"):
        urdf_read.from_urdf_string(xml)


@pytest.mark.parametrize("kind", ["prismatic", "floating", "planar"])
def test_unsupported_joint_types(kind):
    xml = _urdf(LINK.format("base") + LINK.format("a") + JOINT.format("ja", kind, "base", "a"))
    with pytest.raises(backhoe.URDFError, match=f"joint 'ja' is of type '{kind}'; "
                                                "supported types: revolute, continuous, fixed"):
        urdf_read.from_urdf_string(xml)


def test_no_moving_joint():
    xml = _urdf(LINK.format("base") + LINK.format("a") + JOINT.format("ja", "fixed", "base", "a"))
    with pytest.raises(backhoe.URDFError, match="no revolute or continuous joint"):
        urdf_read.from_urdf_string(xml)


def test_negative_mass_is_an_error():
    xml = _urdf(LINK.format("base") + LINK.format("a").replace('value="1"', 'value="-2"')
                + JOINT.format("ja", "revolute", "base", "a"))
    with pytest.raises(backhoe.URDFError, match="link 'a' has mass -2.0, expected >= 0"):
        urdf_read.from_urdf_string(xml)


def test_massless_moving_part_is_a_warning_not_an_error():
    xml = _urdf(LINK.format("base") + LINK.format("a") + '<link name="b"/>'
                + JOINT.format("ja", "revolute", "base", "a") + JOINT.format("jb", "revolute", "a", "b"))
    parsed = urdf_read.from_urdf_string(xml)
    assert massless_warnings(parsed) == [
        "joint 'jb': its link and everything beyond it have no mass; without a tip force its torque is always 0"]


# --------------------------------------------------------------------------
# Loops: refused before anything walks the tree (a walk round a loop never ends)


def test_a_link_with_two_parents_is_a_loop_named_by_the_link():
    xml = _urdf(LINK.format("base") + LINK.format("a") + LINK.format("b")
                + JOINT.format("ja", "revolute", "base", "a") + JOINT.format("jb", "revolute", "a", "b")
                + JOINT.format("jc", "fixed", "b", "a"))
    with pytest.raises(backhoe.URDFError, match="kinematic loop: link 'a' is the child of two joints, 'ja' "
                                                "\\(parent 'base'\\) and 'jc' \\(parent 'b'\\)"):
        urdf_read.from_urdf_string(xml)


def test_a_loop_beside_the_tree_is_named_with_its_joints_in_loop_order():
    # base -> a (the tree); b -> c -> d -> b (a loop nobody reaches); e hangs off the loop.
    xml = _urdf("".join(LINK.format(n) for n in ("base", "a", "b", "c", "d", "e"))
                + JOINT.format("ja", "revolute", "base", "a") + JOINT.format("jbc", "revolute", "b", "c")
                + JOINT.format("jcd", "revolute", "c", "d") + JOINT.format("jdb", "revolute", "d", "b")
                + JOINT.format("je", "fixed", "d", "e"))
    with pytest.raises(backhoe.URDFError) as info:
        urdf_read.from_urdf_string(xml)
    assert info.value.reason.startswith("kinematic loop not attached to the root link 'base': joints "
                                        "'jbc', 'jcd', 'jdb' close a loop through links 'c', 'd', 'b'")


# --------------------------------------------------------------------------
# What export tools write: no or degenerate limits, massless links, sensor frames

def _exported_urdf() -> str:
    """A robot as exporters write it: world link, IMU and camera frames, limits missing or locked, massless links."""
    inertial = ('<inertial><origin xyz="{0} 0 0"/><mass value="{1}"/>'
                '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial>')
    frame = '<link name="{0}"/><joint name="{0}_joint" type="fixed"><parent link="{1}"/><child link="{0}"/>' \
            '<origin xyz="{2}" rpy="{3}"/></joint>'
    moving = '<joint name="{0}" type="revolute"><parent link="{1}"/><child link="{2}"/><origin xyz="{3}"/>' \
             '<axis xyz="{4}"/>{5}</joint>'
    return _urdf(
        '<link name="world"/>' + f'<link name="base_link">{inertial.format(0, 5)}</link>'
        + '<joint name="world_fixed" type="fixed"><parent link="world"/><child link="base_link"/></joint>'
        + frame.format("imu_link", "base_link", "0 0.1 0", "0 0 0")
        + f'<link name="l1">{inertial.format(0.2, 2)}</link>'
        + moving.format("j1", "base_link", "l1", "0 0 0.3", "0 0 1", "")  # no <limit> at all
        + frame.format("camera_link", "l1", "0.1 0 0.05", "0 0.3 0")
        + frame.format("camera_optical_frame", "camera_link", "0 0 0", "-1.5708 0 -1.5708")
        + '<link name="l2"/>'  # massless, no <inertial>
        + moving.format("j2", "l1", "l2", "0.4 0 0", "0 1 0",
                        '<limit lower="0.5" upper="0.5" effort="0" velocity="0"/>')
        + '<link name="l3"><inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
          '</inertial></link>'
        + moving.format("j3", "l2", "l3", "0 0 0", "0 1 0", '<limit effort="10" velocity="1"/>')  # no lower/upper
        + f'<link name="l4">{inertial.format(0.1, 1)}</link>'
        + moving.format("j4", "l3", "l4", "0.3 0 0", "0 1 0", '<limit lower="-1" upper="1" effort="10" velocity="1"/>')
        + frame.format("l4_sensor", "l4", "0.05 0 0", "0 0 0") + frame.format("tool0", "l4", "0.2 0 0", "0 0 0"))


def test_an_exported_urdf_loads_with_its_sensor_frames_and_limits(tmp_path):
    path = tmp_path / "exported.urdf"
    path.write_text(_exported_urdf())
    bh = backhoe.load_model(urdf=path, tip_frame="tool0")
    assert bh.joint_names == ("j1", "j2", "j3", "j4")  # the fixed sensor branches do not make it a tree
    assert [b.mass for b in bh.chain.bodies] == [2.0, 0.0, 0.0, 1.0]
    limits = [None if j.limits is None else (j.limits.lower, j.limits.upper) for j in bh.chain.joints]
    assert limits == [None, (0.5, 0.5), (0.0, 0.0), (-1.0, 1.0)]  # URDF: an absent lower/upper is 0
    # every frame is a possible tip, riding on the body it is fixed to
    assert urdf_read.from_urdf(path, tip_frame="camera_optical_frame").tip_body == 0
    assert urdf_read.from_urdf(path, tip_frame="l4_sensor").tip_body == 3
    # Pinocchio (whose parser refuses a revolute joint without <limit>) reads it too, and agrees
    rng = np.random.default_rng(3)
    q, v, a, force = rng.normal(size=4), rng.normal(size=4), rng.normal(size=4), rng.normal(size=3) * 50
    by_pinocchio = backhoe.inverse_dynamics(bh, q, v, a, method="pinocchio", tip_force=force)
    for method in ("lagrange_euler", "newton_euler"):
        tau = backhoe.inverse_dynamics(bh, q, v, a, method=method, tip_force=force)
        np.testing.assert_allclose(tau, by_pinocchio, rtol=1e-12, atol=1e-12 * np.abs(by_pinocchio).max())


def test_limits_are_completed_for_urdfdom_only_where_needed():
    import xml.etree.ElementTree as ET
    complete = urdf_read.with_limits_for_urdfdom(_exported_urdf())
    joints = {j.get("name"): j for j in ET.fromstring(complete).iter("joint")}
    assert joints["j1"].find("limit").attrib == {"effort": "0", "velocity": "0"}
    assert joints["j2"].find("limit").attrib == {"lower": "0.5", "upper": "0.5", "effort": "0", "velocity": "0"}
    assert joints["j3"].find("limit").attrib == {"effort": "10", "velocity": "1"}
    assert joints["world_fixed"].find("limit") is None
    untouched = _urdf(LINK.format("base") + LINK.format("a") + JOINT.format("ja", "revolute", "base", "a"))
    assert urdf_read.with_limits_for_urdfdom(untouched) is untouched


def test_limits_with_lower_above_upper_are_an_error():
    xml = _urdf(LINK.format("base") + LINK.format("a")
                + JOINT.format("ja", "revolute", "base", "a").replace('lower="-1" upper="1"', 'lower="1" upper="-1"'))
    with pytest.raises(backhoe.URDFError, match="joint 'ja' has limits lower 1.0 > upper -1.0; "
                                                "expected lower <= upper"):
        urdf_read.from_urdf_string(xml)
