"""Run implementations side by side and measure how far apart they are.

The discrepancy between two results x, y of one quantity over a batch of
states k is the largest *per-state* relative difference::

    rel = max_k  max|x_k - y_k| / max(max|x_k|, max|y_k|, floor)

with ``floor = 1e-9 * max over all states of max|y_k|`` so that a state
whose value is (numerically) zero does not turn round-off into a large
ratio.  ``abs`` is max_k max|x_k - y_k| in the quantity's unit.
"""

from __future__ import annotations

import itertools

import numpy as np

from backhoe import api, dynamics
from backhoe.model.chain import BACKHOE_JOINTS
from backhoe.soil import forward_axis, resolved_force, soil_force_at

QUANTITIES = ("tau", "tau_load", "mass_matrix", "gravity", "velocity_term")
# The independent implementations; "paper" joins when asked for.
INDEPENDENT = ("lagrange_euler", "newton_euler", "pinocchio")


def differences(x: np.ndarray, y: np.ndarray, batch_ndim: int) -> tuple:
    """(max abs diff, max per-state rel diff) of two results with ``batch_ndim`` leading axes."""
    x = np.asarray(x, dtype=float).reshape((-1,) + np.shape(x)[batch_ndim:]) if batch_ndim else np.asarray(x)[None]
    y = np.asarray(y, dtype=float).reshape(x.shape)
    axes = tuple(range(1, x.ndim))
    diff = np.max(np.abs(x - y), axis=axes) if axes else np.abs(x - y)
    scale = np.maximum(np.max(np.abs(x), axis=axes), np.max(np.abs(y), axis=axes)) if axes \
        else np.maximum(np.abs(x), np.abs(y))
    floor = max(1e-9 * float(np.max(scale)), 1e-300)
    return float(np.max(diff)), float(np.max(diff / np.maximum(scale, floor)))


def pair_names(methods) -> list:
    return [f"{a} vs {b}" for a, b in itertools.combinations(methods, 2)]


def evaluated_joints(method: str, model) -> np.ndarray:
    """Indices of the joints a method evaluates (``paper`` leaves out the swing)."""
    return np.array([model.joint_names.index(n) for n in dynamics.evaluated_joints(method, model)])


def _restrict(x: np.ndarray, index: np.ndarray, batch_ndim: int) -> np.ndarray:
    """Keep the joints ``index`` on every joint axis (one for vectors, two for matrices)."""
    for axis in range(batch_ndim, np.ndim(x)):
        x = np.take(x, index, axis=axis)
    return x


def pairwise(results: dict, batch_ndim: int, model) -> dict:
    """'a vs b' -> {'abs': ..., 'rel': ...} for every pair of methods in ``results``.

    A pair is compared on the joints both methods evaluate on ``model``.
    """
    out = {}
    for (name_a, x), (name_b, y) in itertools.combinations(results.items(), 2):
        common = np.intersect1d(evaluated_joints(name_a, model), evaluated_joints(name_b, model))
        x, y = _restrict(x, common, batch_ndim), _restrict(y, common, batch_ndim)
        abs_diff, rel_diff = differences(x, y, batch_ndim)
        out[f"{name_a} vs {name_b}"] = {"abs": abs_diff, "rel": rel_diff}
    return out


def default_methods(model) -> tuple:
    """Every available method that can evaluate the model."""
    return tuple(m for m in dynamics.available_methods() if dynamics.supports(m, model))


def is_backhoe(model) -> bool:
    return model.chain.joint_names == BACKHOE_JOINTS


# --------------------------------------------------------------------------
# Random states for `check`


def random_states(model, samples: int, seed: int, swing_at_rest: bool = False):
    """Seeded q, v, a of shape (samples, nq) and tip forces (samples, 3).

    q is uniform within the joint limits ([-pi, pi] where there are none),
    v uniform within +-1 rad/s (+- the velocity limit where one is set), a
    uniform within +-2 rad/s².  On the backhoe the tip force is a soil load
    (DESIGN.md) with Fr uniform in [0, 10 kN], rho in [0, pi/2] rad and eta in
    [0, 0.3] rad; on other chains a normal random force of 1 kN scale.
    """
    rng = np.random.default_rng(seed)
    lower, upper, vmax = [], [], []
    for joint in model.chain.joints:
        lim = joint.limits
        lower.append(-np.pi if lim is None else lim.lower)
        upper.append(np.pi if lim is None else lim.upper)
        vmax.append(1.0 if lim is None or lim.velocity <= 0 else lim.velocity)
    nq = model.nq
    q = rng.uniform(lower, upper, (samples, nq))
    v = rng.uniform(-1.0, 1.0, (samples, nq)) * np.asarray(vmax)
    a = rng.uniform(-2.0, 2.0, (samples, nq))
    if swing_at_rest:
        v[:, 0] = a[:, 0] = 0.0
    if is_backhoe(model):
        forces = resolved_force(forward_axis(model.chain, q), rng.uniform(0, 1e4, samples),
                                rng.uniform(0, np.pi / 2, samples), rng.uniform(0, 0.3, samples))
    else:
        forces = 1e3 * rng.normal(size=(samples, 3))
    return q, v, a, forces


def evaluate_all(model, methods, q, v, a, forces) -> dict:
    """quantity -> method -> result array, for every quantity of :data:`QUANTITIES`."""
    out = {k: {} for k in QUANTITIES}
    for name in methods:
        out["tau"][name] = api.inverse_dynamics(model, q, v, a, method=name)
        out["tau_load"][name] = api.inverse_dynamics(model, q, v, a, method=name, tip_force=forces)
        out["mass_matrix"][name] = api.mass_matrix(model, q, method=name)
        out["gravity"][name] = api.gravity(model, q, method=name)
        out["velocity_term"][name] = api.velocity_term(model, q, v, method=name)
    return out


# --------------------------------------------------------------------------
# Reports


def _load_data(load, force):
    if load is None:
        return None
    return {"resistive_force_N": load.resistive_force,
            "digging_angle_deg": float(np.degrees(load.digging_angle)), "eta_rad": load.eta,
            "tangential_N": load.tangential, "normal_N": load.normal,
            "force_world_N": force.tolist()}


def compare_report(model, q, v, a, methods, load, state_label: str = "given"):
    """Torques of each method at one state, with their pairwise differences."""
    from backhoe.reports.report import Report, table
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    force = None if load is None else soil_force_at(model.chain, q, load)
    tau = {m: api.inverse_dynamics(model, q, v, a, method=m, tip_force=force) for m in methods}
    pairs = pairwise(tau, batch_ndim=0, model=model)
    max_abs = max((p["abs"] for p in pairs.values()), default=0.0)
    max_rel = max((p["rel"] for p in pairs.values()), default=0.0)
    joints = list(model.joint_names)
    data = {"model": model.name, "source": model.chain.source, "state": state_label,
            "joints": joints, "q": q.tolist(), "v": v.tolist(), "a": a.tolist(),
            "load": _load_data(load, force), "methods": list(methods),
            "tau": {m: t.tolist() for m, t in tau.items()},
            "pairs": pairs, "max_abs_diff": max_abs, "max_rel_diff": max_rel}
    header = ["joint", "q [rad]", "v [rad/s]", "a [rad/s²]"] + [f"{m} [N·m]" for m in methods]
    rows = [[j, q[i], v[i], a[i]] + [float(tau[m][i]) for m in methods] for i, j in enumerate(joints)]
    text = f"model {model.name} ({model.chain.source}), state {state_label}, "
    text += "no soil load\n" if load is None else (
        f"soil load Fr = {load.resistive_force:g} N, rho = {np.degrees(load.digging_angle):g} deg, "
        f"eta = {load.eta:g} rad\n")
    text += table(header, rows, "{:.6f}")
    for name, p in pairs.items():
        text += f"{name}: max abs diff {p['abs']:.3e} N·m, max rel diff {p['rel']:.3e}\n"
    csv_rows = [["joint", "q", "v", "a"] + [f"tau_{m}" for m in methods]] + rows
    return Report(data, text, csv_rows)


def check_report(model, methods, samples: int, seed: int, rtol: float):
    """Every quantity of every method on seeded random states; failed when a pair exceeds rtol."""
    from backhoe.reports.report import Report, table
    if len(methods) < 2:
        from backhoe.exceptions import BackhoeError
        raise BackhoeError(f"check needs at least two methods, got {', '.join(methods) or 'none'}")
    q, v, a, forces = random_states(model, samples, seed, swing_at_rest="paper" in methods)
    results = evaluate_all(model, methods, q, v, a, forces)
    quantities = {k: pairwise(results[k], batch_ndim=1, model=model) for k in QUANTITIES}
    worst = max(p["rel"] for per in quantities.values() for p in per.values())
    failed = not worst <= rtol
    rows = [[k, pair, p["abs"], p["rel"], "ok" if p["rel"] <= rtol else "FAIL"]
            for k, per in quantities.items() for pair, p in per.items()]
    data = {"model": model.name, "source": model.chain.source, "joints": list(model.joint_names),
            "samples": samples, "seed": seed, "rtol": rtol, "methods": list(methods),
            "quantities": quantities, "max_rel_diff": worst, "passed": not failed}
    text = (f"model {model.name}: {samples} random states (seed {seed}), "
            f"with and without a random tip force, methods {', '.join(methods)}\n")
    text += table(["quantity", "pair", "max abs diff", "max rel diff", f"<= {rtol:g}"], rows, "{:.3e}")
    text += f"{'FAILED' if failed else 'passed'}: largest relative difference {worst:.3e} (rtol {rtol:g})\n"
    csv_rows = [["quantity", "pair", "max_abs_diff", "max_rel_diff", "passed"]] + \
        [[r[0], r[1], r[2], r[3], r[4] == "ok"] for r in rows]
    return Report(data, text, csv_rows, failed=failed)
