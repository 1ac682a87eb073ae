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
    out = np.empty((configs.shape[0], q.shape[-1]))
    if tip_force is None:
        for k in range(configs.shape[0]):
            out[k] = rnea(mdl, data, configs[k], vs[k], accs[k])
    else:
        fext, joint, tip, oMi = pm.fext, pm.tip_joint, pm.tip_in_joint, data.oMi
        kinematics, force_at = pin.forwardKinematics, pin.Force
        forces = _as_rows(tip_force)
        for k in range(configs.shape[0]):
            kinematics(mdl, data, configs[k])
            fext[joint] = tip.act(force_at(forces[k] @ oMi[joint].rotation, _NO_MOMENT))  # (Rᵀ F, r × Rᵀ F)
            out[k] = rnea(mdl, data, configs[k], vs[k], accs[k], fext)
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


# --------------------------------------------------------------------------
# Every quantity of a batch of states in one pass (for `backhoe check`)


def _weightless(pm: PinModel):
    """A copy of the Pinocchio model without gravity, its data and a pool of both, built once per model."""
    cached = getattr(pm, "_weightless", None)
    if cached is None:
        model = pin.Model(pm.model)
        model.gravity.linear = np.zeros(3)
        parallel = hasattr(pin, "rneaInParallel")  # builds without OpenMP lack it
        cached = (model, model.createData(),
                  (pin.ModelPool(pm.model, 1), pin.ModelPool(model, 1)) if parallel else None)
        pm._weightless = cached
    return cached


def _rnea_all(pm: PinModel, with_gravity: bool, configs, v, a) -> np.ndarray:
    """RNEA of every state, shape (N, nv): one C++ call over the states (one thread) where available."""
    model, data, pools = _weightless(pm)
    if with_gravity:
        model, data = pm.model, pm.data
    if pools is None:
        return np.array([pin.rnea(model, data, c, vk, ak) for c, vk, ak in zip(configs, v, a)]).reshape(v.shape)
    out = np.empty((v.shape[1], v.shape[0]), order="F")
    pin.rneaInParallel(1, pools[0 if with_gravity else 1], np.asfortranarray(configs.T),
                       np.asfortranarray(v.T), np.asfortranarray(a.T), out)
    return out.T


def _mass_and_tip_jacobian(pm: PinModel, configs, nv: int):
    """M (N, nv, nv) by CRBA and the tip frame's Jacobian (N, 6, nv) in world axes, one pass per state."""
    mass = np.empty((configs.shape[0], nv, nv))
    jacobian = np.empty((configs.shape[0], 6, nv))
    mdl, data, tip, frame = pm.model, pm.data, pm.tip_id, pin.LOCAL_WORLD_ALIGNED
    for k, config in enumerate(configs):
        pin.computeJointJacobians(mdl, data, config)  # the kinematics the Jacobian is read from
        jacobian[k] = pin.getFrameJacobian(mdl, data, tip, frame)
        mass[k] = pin.crba(mdl, data, config)
    below = np.tril_indices(nv, -1)
    mass[:, below[0], below[1]] = mass[:, below[1], below[0]]  # the C++ fills the upper triangle
    return mass, jacobian


def all_quantities(model, q, v, a, tip_force) -> dict:
    """tau, tau with the tip force, M, g and h of a batch of states, sharing the work between them.

    The results are those of this module's functions up to round-off (tau, g
    and M are bitwise the same; h and the load term agree to ~1e-16 relative):

    * tau (no load), g and h by RNEA over all states in one C++ call each
      (``rneaInParallel``): g is RNEA at v = a = 0, h = C(q, v) v is RNEA at
      a = 0 on a copy of the model without gravity (no g - g cancellation);
    * one Python pass per state for the rest: ``computeJointJacobians`` (the
      kinematics), the tip frame's Jacobian from it, and ``crba``;
    * tau with load = tau - J_tipᵀ F, with J_tip the linear part of the tip
      frame's Jacobian in world axes.

    Parameters
    ----------
    model : Model
    q, v, a : ndarray, shape (B..., nq)
        rad, rad/s, rad/s².
    tip_force : ndarray, shape (B..., 3)
        World force on the body at the tip frame, N.

    Returns
    -------
    dict
        ``tau``, ``tau_load``, ``gravity``, ``velocity_term`` of shape
        (B..., nq) in N·m, ``mass_matrix`` of shape (B..., nq, nq) in kg·m².
    """
    pm = model._pinocchio
    batch = q.shape[:-1]
    qs, vs, accs = _as_rows(q), _as_rows(v), _as_rows(a)
    configs = pm.configs(qs)
    still = np.zeros_like(vs)
    tau = _rnea_all(pm, True, configs, vs, accs)
    gravity_torque = _rnea_all(pm, True, configs, still, still)
    velocity_torque = _rnea_all(pm, False, configs, vs, still)
    mass, jacobian = _mass_and_tip_jacobian(pm, configs, qs.shape[1])
    tau_load = tau - np.einsum("kij,ki->kj", jacobian[:, :3], tip_force.reshape(-1, 3))
    nv = qs.shape[1]
    shape = batch + (nv,)
    return {"tau": tau.reshape(shape), "tau_load": tau_load.reshape(shape),
            "mass_matrix": mass.reshape(batch + (nv, nv)), "gravity": gravity_torque.reshape(shape),
            "velocity_term": velocity_torque.reshape(shape)}


def forward_dynamics(model, q, v, tau, tip_force=None):
    """a = M⁻¹ (tau - h - g + J_tipᵀ F) by Pinocchio's ABA, shape (B..., nq).

    The tip force enters ``aba`` as ``fext``, built as :func:`inverse_dynamics`
    builds it (the force on the tip's body, in its joint's local frame, after
    ``forwardKinematics``).
    """
    pm = model._pinocchio
    nq = q.shape[-1]
    configs, vs, taus = pm.configs(q.reshape(-1, nq)), v.reshape(-1, nq), tau.reshape(-1, nq)
    mdl, data, aba = pm.model, pm.data, pin.aba
    out = np.empty(configs.shape[:1] + (nq,))
    if tip_force is None:
        for k in range(configs.shape[0]):
            out[k] = aba(mdl, data, configs[k], vs[k], taus[k])
    else:
        fext, joint, tip, oMi = pm.fext, pm.tip_joint, pm.tip_in_joint, data.oMi
        kinematics, force_at = pin.forwardKinematics, pin.Force
        forces = tip_force.reshape(-1, 3)
        for k in range(configs.shape[0]):
            kinematics(mdl, data, configs[k])
            fext[joint] = tip.act(force_at(forces[k] @ oMi[joint].rotation, _NO_MOMENT))  # (Rᵀ F, r × Rᵀ F)
            out[k] = aba(mdl, data, configs[k], vs[k], taus[k], fext)
    return out.reshape(q.shape)
