"""Input validation: one copy of every check at the package's boundaries.

* States and forces: :func:`as_state` (a float64 array ``(..., n)``, finite),
  :func:`broadcast_states` (named states to one batch shape),
  :func:`as_tip_force` (a world force ``(3,)`` or ``(..., 3)`` against a batch);
  a :class:`~backhoe.exceptions.StateError` names the field, what was found
  and what was expected.
* Results: :func:`finite_result` (a :class:`~backhoe.exceptions.ResultError`
  where finite inputs overflowed), with :func:`sum_is_finite`, the cheap test
  that comes first, and :func:`non_finite_entries`, the ``"x at (i, j)"`` list
  both kinds of error print.
* Samples of a batch: :func:`sample_name` and :func:`sample_label`, the
  ``"sample i: "`` that messages about one sample of a batch start with.
* Fields of a JSON document (parameter files): :func:`json_number` and
  :func:`json_object`, raising :class:`~backhoe.exceptions.ParameterError`.

The bottom layer: it imports numpy, the standard library and
:mod:`backhoe.exceptions` only.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

from backhoe.exceptions import MISSING, ParameterError, ResultError, StateError

SHOWN_ENTRIES = 3  # non-finite entries a message lists before ", ..."

# Up to this many entries (one state, its mass matrix) a sum of Python floats is cheaper than a numpy
# reduction inside np.errstate, and silent on overflow
_FEW_ENTRIES = 64


# --------------------------------------------------------------------------
# Finite numbers


def sum_is_finite(array: np.ndarray) -> bool:
    """Whether the sum of the entries is finite: it is when every entry is, barring an overflow.

    An overflow (entries near 1e308) only sends the caller on to its exact,
    entry by entry test; no numpy warning is raised either way.
    """
    if array.size <= _FEW_ENTRIES:
        return math.isfinite(sum(array.ravel().tolist()))
    with np.errstate(over="ignore", invalid="ignore"):
        return bool(np.isfinite(array.sum()))


def non_finite_entries(array: np.ndarray) -> str:
    """The first non-finite entries of ``array`` and their indices, e.g. ``"nan at (0, 2), inf at (1, 0)"``.

    At most :data:`SHOWN_ENTRIES` are listed, followed by ``", ..."`` when
    there are more; ``""`` when every entry is finite.
    """
    bad = ~np.isfinite(array)
    where = np.argwhere(bad)[:SHOWN_ENTRIES]
    shown = ", ".join(f"{array[tuple(i)]} at {tuple(int(k) for k in i)}" for i in where)
    return shown + (", ..." if bad.sum() > SHOWN_ENTRIES else "")


def finite_result(result: np.ndarray, quantity: str, method: str,
                  inputs: Iterable[npt.ArrayLike | None]) -> np.ndarray:
    """``result`` itself if every entry is finite; ResultError naming ``quantity`` otherwise.

    Finite inputs (checked on the way in) give a non-finite result only when
    float64 overflows, e.g. for a tip force of 1e308 N.

    Parameters
    ----------
    result : ndarray
        What ``method`` computed.
    quantity : str
        Its name in the message, e.g. ``"tau"``.
    method : str
    inputs : sequence of array or None
        The arguments ``result`` came from: the message gives their largest magnitude.
    """
    if sum_is_finite(result):  # cheap test first: a sum is finite only if every entry is
        return result
    shown = non_finite_entries(result)
    if not shown:  # the sum overflowed, the entries did not
        return result
    largest = max((float(np.max(np.abs(x))) for x in inputs if x is not None and np.size(x)), default=0.0)
    raise ResultError(quantity, method, shown, f"largest input magnitude {largest:.3g}")


# --------------------------------------------------------------------------
# States and forces


def as_state(value: npt.ArrayLike, name: str, n: int, per: str = "one value per joint") -> np.ndarray:
    """``value`` as a float64 array of shape (..., n), every entry finite.

    Parameters
    ----------
    value : array_like
    name : str
        The field, as the message names it (``"q"``, ``"tip_force"``...).
    n : int
        The length of the last axis (nq for a joint state, 3 for a force).
    per : str
        What the last axis holds, for the message.

    Raises
    ------
    StateError
        If ``value`` is not numbers, has another last axis, or has a
        non-finite entry (the first ones are named with their indices).
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise StateError(name, repr(value), f"numbers, shape (..., {n})") from None
    if array.ndim == 0 or array.shape[-1] != n:
        raise StateError(name, f"shape {array.shape}", f"shape (..., {n}), {per}")
    if sum_is_finite(array):  # cheap test first: a sum is finite only if every entry is
        return array
    shown = non_finite_entries(array)
    if shown:
        raise StateError(name, f"non-finite values ({shown})", "finite numbers")
    return array


def broadcast_states(named: Mapping[str, npt.ArrayLike], n: int) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Named states, each validated by :func:`as_state`, broadcast to one batch shape.

    Parameters
    ----------
    named : dict
        name -> array_like of shape (..., n), in the order of the result.
    n : int

    Returns
    -------
    (tuple, list of ndarray)
        The batch shape B and the states, each of shape B + (n,) (read-only
        broadcast views where a state was broadcast).

    Raises
    ------
    StateError
        Naming every state's shape when the batch shapes do not broadcast.
    """
    arrays = {k: as_state(v, k, n) for k, v in named.items()}
    shapes = {a.shape for a in arrays.values()}
    if len(shapes) == 1:  # the usual case, one state or a batch of equal shapes: nothing to broadcast
        return shapes.pop()[:-1], list(arrays.values())
    try:
        batch = np.broadcast_shapes(*(a.shape[:-1] for a in arrays.values()))
    except ValueError:
        listed = ", ".join(f"{k} {a.shape}" for k, a in arrays.items())
        raise StateError("state", listed, "batch shapes that broadcast together") from None
    return batch, [np.broadcast_to(a, batch + (n,)) for a in arrays.values()]


def as_tip_force(tip_force: npt.ArrayLike | None, batch: tuple[int, ...]) -> np.ndarray | None:
    """The force on the last body at the tip frame, world frame, N, shape ``batch + (3,)``; None stays None.

    ``tip_force`` is ``(3,)`` (one force for every state) or of the states'
    batch shape ``batch + (3,)``; StateError naming its shape otherwise.
    """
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


# --------------------------------------------------------------------------
# Samples of a batch


def sample_name(index: int | Sequence[int] | np.ndarray) -> str:
    """``"sample 3"`` for an index (3,) into a 1-D batch, ``"sample (1, 2)"`` for (1, 2) into a 2-D one.

    ``index``: a sequence of ints (a row of ``np.argwhere``) or one int.
    """
    ints = tuple(int(k) for k in np.atleast_1d(index))
    return f"sample {ints[0] if len(ints) == 1 else ints}"


def sample_label(index: int | Sequence[int] | np.ndarray, batched: bool) -> str:
    """The prefix ``"sample i: "`` of a message about one sample of a batch; ``""`` for a single state.

    Parameters
    ----------
    index : int or sequence of int
        The sample's index in the batch (see :func:`sample_name`).
    batched : bool
        Whether the input was a batch of states (False for one state, whose
        message names no sample).
    """
    return f"{sample_name(index)}: " if batched else ""


# --------------------------------------------------------------------------
# Fields of a JSON document


@overload
def json_number(value: object, field: str, positive: bool = ..., nullable: Literal[False] = ...) -> float: ...
@overload
def json_number(value: object, field: str, positive: bool = ..., *, nullable: bool) -> float | None: ...
def json_number(value: object, field: str, positive: bool = False, nullable: bool = False) -> float | None:
    """A JSON number as a float; None for null where ``nullable``.

    Parameters
    ----------
    value : object
        The field's value as parsed (a bool is not a number here).
    field : str
        Its dotted path, e.g. ``"links.boom.mass"``.
    positive : bool
        Whether the number must be > 0.
    nullable : bool
        Whether null (None) is accepted.

    Raises
    ------
    ParameterError
        If the value is not a number (or null where allowed), is not finite,
        or is not > 0 where ``positive``.
    """
    if value is None and nullable:
        return None
    alternative = " or null" if nullable else ""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(field, value, "a number" + alternative)
    number = float(value)
    if not math.isfinite(number):
        raise ParameterError(field, number, "a finite number")
    if positive and number <= 0.0:
        raise ParameterError(field, number, "a number > 0" + alternative)
    return number


def json_object(value: object, field: str, required: Sequence[str], optional: Sequence[str] = ()) -> Mapping[str, Any]:
    """``value`` itself if it is a JSON object with every ``required`` field and no field not listed.

    Parameters
    ----------
    value : object
    field : str
        Its dotted path; ``""`` for the document's top level.
    required, optional : sequence of str
        The field names it must have, and those it may have.

    Raises
    ------
    ParameterError
        Naming the first missing or unknown field, or the object itself if it
        is not one.
    """
    known = tuple(required) + tuple(optional)
    if not isinstance(value, Mapping):
        raise ParameterError(field or "(top level)", value, f"an object with fields {', '.join(known)}")
    prefix = f"{field}." if field else ""
    missing = [k for k in required if k not in value]
    if missing:
        raise ParameterError(prefix + missing[0], MISSING, "a value (every field is required)")
    unknown = sorted(set(value) - set(known))
    if unknown:
        raise ParameterError(prefix + unknown[0], value[unknown[0]],
                             f"no such field (known fields: {', '.join(known)})")
    return value
