"""A :class:`~backhoe.model.chain.Chain` from any URDF whose moving joints form one serial chain.

Read through yourdfpy (Pinocchio is never involved, so that the chain that
Lagrange-Euler and Newton-Euler evaluate and the model Pinocchio parses come
from two independent readers): fixed joints are folded into their parent
body, a link without ``<inertial>`` is massless.
"""

from __future__ import annotations

import io
import logging
from typing import Any
from xml.etree import ElementTree

import numpy as np

from backhoe.exceptions import UnknownNameError, URDFError
from backhoe.fileio import read_text
from backhoe.geometry import parallel_axis
from backhoe.model.chain import DEFAULT_TIP_FRAME, Body, Chain, Joint
from backhoe.model.params import JointLimits


def _parse_urdf(xml: str, source: str):
    import yourdfpy  # slow import (trimesh): only when a URDF is read

    try:
        ElementTree.fromstring(xml)
    except ElementTree.ParseError as exc:
        raise URDFError(source, f"is not well-formed XML ({exc})") from None
    logger = logging.getLogger("yourdfpy")
    level = logger.level
    logger.setLevel(logging.CRITICAL + 1)  # its parse-failure chatter: we raise one error instead
    try:
        return yourdfpy.URDF.load(io.BytesIO(xml.encode("utf-8")), build_scene_graph=False,
                                  load_meshes=False, load_collision_meshes=False).robot
    except Exception as exc:  # yourdfpy and lxml raise many unrelated types
        raise URDFError(source, f"cannot be parsed ({type(exc).__name__}: {exc})") from None
    finally:
        logger.setLevel(level)


def read_urdf_text(path) -> str:
    """The text of a URDF file; URDFError when missing or unreadable (worded as for any input file)."""
    return read_text(path, lambda reason: URDFError(str(path), reason))


def with_limits_for_urdfdom(xml: str) -> str:
    """The URDF text with every revolute joint given the ``<limit>`` urdfdom insists on.

    urdfdom (Pinocchio's parser) rejects a revolute joint without ``<limit>``,
    or whose ``<limit>`` lacks ``effort`` or ``velocity``, as exporters often
    write them; this reader accepts them.  The missing element or attributes
    are added as 0 (the URDF default of ``lower`` and ``upper``), which no
    dynamics algorithm reads.  Text that needs nothing is returned unchanged.
    """
    root = ElementTree.fromstring(xml)
    incomplete = [joint for joint in root.iter("joint") if _lacks_urdfdom_limit(joint)]
    if not incomplete:
        return xml
    for joint in incomplete:
        limit = joint.find("limit")
        if limit is None:
            limit = ElementTree.SubElement(joint, "limit")
        for attribute in _URDFDOM_LIMIT:
            limit.set(attribute, limit.get(attribute, "0"))
    return ElementTree.tostring(root, encoding="unicode")


_URDFDOM_LIMIT = ("effort", "velocity")  # what urdfdom requires of a revolute joint's <limit>


def _lacks_urdfdom_limit(joint) -> bool:
    if joint.get("type") != "revolute":
        return False
    limit = joint.find("limit")
    return limit is None or any(limit.get(attribute) is None for attribute in _URDFDOM_LIMIT)


def _check_finite(values, source: str, what: str):
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)):
        raise URDFError(source, f"{what} has non-finite values {array.tolist()}")
    return array


def _link_inertial(link, source: str):
    """(mass, com (3,), inertia about COM (3, 3)) of a URDF link in its own frame."""
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    mass = float(_check_finite(inertial.mass, source, f"link {link.name!r} mass"))
    if mass < 0.0:
        raise URDFError(source, f"link {link.name!r} has mass {mass}, expected >= 0")
    origin = np.eye(4) if inertial.origin is None else _check_finite(
        inertial.origin, source, f"link {link.name!r} inertial origin")
    inertia = np.zeros((3, 3)) if inertial.inertia is None else _check_finite(
        inertial.inertia, source, f"link {link.name!r} inertia")
    rot = origin[:3, :3]
    return mass, origin[:3, 3].copy(), rot @ inertia @ rot.T


def combine_inertials(parts):
    """Combine (mass, com, inertia_com) parts given in one frame into one body."""
    massive = [p for p in parts if p[0] != 0.0 or np.any(p[2])]
    if len(massive) == 1:  # exact: no round-off through the weighted mean
        return massive[0]
    mass = sum(m for m, _, _ in parts)
    if mass == 0.0:
        return 0.0, np.zeros(3), sum((i for _, _, i in parts), np.zeros((3, 3)))
    com = sum(m * c for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, i in parts:
        r = c - com
        inertia += i + parallel_axis(m, r)
    return mass, com, inertia


def _transform_inertial(part, transform):
    mass, com, inertia = part
    rot = transform[:3, :3]
    return mass, transform[:3, :3] @ com + transform[:3, 3], rot @ inertia @ rot.T


_SUPPORTED = ("revolute", "continuous", "fixed")


def _tree(robot, source: str):
    """Children joints per link, the root link, after checking joint types and the tree's shape.

    Every link must be the child of at most one joint and be reached from the
    one root: a closed loop is refused here, before anything walks the tree.
    """
    names = {link.name for link in robot.links}
    children: dict[str, list[Any]] = {}  # link -> its yourdfpy joints (yourdfpy is untyped)
    parent_joint: dict[str, Any] = {}
    for joint in robot.joints:
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in names:
                raise URDFError(source, f"joint {joint.name!r} names {role} link {link!r}, which does not exist")
        if joint.type not in _SUPPORTED:
            raise URDFError(source, f"joint {joint.name!r} is of type {joint.type!r}; "
                                    f"supported types: {', '.join(_SUPPORTED)}")
        if joint.mimic is not None and joint.type != "fixed":
            raise URDFError(source, f"joint {joint.name!r} mimics {joint.mimic.joint!r}; "
                                    "mimic joints are not supported (every joint must be independent)")
        if joint.child in parent_joint:
            first = parent_joint[joint.child]
            raise URDFError(source, f"kinematic loop: link {joint.child!r} is the child of two joints, "
                                    f"{first.name!r} (parent {first.parent!r}) and {joint.name!r} "
                                    f"(parent {joint.parent!r}); expected a tree, each link the child of one joint")
        parent_joint[joint.child] = joint
        children.setdefault(joint.parent, []).append(joint)
    roots = [link.name for link in robot.links if link.name not in parent_joint]
    reached = _reachable(roots[0], children) if len(roots) == 1 else set()
    unreached = [link.name for link in robot.links if link.name not in reached]
    if len(roots) <= 1 and unreached:
        # Each link has one parent at most: following parents from a link the
        # root does not reach can only go round a closed loop.
        loop = _loop_through(unreached[0], parent_joint)
        where = f"not attached to the root link {roots[0]!r}" if roots else "and no root link"
        raise URDFError(source, f"kinematic loop {where}: joints {', '.join(repr(j.name) for j in loop)} "
                                f"close a loop through links {', '.join(repr(j.child) for j in loop)}; "
                                "expected one tree hanging from one root link")
    if len(roots) != 1:
        raise URDFError(source, f"expected one root link, found {len(roots)}: {roots}")
    return children, roots[0]


def _reachable(root: str, children) -> set:
    """Links reached from ``root`` through the joints (each link has one parent: this terminates)."""
    reached, stack = {root}, [root]
    while stack:
        for joint in children.get(stack.pop(), []):
            if joint.child not in reached:
                reached.add(joint.child)
                stack.append(joint.child)
    return reached


def _loop_through(link: str, parent_joint) -> list:
    """The joints of the closed loop met by following parents up from ``link``, in loop order."""
    path: list[Any] = []  # yourdfpy joints
    seen: dict[str, int] = {}
    while link not in seen:
        seen[link] = len(path)
        joint = parent_joint[link]
        path.append(joint)
        link = joint.parent
    return path[seen[link]:][::-1]


def from_urdf(path, tip_frame: str | None = None) -> Chain:
    """Read a serial revolute chain from a URDF file (see :func:`from_urdf_string`)."""
    return from_urdf_string(read_urdf_text(path), tip_frame, source=str(path))


def from_urdf_string(xml: str, tip_frame: str | None = None, source: str = "<xml>") -> Chain:
    """Read a serial revolute chain from URDF text.

    Parameters
    ----------
    xml : str
    tip_frame : str, optional
        Link name of the tip frame; default ``bucket_teeth`` if the URDF has
        it, else the child link of the last moving joint.
    source : str
        How to name the URDF in messages (its path).
    """
    robot = _parse_urdf(xml, source)
    links = {link.name: link for link in robot.links}
    children, root = _tree(robot, source)

    # Walk the tree: each link rides on a moving body (-1: the base) at a fixed placement.
    joints: list[Joint] = []
    body_parts: list[list[Any]] = []  # per body, the inertials of its links
    body_names: list[str] = []
    placement = {root: (-1, np.eye(4))}
    stack = [root]
    while stack:
        link_name = stack.pop()
        owner, to_link = placement[link_name]
        moving = [j for j in children.get(link_name, []) if j.type != "fixed"]
        if len(moving) > 1:
            raise URDFError(source, f"branching tree: link {link_name!r} carries moving joints "
                                    f"{', '.join(repr(j.name) for j in moving)}; expected one serial chain")
        for joint in children.get(link_name, []):
            origin = np.eye(4) if joint.origin is None else _check_finite(
                joint.origin, source, f"joint {joint.name!r} origin")
            if joint.type == "fixed":
                placement[joint.child] = (owner, to_link @ origin)
            else:
                if owner != len(joints) - 1:
                    raise URDFError(source, _branch_message(joints, owner, joint))
                joints.append(_joint(joint, to_link @ origin, source))
                body_names.append(joint.child)
                body_parts.append([])
                placement[joint.child] = (len(joints) - 1, np.eye(4))
            stack.append(joint.child)
        if owner >= 0:
            body_parts[owner].append(_transform_inertial(_link_inertial(links[link_name], source), to_link))
    if not joints:
        raise URDFError(source, "has no revolute or continuous joint; expected a serial chain of at least one")

    bodies = tuple(Body(name, *combine_inertials(parts)) for name, parts in zip(body_names, body_parts))
    tip_name = tip_frame or (DEFAULT_TIP_FRAME if DEFAULT_TIP_FRAME in links else body_names[-1])
    if tip_name not in placement:
        raise UnknownNameError("tip frame", tip_name, sorted(placement))
    tip_body, tip_origin = placement[tip_name]
    if tip_body < 0:
        raise URDFError(source, f"tip frame {tip_name!r} is fixed to the base; expected a frame on a moving link")
    return Chain(name=robot.name, base=root, joints=tuple(joints), bodies=bodies,
                 tip_frame=tip_name, tip_body=tip_body, tip_origin=tip_origin,
                 gravity=np.array([0.0, 0.0, -9.81]), source=source)


def _branch_message(joints, owner, joint) -> str:
    where = "the base" if owner < 0 else f"moving joint {joints[owner].name!r}"
    return (f"branching tree: joint {joint.name!r} hangs from {where}, not from the last joint "
            f"of the chain ({joints[-1].name!r}); expected one serial chain")


def _joint(joint, origin, source: str) -> Joint:
    axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else _check_finite(
        joint.axis, source, f"joint {joint.name!r} axis")
    norm = np.linalg.norm(axis)
    if norm == 0.0:
        raise URDFError(source, f"joint {joint.name!r} has a zero axis; expected a non-zero vector")
    return Joint(joint.name, origin, axis / norm, _limits(joint, source))


def _limits(joint, source: str) -> JointLimits | None:
    """The range of a revolute joint; None when it has none (continuous, or no ``<limit>``).

    As in the URDF specification, a ``<limit>`` without ``lower`` or ``upper``
    means 0 there; lower = upper (a joint exported as locked) is kept as given,
    and whoever samples the range says what it does with it.
    """
    lim = joint.limit
    if joint.type != "revolute" or lim is None:
        return None
    lower, upper, velocity, effort = (float(x or 0.0) for x in (lim.lower, lim.upper, lim.velocity, lim.effort))
    _check_finite([lower, upper, velocity, effort], source,
                  f"joint {joint.name!r} limit (lower, upper, velocity, effort)")
    if lower > upper:
        raise URDFError(source, f"joint {joint.name!r} has limits lower {lower} > upper {upper}; "
                                "expected lower <= upper")
    return JointLimits(lower, upper, velocity, effort)
