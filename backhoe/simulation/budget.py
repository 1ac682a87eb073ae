"""How big a closed-loop run is, known before it starts: its steps, its recorded samples, its memory.

A run of ``n_steps`` RK4 steps over a reference of span ``T`` s takes
time linear in ``n_steps x trajectories`` (four dynamics stages per step)
and holds two things that grow with it:

* the reference on the grid of half steps (q, v, a, the soil factor and the
  times: ``2 n_steps + 1`` points), and
* the recorded series (q, v, a, tau, the command, the soil force, the work,
  then the energies and the cylinder forces of the result): these *are* the
  result, so they cannot be streamed away.

Rules (checked by :func:`check_run_size` before anything is allocated):

* at least :data:`MIN_STEPS` steps: a step longer than a tenth of the
  reference cannot follow it at all;
* at most :data:`MAX_STEPS` steps (about 2 min per trajectory with
  Pinocchio, 9 min with Lagrange-Euler on the reference machine): beyond
  that a run is refused up front with its step count and the dt that fits.
  A reference whose time column is in milliseconds (a 13 s cycle read as
  3.6 h) is the usual way to get there;
* at most :data:`MEMORY_BUDGET_BYTES` of estimated memory
  (:meth:`RunSize.bytes`): beyond that the run is refused with the
  estimate, and the options that reduce it (``record_every``, ``dt``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from backhoe.exceptions import StateError

MIN_STEPS = 10
MAX_STEPS = 1_000_000
MEMORY_BUDGET_BYTES = 1_000_000_000
_FLOAT = 8  # bytes
# Arrays of one half step of the reference grid, per joint (q, v, a) and per point (soil factor, time);
# evaluating them takes about as much again in temporaries
_GRID_COPIES = 2
# The recorder's series per joint (q, v, a, tau, command) and per sample (force x 3, work); the result
# reshapes them (a copy) and adds energies (2) and cylinder forces (3)
_SERIES_PER_JOINT, _SERIES_PER_SAMPLE, _RESULT_PER_SAMPLE = 5, 4, 5


@dataclass(frozen=True)
class RunSize:
    """What a run will hold: steps, recorded samples, trajectories side by side, joints."""

    n_steps: int
    n_records: int
    n_trajectories: int
    nq: int

    def bytes(self, extra_per_record: float = 0.0) -> float:
        """Estimated peak memory of the run's arrays, bytes; ``extra_per_record`` what a caller adds per
        recorded sample and trajectory (a report's rows)."""
        grid = (2 * self.n_steps + 1) * (3 * self.nq + 2) * _FLOAT * _GRID_COPIES
        series = _SERIES_PER_JOINT * self.nq + _SERIES_PER_SAMPLE
        per_record = (2 * series + _RESULT_PER_SAMPLE) * _FLOAT + extra_per_record
        return grid + self.n_records * self.n_trajectories * per_record


def step_count(span: float, dt: float) -> float:
    """RK4 steps of dt s over a span of s: ``ceil(span / dt)``, at least 1; a float (inf where it overflows)."""
    ratio = span / dt
    return max(1.0, float(math.ceil(ratio - 1e-9))) if math.isfinite(ratio) else math.inf


def check_steps(span: float, dt: float) -> int:
    """The step count of dt over span; StateError naming dt unless it is from MIN_STEPS to MAX_STEPS."""
    n = step_count(span, dt)
    count = f"{n:,.0f}" if n < 1e12 else f"{n:.3g}"
    if n < MIN_STEPS:
        raise StateError("dt", f"{dt!r} s ({count} step{'s' if n != 1 else ''} over the reference's {span:.4g} s)",
                         f"at least {MIN_STEPS} steps: dt <= {span / MIN_STEPS:.4g} s")
    if n > MAX_STEPS:
        raise StateError("dt", f"{dt!r} s ({count} RK4 steps over the reference's {span:.4g} s)",
                         f"at most {MAX_STEPS:,} steps per run: dt >= {span / MAX_STEPS:.4g} s (is the "
                         "reference's time column in seconds?)")
    return int(n)


def check_memory(size: RunSize, every: int, extra_per_record: float = 0.0,
                 budget: float = MEMORY_BUDGET_BYTES) -> None:
    """StateError naming record_every when the run's estimated memory exceeds ``budget`` bytes, with the
    estimate and the recording interval that would fit."""
    needed = size.bytes(extra_per_record)
    if needed <= budget:
        return
    grid = RunSize(size.n_steps, 0, 0, size.nq).bytes()
    per_record = (size.bytes(extra_per_record) - grid) / max(size.n_records, 1)
    room = budget - grid
    fits = "" if room <= 0 else f"record_every >= {math.ceil(every * size.n_records * per_record / room)} steps, or "
    raise StateError("record_every", f"{every} ({size.n_records:,} recorded samples x {size.n_trajectories} "
                     f"trajector{'ies' if size.n_trajectories != 1 else 'y'} and {size.n_steps:,} steps: about "
                     f"{needed / 1e9:.3g} GB)", f"a run within {budget / 1e9:g} GB: {fits}a larger dt")
