"""Pinocchio backend: RNEA with the tip force as an external force, CRBA, gravity.

Pinocchio reads the model's URDF with its own parser (``buildModelFromXML``);
the only things taken from the neutral chain are the gravity vector (a
parameter set may use another |g|), the joint order to check against, and
the tip frame's name.  A URDF ``continuous`` joint is nq = 2 in Pinocchio
(cos, sin); configurations are mapped accordingly.

The tip force ``F`` (world frame, acting on the body at the tip frame's
origin ``p``) enters ``rnea`` as ``fext[j] = oMi[j].actInv(Force(F, p x F))``
for the tip's parent joint ``j``: the force *on* that body, in the joint's
local frame, moment about the joint origin.  With ``R`` the joint's
orientation after ``forwardKinematics`` and ``r`` the tip frame's origin in
the joint frame (a constant of the model), that is ``Force(Rᵀ F, r × Rᵀ F)``:
the same force without the world position of the tip.

States are evaluated in a Python loop (``rneaInParallel`` takes no external
forces): the configurations are converted for all states at once, one
``fext`` vector is reused, and each state costs ``forwardKinematics``, one
force and ``rnea``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from backhoe.exceptions import URDFError

TAKES = "model"
_NO_MOMENT = np.zeros(3)


class PinModel:
    """The backend's own Pinocchio model and data, with the tip frame and the configuration map.

    Internal: a loaded :class:`~backhoe.model.Model` keeps one (``model._pinocchio``)
    and gives the user a copy of the ``pinocchio.Model`` and a ``Data`` of their own
    (``model.pin_model``, ``model.pin_data``), so that nothing a user does with
    those changes what this backend computes.
    """

    def __init__(self, model, tip_frame: str):
        self.model = model
        self.data = model.createData()
        self.tip_id = model.getFrameId(tip_frame)
        self.tip_joint = model.frames[self.tip_id].parentJoint
        self.idx_q = [model.joints[j].idx_q for j in range(1, model.njoints)]
        self.is_unbounded = [model.joints[j].nq == 2 for j in range(1, model.njoints)]
        self.has_unbounded = any(self.is_unbounded)
        # the tip frame's origin in its joint's frame, as a translation-only placement
        self.tip_in_joint = pin.SE3(np.eye(3), model.frames[self.tip_id].placement.translation.copy())
        # where crba writes M (the upper triangle), and one external-force vector per model, zero
        # but for the tip joint's entry (written per state)
        self.upper = np.triu(np.ones((model.nv, model.nv), dtype=bool))
        self.fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            self.fext.append(pin.Force.Zero())

    def config(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of joint angles q (nq,), shape (nq_pin,)."""
        return self.configs(np.asarray(q, dtype=float)[None])[0]

    def configs(self, qs: np.ndarray) -> np.ndarray:
        """Pinocchio configurations of joint angles qs (N, nq), shape (N, nq_pin)."""
        if not self.has_unbounded:
            return qs
        out = np.empty((qs.shape[0], self.model.nq))
        for i, (start, unbounded) in enumerate(zip(self.idx_q, self.is_unbounded)):
            if unbounded:
                out[:, start], out[:, start + 1] = np.cos(qs[:, i]), np.sin(qs[:, i])
            else:
                out[:, start] = qs[:, i]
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


def _as_rows(array):
    """(B..., n) -> (N, n): the states one per row (a view where numpy can)."""
    return array.reshape(-1, array.shape[-1])


def inverse_dynamics(model, q, v, a, tip_force=None):
    """tau = M a + h + g - J_tipᵀ F, shape (B..., nq)."""
    pm = model._pinocchio
    configs, vs, accs = pm.configs(_as_rows(q)), _as_rows(v), _as_rows(a)
    mdl, data, rnea = pm.model, pm.data, pin.rnea
    if tip_force is None:
        out = np.array([rnea(mdl, data, config, vk, ak) for config, vk, ak in zip(configs, vs, accs)])
    else:
        fext, joint, tip, oMi = pm.fext, pm.tip_joint, pm.tip_in_joint, data.oMi
        kinematics, force_at = pin.forwardKinematics, pin.Force
        out = np.empty((configs.shape[0], q.shape[-1]))
        for k, (config, vk, ak, force) in enumerate(zip(configs, vs, accs, _as_rows(tip_force))):
            kinematics(mdl, data, config)
            fext[joint] = tip.act(force_at(force @ oMi[joint].rotation, _NO_MOMENT))  # (Rᵀ F, r × Rᵀ F)
            out[k] = rnea(mdl, data, config, vk, ak, fext)
    return out.reshape(q.shape)


def mass_matrix(model, q):
    """M(q) by CRBA, symmetrised (the C++ fills the upper triangle), shape (B..., nq, nq)."""
    pm = model._pinocchio
    mdl, data, crba = pm.model, pm.data, pin.crba
    configs = pm.configs(_as_rows(q))
    upper = np.empty((configs.shape[0],) + q.shape[-1:] * 2)
    for k, config in enumerate(configs):
        upper[k] = crba(mdl, data, config)
    return np.where(pm.upper, upper, upper.swapaxes(-1, -2)).reshape(q.shape + q.shape[-1:])


def gravity(model, q):
    """g(q) = dV/dq, shape (B..., nq)."""
    pm = model._pinocchio
    mdl, data, generalized_gravity = pm.model, pm.data, pin.computeGeneralizedGravity
    return np.array([generalized_gravity(mdl, data, config) for config in pm.configs(_as_rows(q))]).reshape(q.shape)


def velocity_term(model, q, v):
    """h(q, v) = C(q, v) v, shape (B..., nq), from Pinocchio's Coriolis matrix.

    (``nonLinearEffects - computeGeneralizedGravity`` would give the same
    number, less accurately: h is small beside g at slow speeds.)
    """
    pm = model._pinocchio
    mdl, data, coriolis = pm.model, pm.data, pin.computeCoriolisMatrix
    out = [coriolis(mdl, data, config, vk) @ vk for config, vk in zip(pm.configs(_as_rows(q)), _as_rows(v))]
    return np.array(out).reshape(q.shape)


def tip_jacobian(model, q):
    """Linear Jacobian of the tip frame's origin in world axes, shape (B..., 3, nq)."""
    pm = model._pinocchio
    qs = _as_rows(q)
    out = np.empty((qs.shape[0], 3, qs.shape[1]))
    for k, config in enumerate(pm.configs(qs)):
        pin.computeJointJacobians(pm.model, pm.data, config)
        pin.updateFramePlacements(pm.model, pm.data)
        out[k] = pin.getFrameJacobian(pm.model, pm.data, pm.tip_id,
                                      pin.LOCAL_WORLD_ALIGNED)[:3]
    return out.reshape(q.shape[:-1] + (3, qs.shape[1]))
