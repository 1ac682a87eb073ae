"""Hydraulic actuation: cylinders, the bucket four-bar, forces two ways, pressures, pin loads, ISO 6015 tool forces.

What is computed from the model's declaration (:mod:`~backhoe.model.actuators`:
the cylinders and the four-bar; :mod:`~backhoe.model.linkage`: lengths, moment
arms, the four-bar's pose, the inverse, and the declaration's checks).  Modules:
:mod:`~backhoe.actuation.virtual_work` and :mod:`~backhoe.actuation.force_balance`
(the two independent force formulations; :mod:`~backhoe.actuation.body_motion`
gives the balance its inertial wrenches), :mod:`~backhoe.actuation.hydraulics`
(pressures, flows, power), :mod:`~backhoe.actuation.tool_forces` (ISO 6015),
:mod:`~backhoe.actuation.cylinders` (the public functions).
"""

from backhoe.actuation.cylinders import (
    ActuatorState,
    CylinderState,
    actuator_state,
    cylinder_forces,
    cylinder_lengths,
    cylinder_moment_arms,
    cylinder_velocities,
    joint_angles_from_lengths,
    joint_torque_limits,
    length_findings,
    stroke_findings,
)
from backhoe.actuation.tool_forces import ToolForces, tool_forces

__all__ = ["ActuatorState", "CylinderState", "actuator_state", "cylinder_forces", "cylinder_lengths",
           "cylinder_moment_arms", "cylinder_velocities", "joint_angles_from_lengths", "joint_torque_limits",
           "length_findings", "stroke_findings", "ToolForces", "tool_forces"]
