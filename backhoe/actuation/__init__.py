"""Hydraulic actuation: cylinders, the bucket four-bar, forces two ways, pressures, pin loads, ISO 6015 tool forces.

Modules: :mod:`~backhoe.actuation.layout` (declarations, parsing, validation),
:mod:`~backhoe.actuation.kinematics` (lengths, moment arms, four-bar, inverse),
:mod:`~backhoe.actuation.virtual_work` and :mod:`~backhoe.actuation.force_balance`
(the two independent force formulations; :mod:`~backhoe.actuation.body_motion`
gives the balance its inertial wrenches), :mod:`~backhoe.actuation.hydraulics`
(pressures, flows, power), :mod:`~backhoe.actuation.tool_forces` (ISO 6015),
:mod:`~backhoe.actuation.api` (the public functions).
"""
