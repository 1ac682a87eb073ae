"""The public dynamics functions: validate inputs, dispatch to a backend.

Inputs are converted to float64 and checked at this boundary (:mod:`backhoe.validation`); backends get
arrays of one common batch shape.  ``q, v, a`` have shape ``(..., nq)``
(broadcast against each other), ``tip_force`` ``(3,)`` or ``(..., 3)``.
"""

from __future__ import annotations

import numpy as np

from backhoe import dynamics, linear
from backhoe.exceptions import BackhoeError
from backhoe.validation import as_state as as_state  # re-exported: backhoe.simulation validates with api.as_state
from backhoe.validation import as_tip_force, broadcast_states, finite_result

DEFAULT_METHOD = "newton_euler"


_QUANTITY = {"inverse_dynamics": "tau", "mass_matrix": "M", "gravity": "g", "velocity_term": "h"}


def _call(method: str, model, function: str, *args):
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # overflow is reported below, once
        return evaluator(method, model).evaluate(function, *args)


def evaluator(method: str, model) -> Evaluator:
    """The :class:`Evaluator` of ``method`` on ``model``; UnknownNameError or BackhoeError if it cannot be had."""
    if not isinstance(method, str):
        dynamics.backend(method)  # raises UnknownNameError, listing the methods
    return model.derived(_evaluator, method)


def _evaluator(model, method: str) -> Evaluator:
    """Resolved once per (model, method) (:meth:`~backhoe.model.load.Model.derived`).

    A refusal (an unknown method, a model the method cannot evaluate) raises
    and is not cached.
    """
    if not dynamics.supports(method, model):
        raise BackhoeError(f"method {method!r} cannot evaluate model {model.name!r}: "
                           f"{dynamics.backend(method).SUPPORTS_TEXT}")
    return Evaluator(method, model)


class Evaluator:
    """One method's dynamics on one model, resolved once: the single path of the public functions.

    The public functions validate and broadcast their inputs, then call this;
    a loop that validated its inputs once (the closed-loop simulation) calls
    it directly.  Its functions take float64 arrays of one batch shape
    ``(..., nq)`` (the tip force ``(..., 3)`` or None), check their results
    for overflow (:func:`finite_result`), and leave numpy's floating-point
    error state to the caller.
    """

    def __init__(self, method: str, model):
        self.method, self.model = method, model
        self.backend = dynamics.backend(method)
        self.argument = dynamics.model_argument(method, model)
        self.joints = _evaluated_indices(self.backend, model)
        if self.joints is not None:  # the rows and columns of M of the evaluated joints
            self._block = (..., self.joints, self.joints) if isinstance(self.joints, slice) else \
                (..., self.joints[:, None], self.joints)
        self.has_own_forward_dynamics = hasattr(self.backend, "forward_dynamics")  # Pinocchio's ABA
        self._fused = getattr(self.backend, "mass_matrix_and_inverse_dynamics", None)

    def evaluate(self, function: str, *args) -> np.ndarray:
        """The backend's ``function`` of the model and ``args``, checked finite."""
        result = getattr(self.backend, function)(self.argument, *args)
        return finite_result(result, _QUANTITY.get(function, function), self.method, args)

    def inverse_dynamics(self, q, v, a, tip_force=None) -> np.ndarray:
        return self.evaluate("inverse_dynamics", q, v, a, tip_force)

    def mass_and_inverse_dynamics(self, q, v, a, tip_force=None):
        """M(q) and the inverse dynamics of K motions at the same configurations q.

        What a closed-loop stage needs at once: the controller's model torque
        and the plant's bias are two motions at one q.  Backends with
        ``mass_matrix_and_inverse_dynamics`` share their per-configuration
        work (the kinematics); the others get M from ``mass_matrix`` and the
        K motions as one ``inverse_dynamics`` call on the stacked states.

        Parameters
        ----------
        q : ndarray, shape (B..., nq)
        v, a : ndarray, shape (K, B..., nq)
        tip_force : ndarray, shape (K, B..., 3), or None

        Returns
        -------
        (M (B..., nq, nq) kg·m², tau (K, B..., nq) N·m)
        """
        if self._fused is not None:
            mass, tau = self._fused(self.argument, q, v, a, tip_force)
        else:
            mass = self.backend.mass_matrix(self.argument, q)
            configurations = np.empty(v.shape)  # q repeated for each motion (cheaper than broadcast_to for few)
            configurations[...] = q
            tau = self.backend.inverse_dynamics(self.argument, configurations, v, a, tip_force)
        return (finite_result(mass, "M", self.method, (q,)),
                finite_result(tau, "tau", self.method, (q, v, a, tip_force)))

    def accelerations(self, mass, rhs) -> np.ndarray:
        """a with M a = rhs, (B..., nq), rad/s²; M (B..., nq, nq); 0 for joints the method does not evaluate."""
        joints = self.joints
        if joints is None:
            return _solve(mass, rhs, self.model, self.method)
        out = np.zeros(rhs.shape)
        out[..., joints] = _solve(mass[self._block], rhs[..., joints], self.model, self.method)
        return out

    def forward_dynamics(self, q, v, tau, tip_force=None) -> np.ndarray:
        """Joint accelerations (..., nq), rad/s², see :func:`forward_dynamics`."""
        if self.has_own_forward_dynamics:
            return self.evaluate("forward_dynamics", q, v, tau, tip_force)
        mass, bias = self.mass_and_inverse_dynamics(q, v[None], np.zeros((1,) + v.shape),
                                                    None if tip_force is None else tip_force[None])
        return self.accelerations(mass, tau - bias[0])


def inverse_dynamics(model, q, v, a, method: str = DEFAULT_METHOD, tip_force=None) -> np.ndarray:
    """Joint torques tau = M(q) a + h(q, v) + g(q) - J_tip(q)ᵀ F, shape (..., nq), N·m.

    ``tip_force`` F is the force acting on the last body at the tip frame,
    world coordinates, N; None for no load.
    """
    batch, (q, v, a) = broadcast_states({"q": q, "v": v, "a": a}, model.nq)
    return _call(method, model, "inverse_dynamics", q, v, a, as_tip_force(tip_force, batch))


def mass_matrix(model, q, method: str = DEFAULT_METHOD) -> np.ndarray:
    """Joint-space inertia matrix M(q), shape (..., nq, nq), kg·m²."""
    _, (q,) = broadcast_states({"q": q}, model.nq)
    return _call(method, model, "mass_matrix", q)


def gravity(model, q, method: str = DEFAULT_METHOD) -> np.ndarray:
    """Gravity torques g(q) = dV/dq, shape (..., nq), N·m."""
    _, (q,) = broadcast_states({"q": q}, model.nq)
    return _call(method, model, "gravity", q)


def velocity_term(model, q, v, method: str = DEFAULT_METHOD) -> np.ndarray:
    """Coriolis and centrifugal torques h(q, v) = C(q, v) v, shape (..., nq), N·m."""
    _, (q, v) = broadcast_states({"q": q, "v": v}, model.nq)
    return _call(method, model, "velocity_term", q, v)


FORWARD_DEFAULT_METHOD = "pinocchio"  # ABA: O(nq) and the cheapest single state, what a simulator asks for


def forward_dynamics(model, q, v, tau, method: str = FORWARD_DEFAULT_METHOD, tip_force=None) -> np.ndarray:
    """Joint accelerations a = M(q)⁻¹ (tau - h(q, v) - g(q) + J_tip(q)ᵀ F), shape (..., nq), rad/s².

    Parameters
    ----------
    q, v, tau : array, shape (..., nq)
        rad, rad/s, N·m; broadcast against each other.
    method : str
        ``pinocchio`` uses Pinocchio's ABA.  Every other method solves
        ``M(q) a = tau - inverse_dynamics(q, v, 0, F)`` with its own M and
        inverse dynamics (one batched solve, :mod:`backhoe.linear`).  ``paper``
        has no swing equation (its M has a zero swing row and column): it
        solves the block of the joints it evaluates (boom, arm, bucket) and
        returns a swing acceleration of 0, i.e. the swing is held at rest.
    tip_force : array, shape (3,) or (..., 3), optional
        The force acting on the last body at the tip frame, world frame, N.
    """
    batch, (q, v, tau) = broadcast_states({"q": q, "v": v, "tau": tau}, model.nq)
    force = as_tip_force(tip_force, batch)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # overflow is reported, once
        return evaluator(method, model).forward_dynamics(q, v, tau, force)


def _evaluated_indices(backend, model):
    """The joints a backend evaluates: None for all (unless it declares EVALUATED_JOINTS), else a slice of
    them where they are consecutive (a view of M's block, no copy), else their index array."""
    names = getattr(backend, "EVALUATED_JOINTS", None)
    if names is None:
        return None
    index = np.array([model.joint_names.index(n) for n in names])
    if np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return index


def _solve(mass, rhs, model, method):
    try:
        return linear.solve(mass, rhs)
    except np.linalg.LinAlgError:
        raise BackhoeError(f"forward dynamics of model {model.name!r} by {method}: the mass matrix is "
                           f"singular at some state (a joint moves no mass), expected a positive definite M") from None
