"""Pinocchio backend: RNEA with the tip force as an external force, CRBA, gravity.

Pinocchio reads the model's URDF with its own parser (``buildModelFromXML``);
the only things taken from the neutral chain are the gravity vector (a
parameter set may use another |g|), the joint order to check against, and
the tip frame's name.  A URDF ``continuous`` joint is nq = 2 in Pinocchio
(cos, sin); configurations are mapped accordingly.

The tip force ``F`` (world frame, acting on the body at the tip frame's
origin ``p``) enters ``rnea`` as ``fext[j] = oMi[j].actInv(Force(F, p x F))``
for the tip's parent joint ``j``: the force *on* that body, in the joint's
local frame, moment about the joint origin.  States are evaluated in a loop.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import URDFError

TAKES = "model"


class PinModel:
    """A Pinocchio model with its data, tip frame id and configuration map."""

    def __init__(self, model, tip_frame: str):
        self.model = model
        self.data = model.createData()
        self.tip_id = model.getFrameId(tip_frame)
        self.tip_joint = model.frames[self.tip_id].parentJoint
        self.idx_q = [model.joints[j].idx_q for j in range(1, model.njoints)]
        self.is_unbounded = [model.joints[j].nq == 2 for j in range(1, model.njoints)]

    def config(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of joint angles q, shape (nq_pin,)."""
        out = np.empty(self.model.nq)
        for angle, start, unbounded in zip(q, self.idx_q, self.is_unbounded):
            if unbounded:
                out[start:start + 2] = (np.cos(angle), np.sin(angle))
            else:
                out[start] = angle
        return out


def build_model(chain, urdf_xml: str) -> PinModel:
    """Parse the URDF with Pinocchio and check it against the chain's joint order."""
    model = pin.buildModelFromXML(urdf_xml)
    names = tuple(model.names[1:])
    if names != chain.joint_names:
        raise URDFError(chain.source or chain.name,
                        f"Pinocchio reads joints {names}, the chain has {chain.joint_names}")
    if not model.existFrame(chain.tip_frame):
        raise URDFError(chain.source or chain.name, f"Pinocchio has no frame {chain.tip_frame!r}")
    model.gravity.linear = np.asarray(chain.gravity, dtype=float)
    return PinModel(model, chain.tip_frame)


def _states(*arrays):
    """Flatten (B..., n) arrays to (N, n) and return the batch shape."""
    batch = arrays[0].shape[:-1]
    return batch, [a.reshape(-1, a.shape[-1]) for a in arrays]


def tip_external_forces(pm: PinModel, force_world: np.ndarray) -> list:
    """``fext`` for rnea: the tip force, after ``framesForwardKinematics`` ran."""
    fext = [pin.Force.Zero() for _ in range(pm.model.njoints)]
    point = pm.data.oMf[pm.tip_id].translation
    fext[pm.tip_joint] = pm.data.oMi[pm.tip_joint].actInv(
        pin.Force(force_world, np.cross(point, force_world)))
    return fext


def inverse_dynamics(model, q, v, a, tip_force=None):
    """tau = M a + h + g - J_tipᵀ F, shape (B..., nq)."""
    pm = model.pin_model
    batch, (qs, vs, accs) = _states(q, v, a)
    forces = None if tip_force is None else tip_force.reshape(-1, 3)
    out = np.empty_like(qs)
    for k in range(qs.shape[0]):
        config = pm.config(qs[k])
        if forces is None:
            out[k] = pin.rnea(pm.model, pm.data, config, vs[k], accs[k])
        else:
            pin.framesForwardKinematics(pm.model, pm.data, config)
            fext = tip_external_forces(pm, forces[k])
            out[k] = pin.rnea(pm.model, pm.data, config, vs[k], accs[k], fext)
    return out.reshape(batch + (q.shape[-1],))


def mass_matrix(model, q):
    """M(q) by CRBA, symmetrised (the C++ fills the upper triangle), shape (B..., nq, nq)."""
    pm = model.pin_model
    batch, (qs,) = _states(q)
    out = np.empty((qs.shape[0], qs.shape[1], qs.shape[1]))
    for k in range(qs.shape[0]):
        upper = np.triu(pin.crba(pm.model, pm.data, pm.config(qs[k])))
        out[k] = upper + np.triu(upper, 1).T
    return out.reshape(batch + out.shape[1:])


def gravity(model, q):
    """g(q) = dV/dq, shape (B..., nq)."""
    pm = model.pin_model
    batch, (qs,) = _states(q)
    out = np.array([pin.computeGeneralizedGravity(pm.model, pm.data, pm.config(x)) for x in qs])
    return out.reshape(q.shape)


def velocity_term(model, q, v):
    """h(q, v) = C(q, v) v (non-linear effects less gravity), shape (B..., nq)."""
    pm = model.pin_model
    batch, (qs, vs) = _states(q, v)
    out = np.empty_like(qs)
    for k in range(qs.shape[0]):
        config = pm.config(qs[k])
        out[k] = (pin.nonLinearEffects(pm.model, pm.data, config, vs[k])
                  - pin.computeGeneralizedGravity(pm.model, pm.data, config))
    return out.reshape(q.shape)


def tip_jacobian(model, q):
    """Linear Jacobian of the tip frame's origin in world axes, shape (B..., 3, nq)."""
    pm = model.pin_model
    batch, (qs,) = _states(q)
    out = np.empty((qs.shape[0], 3, qs.shape[1]))
    for k in range(qs.shape[0]):
        config = pm.config(qs[k])
        pin.computeJointJacobians(pm.model, pm.data, config)
        pin.updateFramePlacements(pm.model, pm.data)
        out[k] = pin.getFrameJacobian(pm.model, pm.data, pm.tip_id,
                                      pin.LOCAL_WORLD_ALIGNED)[:3]
    return out.reshape(batch + (3, qs.shape[1]))


def tip_position(model, q):
    """World position of the tip frame, shape (B..., 3)."""
    pm = model.pin_model
    batch, (qs,) = _states(q)
    out = np.empty((qs.shape[0], 3))
    for k in range(qs.shape[0]):
        pin.framesForwardKinematics(pm.model, pm.data, pm.config(qs[k]))
        out[k] = pm.data.oMf[pm.tip_id].translation
    return out.reshape(batch + (3,))
