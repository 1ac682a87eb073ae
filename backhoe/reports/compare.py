"""``backhoe compare``: the torques of every method at one state, side by side.

Their differences are measured by :func:`backhoe.metrics.pairwise`.
"""

from __future__ import annotations

import numpy as np

from backhoe import api, dynamics
from backhoe.metrics import pairwise
from backhoe.reports.report import Report, table
from backhoe.soil import soil_force_at


def default_methods(model) -> tuple:
    """Every available method that can evaluate the model."""
    return tuple(m for m in dynamics.available_methods() if dynamics.supports(m, model))


def _motion(values, unit: str) -> str:
    return ", ".join(f"{name} = {value:g} {unit}" for name, value in values if value != 0.0)


def methods_holding_joints_at_rest(model, methods, v, a) -> dict:
    """method -> why it cannot give the torques of this state, for the methods that cannot.

    A method that leaves joints out (``paper``: the swing, it has no swing
    equation) takes them at rest, whatever ``v`` and ``a`` say; where one of
    them moves, its torques on every joint are those of another motion.
    """
    out = {}
    for method in methods:
        evaluated = dynamics.evaluated_joints(method, model)
        left_out = [(k, n) for k, n in enumerate(model.joint_names) if n not in evaluated]
        moving = _motion([(f"v_{n}", float(v[k])) for k, n in left_out], "rad/s")
        accelerating = _motion([(f"a_{n}", float(a[k])) for k, n in left_out], "rad/s²")
        if moving or accelerating:
            names = ", ".join(n for _, n in left_out)
            given = "; ".join(x for x in (moving, accelerating) if x)
            out[method] = f"{method} leaves out the {names} and takes it at rest, but the state has {given}"
    return out


def _load_data(load, force):
    if load is None:
        return None
    return {"resistive_force_N": load.resistive_force,
            "digging_angle_deg": float(np.degrees(load.digging_angle)), "eta_rad": load.eta,
            "tangential_N": load.tangential, "normal_N": load.normal,
            "force_world_N": force.tolist()}


def compare_report(model, q, v, a, methods, load, state_label: str = "given"):
    """Torques of each method at one state, with their pairwise differences."""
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
