"""A payload carried by the bucket: a point mass at the COM of the tip frame's body.

A point mass at the body's COM adds to its mass and leaves its COM and its
inertia about the COM unchanged, so the loaded body needs no parallel-axis
shift.  The loaded model is a new :class:`~backhoe.model.load.Model`: its
chain carries the heavier body, and Pinocchio reads a URDF written from that
chain; everything else (joint names, tip frame, actuators) is the model's.
"""

from __future__ import annotations

import dataclasses
import math

from backhoe.exceptions import StateError
from backhoe.model.urdf import to_xml


def with_payload(model, mass: float):
    """``model`` with ``mass`` kg added at the COM of the body carrying the tip frame (0: the model itself)."""
    mass = float(mass)
    if not math.isfinite(mass) or mass < 0.0:
        raise StateError("payload", repr(mass), "a mass >= 0 kg")
    if mass == 0.0:
        return model
    chain = model.chain
    bodies = list(chain.bodies)
    body = bodies[chain.tip_body]
    bodies[chain.tip_body] = dataclasses.replace(body, mass=body.mass + mass)
    loaded = dataclasses.replace(chain, bodies=tuple(bodies))
    return dataclasses.replace(model, chain=loaded, urdf_xml=to_xml(loaded, allow_unphysical=True))
