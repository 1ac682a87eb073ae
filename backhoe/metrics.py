"""How far apart two implementations are: discrepancy metrics over a sample of states.

For one quantity (tau, M, ...) and one pair of methods with results x, y over
a sample of states, on the joints both methods evaluate::

    abs       = max |x - y|                      over every state and entry
    magnitude = max(max |x|, max |y|)            over the same
    scale     = max(magnitude, UNIT_FLOOR * largest magnitude of any quantity
                    of the same unit (N·m or kg·m²) in the sample)
    rel       = abs / scale                      (0 when abs = scale = 0)

The scale is the quantity's own size over the whole sample, so a quantity
that is small at some states is not blown up there by round-off; it never
vanishes for a quantity that is identically zero (a massless last link's
velocity term is round-off against 0), which is then compared in absolute
terms against a thousandth of the sample's torques.  :data:`RULE` states this
in words for reports.

Every figure is a maximum, so a sample reduced chunk by chunk
(:class:`DiscrepancyTally`) gives exactly the figures of the whole sample at
once, whatever the chunks.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from backhoe import dynamics
from backhoe.exceptions import BackhoeError

UNIT_FLOOR = 1e-3
RULE = (f"rel = max|x - y| / scale over every state and compared joint; scale = the larger of max(|x|, |y|) "
        f"over the sample and {UNIT_FLOOR:g} x the largest value of any quantity of the same unit in the sample")


def evaluated_joints(method: str, model) -> np.ndarray:
    """Indices of the joints a method evaluates (``paper`` leaves out the swing)."""
    return np.array([model.joint_names.index(n) for n in dynamics.evaluated_joints(method, model)])


def pair_name(a: str, b: str) -> str:
    return f"{a} vs {b}"


def _larger(current: float, new: float) -> float:
    """max that keeps a NaN (Python's max would drop it depending on the order)."""
    return new if (new > current or math.isnan(new)) else current


def _joint_maxima(x: np.ndarray, batch_ndim: int) -> np.ndarray:
    """max |x| over the batch axes, one value per entry: shape (nq,) or (nq, nq)."""
    flat = np.abs(np.asarray(x, dtype=float).reshape((-1,) + np.shape(x)[batch_ndim:]))
    return flat.max(axis=0) if flat.shape[0] else np.zeros(flat.shape[1:])


def _on(entries: np.ndarray, joints: np.ndarray) -> float:
    """The largest of the per-entry maxima on the joints ``joints`` (every joint axis restricted)."""
    restricted = entries[np.ix_(*([joints] * entries.ndim))]
    return float(restricted.max()) if restricted.size else 0.0


def relative(abs_diff: float, scale: float) -> float:
    """abs_diff / scale; 0 when both are 0."""
    if abs_diff == 0.0 and scale == 0.0:
        return 0.0
    return abs_diff / scale if scale > 0.0 else math.inf


def max_relative_difference(x, y) -> float:
    """max |x - y| / max(max |x|, max |y|) over every entry of two arrays of one shape; 0 when both are 0.

    :func:`relative` with the arrays' own scale (no unit floor): e.g. the
    cylinder forces of two formulations at the same states.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    scale = max(float(np.max(np.abs(x), initial=0.0)), float(np.max(np.abs(y), initial=0.0)))
    return relative(float(np.max(np.abs(x - y), initial=0.0)), scale)


class DiscrepancyTally:
    """Running maxima of every pair's difference and magnitude, per quantity.

    Parameters
    ----------
    model : Model
    methods : sequence of str
    units : dict
        quantity name -> unit (quantities of one unit share the floor of the scale).
    batch_ndim : int
        Leading batch axes of the results given to :meth:`add`.
    """

    def __init__(self, model, methods, units: dict, batch_ndim: int = 1):
        self.methods, self.units, self.batch_ndim = tuple(methods), dict(units), batch_ndim
        self.pairs = list(itertools.combinations(self.methods, 2))
        self._joints = {m: evaluated_joints(m, model) for m in self.methods}
        self._common = {(a, b): np.intersect1d(self._joints[a], self._joints[b]) for a, b in self.pairs}
        self._abs = {(k, p): 0.0 for k in self.units for p in self.pairs}
        self._magnitude = {(k, p): 0.0 for k in self.units for p in self.pairs}
        self.states = 0

    def add(self, results: dict) -> None:
        """Fold in one chunk: ``results[quantity][method]`` arrays with the same states."""
        for quantity in self.units:
            per_method = results[quantity]
            magnitude = {m: _joint_maxima(per_method[m], self.batch_ndim) for m in self.methods}
            for m in self.methods:
                if not math.isfinite(_on(magnitude[m], self._joints[m])):
                    raise BackhoeError(f"method {m} gave non-finite {quantity} values; expected finite numbers")
            for a, b in self.pairs:
                common, key = self._common[(a, b)], (quantity, (a, b))
                diff = _joint_maxima(per_method[a] - per_method[b], self.batch_ndim)
                self._abs[key] = _larger(self._abs[key], _on(diff, common))
                self._magnitude[key] = _larger(self._magnitude[key],
                                               max(_on(magnitude[a], common), _on(magnitude[b], common)))
        first = next(iter(results.values()))
        self.states += int(np.prod(np.shape(first[self.methods[0]])[:self.batch_ndim]))

    def summary(self) -> dict:
        """quantity -> 'a vs b' -> {"abs", "magnitude", "scale", "rel"} (see the module docstring)."""
        unit_size: dict[str, float] = {}
        for (quantity, _), value in self._magnitude.items():
            unit = self.units[quantity]
            unit_size[unit] = _larger(unit_size.get(unit, 0.0), value)
        out: dict[str, dict[str, dict[str, float]]] = {}
        for quantity, unit in self.units.items():
            out[quantity] = {}
            for a, b in self.pairs:
                abs_diff, magnitude = self._abs[(quantity, (a, b))], self._magnitude[(quantity, (a, b))]
                scale = max(magnitude, UNIT_FLOOR * unit_size[unit])
                out[quantity][pair_name(a, b)] = {"abs": abs_diff, "magnitude": magnitude, "scale": scale,
                                                  "rel": relative(abs_diff, scale)}
        return out


def pairwise(results: dict, batch_ndim: int, model, quantity: str = "tau") -> dict:
    """'a vs b' -> {'abs': ..., 'rel': ...} for every pair of methods in ``results`` (one quantity).

    ``results`` maps method -> array with ``batch_ndim`` leading batch axes
    (0 for one state); a pair is compared on the joints both methods
    evaluate on ``model``, by the rule of the module docstring.
    """
    tally = DiscrepancyTally(model, tuple(results), {quantity: "unit"}, batch_ndim)
    tally.add({quantity: results})
    return {pair: {"abs": p["abs"], "rel": p["rel"]} for pair, p in tally.summary()[quantity].items()}
