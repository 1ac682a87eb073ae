"""The public dynamics functions: validate inputs, dispatch to a backend.

Inputs are converted to float64 and checked at this boundary; backends get
arrays of one common batch shape.  ``q, v, a`` have shape ``(..., nq)``
(broadcast against each other), ``tip_force`` ``(3,)`` or ``(..., 3)``.
"""

from __future__ import annotations

import math

import numpy as np

from backhoe import dynamics, linear
from backhoe.exceptions import BackhoeError, ResultError, StateError

DEFAULT_METHOD = "newton_euler"


def as_state(value, name: str, nq: int, per: str = "one value per joint") -> np.ndarray:
    """float64 array of shape (..., nq); StateError naming the problem otherwise."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise StateError(name, repr(value), f"numbers, shape (..., {nq})") from None
    if array.ndim == 0 or array.shape[-1] != nq:
        raise StateError(name, f"shape {array.shape}", f"shape (..., {nq}), {per}")
    if _sum_is_finite(array):  # cheap test first: a sum is finite only if every entry is
        return array
    bad = ~np.isfinite(array)
    if np.any(bad):
        where = np.argwhere(bad)[:3]
        shown = ", ".join(f"{array[tuple(i)]} at {tuple(int(k) for k in i)}" for i in where)
        raise StateError(name, f"non-finite values ({shown}{', ...' if bad.sum() > 3 else ''})",
                         "finite numbers")
    return array


# Up to this many entries (one state, its mass matrix) a sum of Python floats is cheaper than a numpy
# reduction inside np.errstate, and silent on overflow
_FEW_ENTRIES = 64


def _sum_is_finite(array: np.ndarray) -> bool:
    """Whether the sum of the entries is finite: it is when every entry is, barring an overflow.

    An overflow (entries near 1e308) only sends the caller on to its exact,
    entry by entry test; no numpy warning is raised either way.
    """
    if array.size <= _FEW_ENTRIES:
        return math.isfinite(sum(array.ravel().tolist()))
    with np.errstate(over="ignore", invalid="ignore"):
        return bool(np.isfinite(array.sum()))


def _broadcast(named: dict, nq: int):
    arrays = {k: as_state(v, k, nq) for k, v in named.items()}
    shapes = {a.shape for a in arrays.values()}
    if len(shapes) == 1:  # the usual case, one state or a batch of equal shapes: nothing to broadcast
        return shapes.pop()[:-1], list(arrays.values())
    try:
        batch = np.broadcast_shapes(*(a.shape[:-1] for a in arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{k} {a.shape}" for k, a in arrays.items())
        raise StateError("state", shapes, "batch shapes that broadcast together") from None
    return batch, [np.broadcast_to(a, batch + (nq,)) for a in arrays.values()]


def _tip_force(tip_force, batch):
    if tip_force is None:
        return None
    force = as_state(tip_force, "tip_force", 3, per="a world force (Fx, Fy, Fz) in N")
    if force.shape[:-1] == batch:
        return force
    try:
        return np.broadcast_to(force, batch + (3,))
    except ValueError:
        allowed = "(3,)" if not batch else f"(3,) or {batch + (3,)}"
        raise StateError("tip_force", f"shape {force.shape}", f"shape {allowed} to match the state") from None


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


def finite_result(result: np.ndarray, quantity: str, method: str, inputs) -> np.ndarray:
    """``result`` itself if every entry is finite; ResultError naming ``quantity`` otherwise.

    Finite inputs (checked on the way in) give a non-finite result only when
    float64 overflows, e.g. for a tip force of 1e308 N.
    """
    if _sum_is_finite(result):  # cheap test first: a sum is finite only if every entry is
        return result
    bad = ~np.isfinite(result)
    if not np.any(bad):  # the sum overflowed, the entries did not
        return result
    where = np.argwhere(bad)[:3]
    shown = ", ".join(f"{result[tuple(i)]} at {tuple(int(k) for k in i)}" for i in where)
    largest = max((float(np.max(np.abs(x))) for x in inputs if x is not None and np.size(x)), default=0.0)
    raise ResultError(quantity, method, shown + (", ..." if bad.sum() > 3 else ""),
                      f"largest input magnitude {largest:.3g}")


def inverse_dynamics(model, q, v, a, method: str = DEFAULT_METHOD, tip_force=None) -> np.ndarray:
    """Joint torques tau = M(q) a + h(q, v) + g(q) - J_tip(q)ᵀ F, shape (..., nq), N·m.

    ``tip_force`` F is the force acting on the last body at the tip frame,
    world coordinates, N; None for no load.
    """
    batch, (q, v, a) = _broadcast({"q": q, "v": v, "a": a}, model.nq)
    return _call(method, model, "inverse_dynamics", q, v, a, _tip_force(tip_force, batch))


def mass_matrix(model, q, method: str = DEFAULT_METHOD) -> np.ndarray:
    """Joint-space inertia matrix M(q), shape (..., nq, nq), kg·m²."""
    _, (q,) = _broadcast({"q": q}, model.nq)
    return _call(method, model, "mass_matrix", q)


def gravity(model, q, method: str = DEFAULT_METHOD) -> np.ndarray:
    """Gravity torques g(q) = dV/dq, shape (..., nq), N·m."""
    _, (q,) = _broadcast({"q": q}, model.nq)
    return _call(method, model, "gravity", q)


def velocity_term(model, q, v, method: str = DEFAULT_METHOD) -> np.ndarray:
    """Coriolis and centrifugal torques h(q, v) = C(q, v) v, shape (..., nq), N·m."""
    _, (q, v) = _broadcast({"q": q, "v": v}, model.nq)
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
    batch, (q, v, tau) = _broadcast({"q": q, "v": v, "tau": tau}, model.nq)
    force = _tip_force(tip_force, batch)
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
