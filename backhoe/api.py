"""The public dynamics functions: validate inputs, dispatch to a backend.

Inputs are converted to float64 and checked at this boundary; backends get
arrays of one common batch shape.  ``q, v, a`` have shape ``(..., nq)``
(broadcast against each other), ``tip_force`` ``(3,)`` or ``(..., 3)``.
"""

from __future__ import annotations

import numpy as np

from backhoe import dynamics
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
    with np.errstate(over="ignore", invalid="ignore"):  # a sum of large finite entries may overflow
        if np.isfinite(array.sum()):  # cheap test first: a sum is finite only if every entry is
            return array
    bad = ~np.isfinite(array)
    if np.any(bad):
        where = np.argwhere(bad)[:3]
        shown = ", ".join(f"{array[tuple(i)]} at {tuple(int(k) for k in i)}" for i in where)
        raise StateError(name, f"non-finite values ({shown}{', ...' if bad.sum() > 3 else ''})",
                         "finite numbers")
    return array


def _broadcast(named: dict, nq: int):
    arrays = {k: as_state(v, k, nq) for k, v in named.items()}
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
    try:
        return np.broadcast_to(force, batch + (3,))
    except ValueError:
        allowed = "(3,)" if not batch else f"(3,) or {batch + (3,)}"
        raise StateError("tip_force", f"shape {force.shape}", f"shape {allowed} to match the state") from None


_QUANTITY = {"inverse_dynamics": "tau", "mass_matrix": "M", "gravity": "g", "velocity_term": "h"}


def _call(method: str, model, function: str, *args):
    if not dynamics.supports(method, model):
        raise BackhoeError(f"method {method!r} cannot evaluate model {model.name!r}: "
                           f"{dynamics.backend(method).SUPPORTS_TEXT}")
    backend = dynamics.backend(method)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # overflow is reported below, once
        result = getattr(backend, function)(dynamics.model_argument(method, model), *args)
    return finite_result(result, _QUANTITY.get(function, function), method, args)


def finite_result(result: np.ndarray, quantity: str, method: str, inputs) -> np.ndarray:
    """``result`` itself if every entry is finite; ResultError naming ``quantity`` otherwise.

    Finite inputs (checked on the way in) give a non-finite result only when
    float64 overflows, e.g. for a tip force of 1e308 N.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        if np.isfinite(result.sum()):  # cheap test first: a sum is finite only if every entry is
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
