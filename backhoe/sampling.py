"""Seeded random states of a chain, the same whatever the batches they are drawn in.

States are numbered 0, 1, 2, ...  and grouped in fixed blocks of
:data:`BLOCK` states.  Block ``b`` draws from its own generator,
``numpy.random.default_rng(SeedSequence(seed).spawn(b + 1)[b])``, always the
whole block in a fixed order (q, v, a, then the tip-force parameters), and
keeps the rows asked for.  So state ``k`` depends only on ``seed`` and ``k``:
``random_states(model, 10, seed)`` is the first ten rows of
``random_states(model, 1000, seed)``, and a run that evaluates a million
states chunk by chunk sees exactly the states of a run that draws them at
once.

What is drawn (uniform unless said):

* q within the joint limits; where a joint has none, or they are degenerate
  (lower >= upper, as export tools write them), in [-pi, pi] rad instead,
  with a warning for the degenerate case (:func:`sample_ranges` says which);
* v within +-1 rad/s, or +- the joint's velocity limit where one is set;
* a within +-2 rad/s²;
* the tip force: on the backhoe a soil load (docs/DESIGN.md) with Fr in
  [0, 10 kN], rho in [0, pi/2] rad and eta in [0, 0.3] rad; on other chains
  a normal random force of 1 kN scale per component.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from backhoe.exceptions import BackhoeError
from backhoe.soil import forward_axis, resolved_force

BLOCK = 4096  # states per generator block
ACCELERATION_RANGE = 2.0  # rad/s², +-
DEFAULT_SPEED = 1.0  # rad/s, +-, where a joint has no velocity limit
FULL_TURN = (-math.pi, math.pi)  # rad, where a joint has no usable position limits
MAX_SOIL_FORCE = 1e4  # N
MAX_ETA = 0.3  # rad
RANDOM_FORCE_SCALE = 1e3  # N, other chains


@dataclass(frozen=True)
class SampleRanges:
    """Where each joint's q and v are drawn.

    Attributes
    ----------
    lower, upper : ndarray, shape (nq,)
        q range per joint, rad.
    speed : ndarray, shape (nq,)
        v is drawn in [-speed, speed], rad/s.
    q_source : tuple of str
        Per joint, where the q range comes from: ``"limits"``, ``"no limits"``
        or ``"degenerate limits [lo, hi]"``.
    warnings : tuple of str
        One line per joint whose limits could not be used.
    """

    lower: np.ndarray
    upper: np.ndarray
    speed: np.ndarray
    q_source: tuple
    warnings: tuple

    def as_data(self, joint_names) -> dict:
        """joint -> {"q_rad": [lo, hi], "q_from": ..., "v_rad_s": [-s, s], "a_rad_s2": [-2, 2]}."""
        return {name: {"q_rad": [float(lo), float(hi)], "q_from": source,
                       "v_rad_s": [-float(s), float(s)],
                       "a_rad_s2": [-ACCELERATION_RANGE, ACCELERATION_RANGE]}
                for name, lo, hi, s, source in zip(joint_names, self.lower, self.upper, self.speed,
                                                   self.q_source)}


def sample_ranges(chain) -> SampleRanges:
    """The ranges random states of ``chain`` are drawn in (see the module docstring)."""
    lower, upper, speed, sources, warnings = [], [], [], [], []
    for joint in chain.joints:
        limits = joint.limits
        if limits is None:
            low, high, source = *FULL_TURN, "no limits"
        elif not limits.lower < limits.upper:
            low, high = FULL_TURN
            source = f"degenerate limits [{limits.lower:g}, {limits.upper:g}]"
            warnings.append(f"joint {joint.name!r} has degenerate limits [{limits.lower:g}, {limits.upper:g}] rad "
                            f"(expected lower < upper); random states use [{low:g}, {high:g}] rad for it")
        else:
            low, high, source = limits.lower, limits.upper, "limits"
        lower.append(low)
        upper.append(high)
        sources.append(source)
        speed.append(DEFAULT_SPEED if limits is None or not limits.velocity > 0 else limits.velocity)
    return SampleRanges(np.array(lower, dtype=float), np.array(upper, dtype=float),
                        np.array(speed, dtype=float), tuple(sources), tuple(warnings))


def _check_seed(seed) -> int:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise BackhoeError(f"seed: got {seed!r}, expected a whole number >= 0")
    return int(seed)


def _block(model, ranges: SampleRanges, seed: int, index: int):
    """q, v, a (BLOCK, nq) and tip forces (BLOCK, 3) of block ``index``.

    Always drawn and computed whole, in this order, so that a state's values
    do not depend on which of the block's rows are asked for.
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    nq = model.nq
    q = rng.uniform(ranges.lower, ranges.upper, (BLOCK, nq))
    v = rng.uniform(-1.0, 1.0, (BLOCK, nq)) * ranges.speed
    a = rng.uniform(-ACCELERATION_RANGE, ACCELERATION_RANGE, (BLOCK, nq))
    if model.chain.is_backhoe:
        forces = resolved_force(forward_axis(model.chain, q), rng.uniform(0.0, MAX_SOIL_FORCE, BLOCK),
                                rng.uniform(0.0, math.pi / 2, BLOCK), rng.uniform(0.0, MAX_ETA, BLOCK))
    else:
        forces = RANDOM_FORCE_SCALE * rng.normal(size=(BLOCK, 3))
    return q, v, a, forces


def random_states(model, samples: int, seed: int, swing_at_rest: bool = False, first: int = 0,
                  ranges: SampleRanges | None = None):
    """States ``first`` to ``first + samples - 1`` of the seeded sequence.

    Parameters
    ----------
    model : Model
    samples : int
        Number of states, >= 0.
    seed : int
        >= 0.
    swing_at_rest : bool
        Set v and a of the first joint to 0 (the paper's closed form has no swing).
    first : int
        Index of the first state (a multiple of :data:`BLOCK` avoids drawing
        rows that are not returned).
    ranges : SampleRanges, optional
        Default :func:`sample_ranges` of the model's chain.

    Returns
    -------
    q, v, a : ndarray, shape (samples, nq)
        rad, rad/s, rad/s².
    forces : ndarray, shape (samples, 3)
        World force on the tip frame, N.
    """
    seed = _check_seed(seed)
    if int(samples) != samples or samples < 0 or int(first) != first or first < 0:
        raise BackhoeError(f"random states: got samples {samples!r} from {first!r}, expected whole numbers >= 0")
    ranges = sample_ranges(model.chain) if ranges is None else ranges
    stop = first + samples
    parts = []
    for index in range(first // BLOCK, -(-stop // BLOCK)):
        rows = slice(max(first - index * BLOCK, 0), min(stop - index * BLOCK, BLOCK))
        parts.append([x[rows] for x in _block(model, ranges, seed, index)])
    if not parts:
        parts = [[np.empty((0, model.nq))] * 3 + [np.empty((0, 3))]]
    q, v, a, forces = (np.concatenate([p[k] for p in parts]) for k in range(4))
    if swing_at_rest:
        v[:, 0] = a[:, 0] = 0.0
    return q, v, a, forces
