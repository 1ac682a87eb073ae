"""Cylinder forces and pin loads from the equilibrium of every body: one linear solve per state.

The second formulation (docs/DESIGN.md, "Actuation conventions"); it never uses
joint torques.  Every body is in equilibrium under its d'Alembert inertial
wrench (:mod:`backhoe.actuation.body_motion`, full 3-D, so a moving swing is
included), gravity, the soil force at the teeth, the pin reactions and the
cylinder forces:

* boom, arm, bucket: two force equations and one moment equation each, in the
  boom plane (the swing frame's x, z and the moment about its y axis, the
  joints' axis);
* the pin H, where the bucket cylinder, the side link J-H and the H-link H-K
  meet (all massless two-force members): two force equations.

Unknowns (11): the reactions at the boom, arm and bucket joints (x, z each),
the three cylinder forces, and the axial forces of the side link and the
H-link (> 0 pushes, like the cylinders).  The 11 x 11 systems of all states
are stacked and solved with one ``numpy.linalg.solve``.

The approximation: only the in-plane part is balanced.  The out-of-plane
force and the moments about the other two axes of each body's wrench (a
moving swing makes them non-zero) are carried by the pins in bending and by
the swing bearing, not by the cylinders; the reported pin loads are the
in-plane forces.  The moment about the joint axis of a force depends only on
its in-plane components, so the cylinder forces are exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from backhoe.actuation.body_motion import body_motion
from backhoe.exceptions import ActuatorPoseError
from backhoe.geometry import cos_sin, turn_planar
from backhoe.model import linkage as kinematics  # the linkage's pose kinematics

# Pin name -> (the point, the body whose load it is); letters as in the design notes.
PIN_NAMES = ("boom_joint_B", "arm_joint_A", "bucket_joint_L", "boom_cylinder_base_C", "boom_cylinder_rod_D",
             "arm_cylinder_base_E", "arm_cylinder_rod_F", "bucket_cylinder_base_G", "linkage_H",
             "side_link_J", "h_link_K")
PIN_DOC = {
    "boom_joint_B": "force of the swing link on the boom at the boom joint",
    "arm_joint_A": "force of the boom on the arm at the arm joint",
    "bucket_joint_L": "force of the arm on the bucket at the bucket joint",
    "boom_cylinder_base_C": "force of the boom cylinder on the swing link",
    "boom_cylinder_rod_D": "force of the boom cylinder on the boom",
    "arm_cylinder_base_E": "force of the arm cylinder on the boom",
    "arm_cylinder_rod_F": "force of the arm cylinder on the arm",
    "bucket_cylinder_base_G": "force of the bucket cylinder on the arm",
    "linkage_H": "force of the bucket cylinder on the pin H (side link and H-link carry it on)",
    "side_link_J": "force of the side link on the arm at J",
    "h_link_K": "force of the H-link on the bucket at K",
}
_CHUNK = 4096  # states per solve: the stacked systems stay in cache


@dataclass
class BalanceResult:
    """Cylinder forces (..., 3) N (boom, arm, bucket; > 0 pushes) and pin loads name -> (..., 3) N, world frame."""

    forces: np.ndarray
    pins: dict


def _cross(r, f):
    """y component of r x f for planar (x, z) pairs: r_z f_x - r_x f_z."""
    return r[1] * f[0] - r[0] * f[1]


def _unit(p, q):
    """Unit vector from q to p, planar pairs."""
    dx, dz = p[0] - q[0], p[1] - q[1]
    norm = np.hypot(dx, dz)
    return dx / norm, dz / norm


def _at(pivot, cs, point):
    rx, rz = turn_planar(cs, point)
    return pivot[0] + rx, pivot[1] + rz


def pin_positions(geometry, actuators, alpha, beta, gamma) -> dict:
    """Every pin, the teeth ("tip") and the joints in the swing frame's (x, z), arrays (N,)."""
    cyl, fb = actuators.cylinders, actuators.four_bar
    boom, arm = cos_sin(alpha), cos_sin(alpha + beta)
    bucket = cos_sin(alpha + beta + gamma)
    b = (np.broadcast_to(geometry.boom_pivot[0], alpha.shape), np.broadcast_to(geometry.boom_pivot[1], alpha.shape))
    a = _at(b, boom, geometry.arm_pivot)
    lp = _at(a, arm, geometry.bucket_pivot)
    (hx, hz), _, _ = kinematics.four_bar_point_h(geometry, fb, gamma)
    return {"B": b, "A": a, "L": lp, "C": cyl["boom"].base_pin, "D": _at(b, boom, cyl["boom"].rod_pin),
            "E": _at(b, boom, cyl["arm"].base_pin), "F": _at(a, arm, cyl["arm"].rod_pin),
            "G": _at(a, arm, cyl["bucket"].base_pin), "J": _at(a, arm, fb.J), "H": _at(a, arm, (hx, hz)),
            "K": _at(lp, bucket, fb.K), "tip": _at(lp, bucket, geometry.teeth)}


def _assemble(p, dyn):
    """The stacked systems A (N, 11, 11) and right-hand sides b (N, 11)."""
    n = p["B"][0].shape[0]
    u1, u2, u3 = _unit(p["D"], p["C"]), _unit(p["F"], p["E"]), _unit(p["H"], p["G"])
    ujh, uhk = _unit(p["H"], p["J"]), _unit(p["H"], p["K"])
    m = np.zeros((n, 11, 11))
    rhs = np.zeros((n, 11))

    def rel(name, pivot):
        return p[name][0] - p[pivot][0], p[name][1] - p[pivot][1]

    def force(row, col, u, sign=1.0):  # a force along u of unknown magnitude, into the two force rows
        m[:, row, col], m[:, row + 1, col] = sign * u[0], sign * u[1]

    def reaction(row, col, sign=1.0):  # an unknown (x, z) reaction
        m[:, row, col] = m[:, row + 1, col + 1] = sign

    def moment_of_reaction(row, col, r, sign=1.0):
        m[:, row, col], m[:, row, col + 1] = sign * r[1], -sign * r[0]

    # boom: R_B + F1 u1 - R_A - F2 u2 = boom's (m a - m g); moments about B
    reaction(0, 0), force(0, 2, u1), reaction(0, 3, -1.0), force(0, 5, u2, -1.0)
    m[:, 2, 2] = _cross(rel("D", "B"), u1)
    moment_of_reaction(2, 3, rel("A", "B"), -1.0)
    m[:, 2, 5] = -_cross(rel("E", "B"), u2)
    # arm: R_A + F2 u2 - R_L - F3 u3 - s u_JH = arm's (m a - m g); moments about A
    reaction(3, 3), force(3, 5, u2), reaction(3, 6, -1.0), force(3, 8, u3, -1.0), force(3, 9, ujh, -1.0)
    m[:, 5, 5] = _cross(rel("F", "A"), u2)
    moment_of_reaction(5, 6, rel("L", "A"), -1.0)
    m[:, 5, 8] = -_cross(rel("G", "A"), u3)
    m[:, 5, 9] = -_cross(rel("J", "A"), ujh)
    # bucket: R_L - c u_HK = bucket's (m a - m g) - F_soil; moments about L
    reaction(6, 6), force(6, 10, uhk, -1.0)
    m[:, 8, 10] = -_cross(rel("K", "L"), uhk)
    # pin H: F3 u3 + s u_JH + c u_HK = 0
    force(9, 8, u3), force(9, 9, ujh), force(9, 10, uhk)
    for row, pivot, (net, com, moment_y) in zip((0, 3, 6), ("B", "A", "L"), dyn["bodies"]):
        rhs[:, row], rhs[:, row + 1] = net
        r = (com[0] - p[pivot][0], com[1] - p[pivot][1])
        rhs[:, row + 2] = _cross(r, net) + moment_y
    soil = dyn["soil"]
    rhs[:, 6] -= soil[0]
    rhs[:, 7] -= soil[1]
    rhs[:, 8] -= _cross(rel("tip", "L"), soil)
    return m, rhs, (u1, u2, u3, ujh, uhk)


def _dynamics(chain, q, v, a, tip_force):
    """Per body (boom, arm, bucket): (m a - m g) planar, COM planar, inertial moment about y; soil planar.

    "Planar" is the swing frame's (x, z); every world vector of a state is
    turned into that frame by one stacked product with its rotation.
    """
    motion = body_motion(chain, q, v, a)
    base = motion.origin[0]
    world = []
    for i in (1, 2, 3):
        world += [motion.force[i] - chain.bodies[i].mass * chain.gravity, motion.com[i] - base, motion.moment[i]]
    world.append(np.zeros_like(base) if tip_force is None else tip_force)
    local = np.matmul(np.stack(world, axis=1), motion.rotation[0])  # rows v^T R = (R^T v)^T
    bodies = [((local[:, j, 0], local[:, j, 2]), (local[:, j + 1, 0], local[:, j + 1, 2]), local[:, j + 2, 1])
              for j in (0, 3, 6)]
    return {"bodies": bodies, "soil": (local[:, 9, 0], local[:, 9, 2]), "rotation": motion.rotation[0]}


def _solve(m, rhs, first: int):
    """Solve the stacked systems; ``first`` is the index of the chunk's first state (for the message)."""
    try:
        return np.linalg.solve(m, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        cond = np.linalg.cond(m)
        where = (first + np.flatnonzero(~np.isfinite(cond) | (cond > 1e15))[:5]).tolist()
        raise ActuatorPoseError("linkage", f"the force balance has no unique solution at (flat) samples {where}: "
                                "a cylinder or link at a dead point",
                                "poses where every cylinder has a non-zero moment arm") from None


def _chunk(chain, geometry, actuators, q, v, a, tip_force, first: int = 0):
    idx = geometry.joint_index
    p = pin_positions(geometry, actuators, q[:, idx[0]], q[:, idx[1]], q[:, idx[2]])
    dyn = _dynamics(chain, q, v, a, tip_force)
    m, rhs, units = _assemble(p, dyn)
    x = _solve(m, rhs, first)
    u1, u2, u3, ujh, uhk = units
    planar = {"boom_joint_B": (x[:, 0], x[:, 1]), "arm_joint_A": (x[:, 3], x[:, 4]),
              "bucket_joint_L": (x[:, 6], x[:, 7]),
              "boom_cylinder_base_C": (-x[:, 2] * u1[0], -x[:, 2] * u1[1]),
              "boom_cylinder_rod_D": (x[:, 2] * u1[0], x[:, 2] * u1[1]),
              "arm_cylinder_base_E": (-x[:, 5] * u2[0], -x[:, 5] * u2[1]),
              "arm_cylinder_rod_F": (x[:, 5] * u2[0], x[:, 5] * u2[1]),
              "bucket_cylinder_base_G": (-x[:, 8] * u3[0], -x[:, 8] * u3[1]),
              "linkage_H": (x[:, 8] * u3[0], x[:, 8] * u3[1]),
              "side_link_J": (-x[:, 9] * ujh[0], -x[:, 9] * ujh[1]),
              "h_link_K": (-x[:, 10] * uhk[0], -x[:, 10] * uhk[1])}
    local = np.zeros((x.shape[0], len(PIN_NAMES), 3))
    for k, name in enumerate(PIN_NAMES):
        local[:, k, 0], local[:, k, 2] = planar[name]
    world = np.matmul(local, np.swapaxes(dyn["rotation"], -1, -2))  # rows (R f)^T = f^T R^T
    return x[:, [2, 5, 8]], {name: world[:, k] for k, name in enumerate(PIN_NAMES)}


def force_balance(chain, geometry, actuators, q, v, a, tip_force=None) -> BalanceResult:
    """Cylinder forces and pin loads at states (..., nq) (validated, broadcast); tip_force (..., 3) or None."""
    batch = q.shape[:-1]
    flat = [x.reshape(-1, x.shape[-1]) for x in (q, v, a)]
    force = None if tip_force is None else np.broadcast_to(tip_force, batch + (3,)).reshape(-1, 3)
    n = flat[0].shape[0]
    forces, pins = np.empty((n, 3)), {name: np.empty((n, 3)) for name in PIN_NAMES}
    for start in range(0, n, _CHUNK):
        part = slice(start, start + _CHUNK)
        q_part, v_part, a_part = (x[part] for x in flat)
        f, p = _chunk(chain, geometry, actuators, q_part, v_part, a_part,
                      None if force is None else force[part], start)
        forces[part] = f
        for name in PIN_NAMES:
            pins[name][part] = p[name]
    return BalanceResult(forces.reshape(batch + (3,)), {k: val.reshape(batch + (3,)) for k, val in pins.items()})
