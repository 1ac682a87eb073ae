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
    """A Pinocchio model with its data, tip frame id and configuration map."""

    def __init__(self, model, tip_frame: str):
        self.model = model
        self.data = model.createData()
        self.tip_id = model.getFrameId(tip_frame)
        self.tip_joint = model.frames[self.tip_id].parentJoint
        self.idx_q = [model.joints[j].idx_q for j in range(1, model.njoints)]
        self.is_unbounded = [model.joints[j].nq == 2 for j in range(1, model.njoints)]
        # the tip frame's origin in its joint's frame, as a translation-only placement
        self.tip_in_joint = pin.SE3(np.eye(3), model.frames[self.tip_id].placement.translation.copy())

    def config(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of joint angles q (nq,), shape (nq_pin,)."""
        return self.configs(np.asarray(q, dtype=float)[None])[0]

    def configs(self, qs: np.ndarray) -> np.ndarray:
        """Pinocchio configurations of joint angles qs (N, nq), shape (N, nq_pin)."""
        if not any(self.is_unbounded):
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


def _states(*arrays):
    """Flatten (B..., n) arrays to (N, n) and return the batch shape."""
    batch = arrays[0].shape[:-1]
    return batch, [a.reshape(-1, a.shape[-1]) for a in arrays]


def _zero_forces(pm: PinModel):
    fext = pin.StdVec_Force()
    for _ in range(pm.model.njoints):
        fext.append(pin.Force.Zero())
    return fext


def inverse_dynamics(model, q, v, a, tip_force=None):
    """tau = M a + h + g - J_tipᵀ F, shape (B..., nq)."""
    pm = model.pin_model
    batch, (qs, vs, accs) = _states(q, v, a)
    configs = pm.configs(qs)
    out = np.empty_like(qs)
    mdl, data, rnea = pm.model, pm.data, pin.rnea
    if tip_force is None:
        for k, (config, vk, ak) in enumerate(zip(configs, vs, accs)):
            out[k] = rnea(mdl, data, config, vk, ak)
    else:
        forces = tip_force.reshape(-1, 3)
        fext, joint, tip, oMi = _zero_forces(pm), pm.tip_joint, pm.tip_in_joint, data.oMi
        for k, (config, vk, ak, force) in enumerate(zip(configs, vs, accs, forces)):
            pin.forwardKinematics(mdl, data, config)
            fext[joint] = tip.act(pin.Force(force @ oMi[joint].rotation, _NO_MOMENT))  # (Rᵀ F, r × Rᵀ F)
            out[k] = rnea(mdl, data, config, vk, ak, fext)
    return out.reshape(batch + (q.shape[-1],))


def mass_matrix(model, q):
    """M(q) by CRBA, symmetrised (the C++ fills the upper triangle), shape (B..., nq, nq)."""
    pm = model.pin_model
    batch, (qs,) = _states(q)
    out = np.empty((qs.shape[0], qs.shape[1], qs.shape[1]))
    for k, config in enumerate(pm.configs(qs)):
        out[k] = pin.crba(pm.model, pm.data, config)
    upper = np.triu(out)
    out = upper + np.swapaxes(np.triu(upper, 1), -1, -2)
    return out.reshape(batch + out.shape[1:])


def gravity(model, q):
    """g(q) = dV/dq, shape (B..., nq)."""
    pm = model.pin_model
    batch, (qs,) = _states(q)
    out = np.empty_like(qs)
    for k, config in enumerate(pm.configs(qs)):
        out[k] = pin.computeGeneralizedGravity(pm.model, pm.data, config)
    return out.reshape(q.shape)


def velocity_term(model, q, v):
    """h(q, v) = C(q, v) v, shape (B..., nq), from Pinocchio's Coriolis matrix.

    (``nonLinearEffects - computeGeneralizedGravity`` would give the same
    number, less accurately: h is small beside g at slow speeds.)
    """
    pm = model.pin_model
    batch, (qs, vs) = _states(q, v)
    out = np.empty_like(qs)
    for k, (config, vk) in enumerate(zip(pm.configs(qs), vs)):
        out[k] = pin.computeCoriolisMatrix(pm.model, pm.data, config, vk) @ vk
    return out.reshape(q.shape)


def tip_jacobian(model, q):
    """Linear Jacobian of the tip frame's origin in world axes, shape (B..., 3, nq)."""
    pm = model.pin_model
    batch, (qs,) = _states(q)
    out = np.empty((qs.shape[0], 3, qs.shape[1]))
    for k, config in enumerate(pm.configs(qs)):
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
    for k, config in enumerate(pm.configs(qs)):
        pin.framesForwardKinematics(pm.model, pm.data, config)
        out[k] = pm.data.oMf[pm.tip_id].translation
    return out.reshape(batch + (3,))


def forward_dynamics(model, q, v, tau, tip_force=None):
    """a = M⁻¹ (tau - h - g + J_tipᵀ F) by Pinocchio's ABA, shape (B..., nq).

    The tip force enters ``aba`` as ``fext``, built as :func:`inverse_dynamics`
    builds it (the force on the tip's body, in its joint's local frame, after
    ``forwardKinematics``).
    """
    pm = model.pin_model
    nq = q.shape[-1]
    configs, vs, taus = pm.configs(q.reshape(-1, nq)), v.reshape(-1, nq), tau.reshape(-1, nq)
    mdl, data, aba = pm.model, pm.data, pin.aba
    if tip_force is None:
        out = np.array([aba(mdl, data, config, vk, tk) for config, vk, tk in zip(configs, vs, taus)])
    else:
        fext = pin.StdVec_Force()
        for _ in range(mdl.njoints):
            fext.append(pin.Force.Zero())
        joint, tip, oMi = pm.tip_joint, pm.tip_in_joint, data.oMi
        out = np.empty(configs.shape[:1] + (nq,))
        for k, (config, vk, tk, force) in enumerate(zip(configs, vs, taus, tip_force.reshape(-1, 3))):
            pin.forwardKinematics(mdl, data, config)
            fext[joint] = tip.act(pin.Force(force @ oMi[joint].rotation, _NO_MOMENT))  # (Rᵀ F, r × Rᵀ F)
            out[k] = aba(mdl, data, config, vk, tk, fext)
    return out.reshape(q.shape)
