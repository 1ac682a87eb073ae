"""``backhoe check``: every quantity of every method on seeded random states.

The states (:mod:`backhoe.sampling`) are evaluated ``chunk`` at a time and
the discrepancy metrics (:mod:`backhoe.metrics`) are reduced as they go, so
memory stays bounded whatever ``--samples`` is.  The chunks are whole
sampling blocks, so every backend call starts on a block boundary: the
result, down to the bytes of the JSON, does not depend on the chunk size
(tests/test_check.py checks it).  The boundary matters: a state's last bit
can depend on where it falls in a call (Newton-Euler and the closed form
work 4096 states at a time, and numpy's vector loops may round an array's
tail differently), and calls that start on block boundaries of 4096 cut
every state's work the same way.

Pinocchio's quantities come from :func:`backhoe.dynamics.pinocchio_.all_quantities`
(one pass per state, the same numbers as its separate functions to
round-off); the other methods go through the public functions of
:mod:`backhoe.api`.
"""

from __future__ import annotations

from backhoe import api
from backhoe.exceptions import BackhoeError
from backhoe.metrics import RULE, DiscrepancyTally
from backhoe.progress import Progress
from backhoe.reports.report import Report, table
from backhoe.sampling import ACCELERATION_RANGE, BLOCK, random_states, sample_ranges

# quantity -> unit; quantities of one unit share the floor of the relative scale
UNITS = {"tau": "N·m", "tau_load": "N·m", "mass_matrix": "kg·m²", "gravity": "N·m", "velocity_term": "N·m"}
QUANTITIES = tuple(UNITS)
# The independent implementations; "paper" joins when asked for.
INDEPENDENT = ("lagrange_euler", "newton_euler", "pinocchio")
CHUNK_ENTRIES = 2 ** 21  # result entries per method and chunk: 65,536 states of the backhoe, ~17 MB


def default_chunk(nq: int) -> int:
    """States per evaluation: whole blocks holding about :data:`CHUNK_ENTRIES` results per method."""
    per_state = 4 * nq + nq * nq  # tau, tau_load, g, h and M
    return max(1, CHUNK_ENTRIES // per_state // BLOCK) * BLOCK


def evaluate_chunk(model, method: str, q, v, a, forces) -> dict:
    """quantity -> result array of one method on states (N, nq) with tip forces (N, 3)."""
    if method == "pinocchio":  # the one backend with a pass that shares the work between quantities
        from backhoe.dynamics.pinocchio_ import all_quantities  # here, not at the top: it imports Pinocchio (slow)
        return all_quantities(model, q, v, a, forces)
    return {"tau": api.inverse_dynamics(model, q, v, a, method=method),
            "tau_load": api.inverse_dynamics(model, q, v, a, method=method, tip_force=forces),
            "mass_matrix": api.mass_matrix(model, q, method=method),
            "gravity": api.gravity(model, q, method=method),
            "velocity_term": api.velocity_term(model, q, v, method=method)}


def check_tally(model, methods, samples: int, seed: int, chunk: int | None = None, progress=None,
                ranges=None) -> DiscrepancyTally:
    """The discrepancy metrics of ``methods`` over ``samples`` seeded random states, chunk by chunk.

    Parameters
    ----------
    chunk : int, optional
        States per evaluation, a positive multiple of :data:`backhoe.sampling.BLOCK`;
        default :func:`default_chunk`.  The result does not depend on it.
    progress : callable, optional
        Receives status text after each chunk (e.g. :class:`backhoe.progress.Progress`).
    ranges : SampleRanges, optional
        Default :func:`backhoe.sampling.sample_ranges` of the model's chain.
    """
    chunk = default_chunk(model.nq) if chunk is None else chunk
    if chunk <= 0 or chunk % BLOCK:
        raise BackhoeError(f"chunk: got {chunk}, expected a positive multiple of {BLOCK} states")
    progress = Progress(enabled=False) if progress is None else progress
    ranges = sample_ranges(model.chain) if ranges is None else ranges
    tally = DiscrepancyTally(model, methods, UNITS)
    for first in range(0, samples, chunk):
        count = min(chunk, samples - first)
        q, v, a, forces = random_states(model, count, seed, swing_at_rest="paper" in methods,
                                        first=first, ranges=ranges)
        per_method = {m: evaluate_chunk(model, m, q, v, a, forces) for m in methods}
        tally.add({k: {m: per_method[m][k] for m in methods} for k in QUANTITIES})
        progress(f"check: {first + count:,}/{samples:,} states ({100 * (first + count) // samples}%)")
    progress.done()
    return tally


def _text(model, methods, samples, seed, rtol, quantities, ranges, worst, failed) -> str:
    text = (f"model {model.name}: {samples} random states (seed {seed}), "
            f"with and without a random tip force, methods {', '.join(methods)}\n")
    text += "joint ranges: " + "; ".join(
        f"{j} q [{r['q_rad'][0]:.4g}, {r['q_rad'][1]:.4g}] rad ({r['q_from']}), v ±{r['v_rad_s'][1]:g} rad/s"
        for j, r in ranges.items()) + f"; a ±{ACCELERATION_RANGE:g} rad/s²\n"
    rows = [[k, pair, p["abs"], p["scale"], p["rel"], "ok" if p["rel"] <= rtol else "FAIL"]
            for k, per in quantities.items() for pair, p in per.items()]
    text += table(["quantity", "pair", "max abs diff", "scale", "rel diff", f"<= {rtol:g}"], rows, "{:.3e}")
    text += f"{RULE}; abs diff and scale in N·m (mass_matrix: kg·m²)\n"
    text += f"{'FAILED' if failed else 'passed'}: largest relative difference {worst:.3e} (rtol {rtol:g})\n"
    return text


def _csv_rows(quantities: dict, rtol: float) -> list:
    header = ["quantity", "pair", "max_abs_diff", "magnitude", "scale", "max_rel_diff", "passed"]
    return [header] + [[k, pair, p["abs"], p["magnitude"], p["scale"], p["rel"], p["rel"] <= rtol]
                       for k, per in quantities.items() for pair, p in per.items()]


def check_report(model, methods, samples: int, seed: int, rtol: float, chunk: int | None = None,
                 progress=None) -> Report:
    """Every quantity of every method on seeded random states; failed when a pair exceeds rtol.

    Warnings (degenerate joint limits: the range used instead) go to
    ``Report.warnings``.
    """
    methods = tuple(methods)
    if len(methods) < 2:
        raise BackhoeError(f"check needs at least two methods, got {', '.join(methods) or 'none'}")
    sampling = sample_ranges(model.chain)
    quantities = check_tally(model, methods, samples, seed, chunk, progress, sampling).summary()
    worst = max(p["rel"] for per in quantities.values() for p in per.values())
    failed = not worst <= rtol
    ranges = sampling.as_data(model.joint_names)
    data = {"model": model.name, "source": model.chain.source, "joints": list(model.joint_names),
            "samples": samples, "seed": seed, "rtol": rtol, "methods": list(methods),
            "ranges": ranges, "units": UNITS, "rule": RULE,
            "quantities": quantities, "max_rel_diff": worst, "passed": not failed}
    text = _text(model, methods, samples, seed, rtol, quantities, ranges, worst, failed)
    return Report(data, text, _csv_rows(quantities, rtol), failed=failed, warnings=sampling.warnings)
