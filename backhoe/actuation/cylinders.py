"""Public actuation functions: validate at the boundary, then kinematics, forces, hydraulics.

Arrays ``(..., 3)`` are in the order boom, arm, bucket; states ``(..., nq)``
broadcast like the dynamics functions.  A model without actuators gives a
:class:`~backhoe.exceptions.NoActuatorsError`; a pose the linkage cannot take
an :class:`~backhoe.exceptions.ActuatorPoseError` naming the samples.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from backhoe import api, dynamics
from backhoe.actuation import hydraulics
from backhoe.actuation.force_balance import force_balance
from backhoe.actuation.virtual_work import check_dead_points, forces_from_torques
from backhoe.exceptions import NoActuatorsError, UnknownNameError
from backhoe.metrics import max_relative_difference
from backhoe.model import linkage as kinematics  # the linkage's pose kinematics
from backhoe.model.actuators import CYLINDER_NAMES, STROKE_TOLERANCE
from backhoe.validation import as_state, as_tip_force, broadcast_states, sample_label

FORCE_BALANCE = "force_balance"


def _geometry(chain) -> kinematics.LinkageGeometry:
    return chain.derived(kinematics.geometry_of_chain)


def linkage(model):
    """(LinkageGeometry, Actuators) of a model; NoActuatorsError when it declares none."""
    actuators = getattr(model, "actuators", None)
    if actuators is None:
        raise NoActuatorsError(model.name, model.chain.source)
    return _geometry(model.chain), actuators


def _lengths_and_arms(model, q):
    geometry, actuators = linkage(model)
    return kinematics.lengths_and_moment_arms(geometry, actuators, q, model.joint_names)


def cylinder_lengths(model, q) -> np.ndarray:
    """Pin-to-pin cylinder lengths, shape (..., 3), m."""
    _, (q,) = broadcast_states({"q": q}, model.nq)
    return _lengths_and_arms(model, q)[0]


def cylinder_moment_arms(model, q) -> np.ndarray:
    """Moment arms dl_c/dq_c of boom, arm and bucket cylinders (each on its own joint), shape (..., 3), m."""
    _, (q,) = broadcast_states({"q": q}, model.nq)
    return _lengths_and_arms(model, q)[1]


def cylinder_velocities(model, q, v) -> np.ndarray:
    """Cylinder rates l' = (dl/dq) q', shape (..., 3), m/s (> 0 extends)."""
    _, (q, v) = broadcast_states({"q": q, "v": v}, model.nq)
    geometry, _ = linkage(model)
    return _lengths_and_arms(model, q)[1] * v[..., list(geometry.joint_index)]


def cylinder_forces(model, q, v, a, tip_force=None, method: str = "newton_euler") -> np.ndarray:
    """Cylinder forces, shape (..., 3), N, > 0 pushes the pins apart.

    ``method`` is an inverse-dynamics method (virtual work on its torques,
    see :mod:`backhoe.actuation.virtual_work`) or ``"force_balance"`` (the
    equilibrium of every body, :mod:`backhoe.actuation.force_balance`).
    """
    batch, (q, v, a) = broadcast_states({"q": q, "v": v, "a": a}, model.nq)
    force = as_tip_force(tip_force, batch)
    geometry, actuators = linkage(model)
    if method == FORCE_BALANCE:  # the geometry check only: poses where the linkage closes and can hold
        check_dead_points(_lengths_and_arms(model, q)[1])
        return force_balance(model.chain, geometry, actuators, q, v, a, force).forces
    if method not in dynamics.METHODS:
        raise UnknownNameError("method", method, tuple(dynamics.METHODS) + (FORCE_BALANCE,))
    tau = api.inverse_dynamics(model, q, v, a, method=method, tip_force=force)
    return forces_from_torques(tau, _lengths_and_arms(model, q)[1], geometry.joint_index)


def joint_angles_from_lengths(model, lengths) -> np.ndarray:
    """Boom, arm and bucket angles from cylinder lengths (..., 3) m (what stroke sensors give), shape (..., 3), rad.

    The branch of each inverse is the one the linkage is in at the middle
    of the joint ranges; angles are wrapped to within pi of it.
    """
    geometry, actuators = linkage(model)
    lengths = as_state(lengths, "lengths", 3, per="cylinder lengths of boom, arm, bucket in m")
    joints = [model.chain.joints[i] for i in geometry.joint_index]
    references = [0.5 * (j.limits.lower + j.limits.upper) if j.limits else 0.0 for j in joints]
    return kinematics.joint_angles_from_lengths(geometry, actuators, lengths, references)


def joint_torque_limits(model, q) -> tuple:
    """(lower, upper) joint torques each cylinder can deliver at pose q, each (..., nq), N·m.

    Pushing at the working pressure on the head side and pulling at it on
    the rod side, minus the back pressure; +-inf for joints without a
    cylinder (the swing) and for cylinders declared without a bore.
    """
    _, (q,) = broadcast_states({"q": q}, model.nq)
    return torque_limits_of_valid(model, q)


def torque_limits_of_valid(model, q) -> tuple:
    """:func:`joint_torque_limits` of float64 states q (..., nq) already validated (a simulation's)."""
    geometry, actuators = linkage(model)
    arms = _lengths_and_arms(model, q)[1]
    lower = np.full(q.shape, -np.inf)
    upper = np.full(q.shape, np.inf)
    for k, (name, joint) in enumerate(zip(CYLINDER_NAMES, geometry.joint_index)):
        pull, push = hydraulics.force_range(actuators.cylinders[name])
        if not np.isfinite(push):
            continue
        pulling, pushing = pull * arms[..., k], push * arms[..., k]
        lower[..., joint], upper[..., joint] = np.minimum(pulling, pushing), np.maximum(pulling, pushing)
    return lower, upper


def stroke_findings(model, q, limit: int = 10) -> list:
    """One line per sample and cylinder outside its stroke (cylinder, joint, angle, length), at most ``limit``."""
    _, (q,) = broadcast_states({"q": q}, model.nq)
    geometry, actuators = linkage(model)
    lengths = _lengths_and_arms(model, q)[0]
    out, count = [], 0
    for k, (name, joint) in enumerate(zip(CYLINDER_NAMES, geometry.joint_index)):
        c = actuators.cylinders[name]
        outside = (lengths[..., k] < c.retracted_length - STROKE_TOLERANCE) | \
                  (lengths[..., k] > c.extended_length + STROKE_TOLERANCE)
        for where in np.argwhere(np.atleast_1d(outside)):
            count += 1
            if len(out) < limit:
                index = tuple(int(i) for i in where)
                out.append(f"{sample_label(index, q.ndim > 1)}{name} cylinder out of stroke: length "
                           f"{float(np.atleast_1d(lengths[..., k])[index]):.6g} m outside "
                           f"{c.retracted_length:.6g}..{c.extended_length:.6g} m "
                           f"({model.joint_names[joint]} = {float(np.atleast_1d(q[..., joint])[index]):.6g} rad)")
    if count > limit:
        out.append(f"... and {count - limit} more samples out of stroke")
    return out


@dataclass
class CylinderState:
    """One cylinder at the states: arrays (...), SI units; pressures and flow None without a bore."""

    name: str
    length: np.ndarray
    velocity: np.ndarray
    moment_arm: np.ndarray
    force: np.ndarray
    pressure_head: object
    pressure_rod: object
    flow: object
    power: np.ndarray


@dataclass
class ActuatorState:
    """Everything the actuation layer computes at states (..., nq).

    ``forces`` by virtual work on ``method``'s torques, ``forces_balance`` by
    the force balance, both (..., 3) N; ``pins`` name -> (..., 3) N (world,
    in-plane, from the balance; see :data:`backhoe.actuation.force_balance.PIN_DOC`);
    ``max_rel_diff`` the largest relative difference of the two force sets;
    ``findings`` the samples out of stroke.
    """

    method: str
    cylinders: dict
    forces: np.ndarray
    forces_balance: np.ndarray
    pins: dict
    max_rel_diff: float
    findings: list = field(default_factory=list)


def actuator_state(model, q, v, a, tip_force=None, method: str = "newton_euler") -> ActuatorState:
    """Lengths, rates, moment arms, forces (two ways), pressures, flows, power and pin loads."""
    batch, (q, v, a) = broadcast_states({"q": q, "v": v, "a": a}, model.nq)
    force = as_tip_force(tip_force, batch)
    geometry, actuators = linkage(model)
    lengths, arms = _lengths_and_arms(model, q)
    rates = arms * v[..., list(geometry.joint_index)]
    forces = cylinder_forces(model, q, v, a, force, method=method)
    balance = force_balance(model.chain, geometry, actuators, q, v, a, force)
    cylinders = {}
    for k, name in enumerate(CYLINDER_NAMES):
        c = actuators.cylinders[name]
        p = hydraulics.pressures(c, forces[..., k])
        cylinders[name] = CylinderState(name, lengths[..., k], rates[..., k], arms[..., k], forces[..., k],
                                        None if p is None else p[0], None if p is None else p[1],
                                        hydraulics.flow(c, rates[..., k]),
                                        hydraulics.power(forces[..., k], rates[..., k]))
    findings = stroke_findings(model, q) + pressure_findings(model, forces)
    return ActuatorState(method, cylinders, forces, balance.forces, balance.pins,
                         max_relative_difference(forces, balance.forces), findings)


def pressure_findings(model, forces, limit: int = 10) -> list:
    """One line per sample and cylinder whose force needs more than the working pressure can give."""
    _, actuators = linkage(model)
    forces = np.asarray(forces, dtype=float)
    out, count = [], 0
    for k, name in enumerate(CYLINDER_NAMES):
        c = actuators.cylinders[name]
        pull, push = hydraulics.force_range(c)
        beyond = (forces[..., k] > push) | (forces[..., k] < pull)
        for where in np.argwhere(np.atleast_1d(beyond)):
            count += 1
            if len(out) < limit:
                index = tuple(int(i) for i in where)
                value = float(np.atleast_1d(forces[..., k])[index])
                side, area = ("head", c.area_head) if value > 0 else ("rod", c.area_rod)
                out.append(f"{sample_label(index, forces.ndim > 1)}{name} cylinder force {value:.6g} N is beyond what "
                           f"{c.working_pressure / 1e5:g} bar can give ({pull:.6g}..{push:.6g} N; it needs about "
                           f"{abs(value) / area / 1e5:.4g} bar on the {side} side)")
    if count > limit:
        out.append(f"... and {count - limit} more samples beyond the working pressure")
    return out
