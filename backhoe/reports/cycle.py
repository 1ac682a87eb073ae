"""The ``backhoe cycle`` report: table, JSON, the CSV time series and the plot.

The computations are in :mod:`backhoe.reports.cycle_eval` (and the soil
profile in :mod:`backhoe.motion.cycle`); this module only lays them out,
with the CSV and PNG as the report's files.

The CSV time series
-------------------
One row per time sample, columns:

``t``
    time, s (0 = the arm starts moving; the breakout is at 7.54 s).
``q_<joint>``, ``v_<joint>``, ``a_<joint>``
    joint angle (rad), velocity (rad/s), acceleration (rad/s²), one column
    per joint in chain order (swing, boom, arm, bucket).
``Fx``, ``Fy``, ``Fz``
    soil force acting on the bucket at the teeth, world frame, N.
``tau_<method>_<joint>``
    joint torque by each method (in the order of the methods), N·m.

On a model with actuators, the cylinder columns follow
(:mod:`backhoe.reports.cycle_actuators`).
"""

from __future__ import annotations

import math

import numpy as np

from backhoe.fileio import OutputFile
from backhoe.progress import Progress
from backhoe.reports import cycle_actuators
from backhoe.reports.cycle_eval import CycleResult, evaluate_cycle, peak_torques
from backhoe.reports.plot import cycle_figure_png
from backhoe.reports.report import Report, table, to_csv


def csv_header(joint_names, methods) -> list:
    """The CSV columns (see the module docstring)."""
    return (["t"] + [f"{x}_{j}" for x in ("q", "v", "a") for j in joint_names] + ["Fx", "Fy", "Fz"]
            + [f"tau_{m}_{j}" for m in methods for j in joint_names])


def csv_rows(result: CycleResult) -> list:
    """Header and one row per sample."""
    columns = np.column_stack([result.time, result.q, result.v, result.a, result.force]
                              + [result.tau[m] for m in result.methods])
    return [csv_header(result.joint_names, result.methods)] + [[float(x) for x in row] for row in columns]


def _files(result: CycleResult, chain, rows, plot, csv_path, actuators=None) -> dict:
    """The files asked for: "csv" and "plot" -> OutputFile."""
    files = {}
    if csv_path is not None:
        files["csv"] = OutputFile(str(csv_path), to_csv(rows))
    if plot is not None:
        files["plot"] = OutputFile(str(plot), cycle_figure_png(result, chain, actuators=actuators))
    return files


def _data(model, result: CycleResult, peaks, violations, rows, files) -> dict:
    joints, profile = list(result.joint_names), result.soil
    load = profile.load
    return {
        "model": model.name, "source": model.chain.source, "cycle": result.cycle.name,
        "joints": joints, "methods": list(result.methods), "samples": len(result.time),
        "duration_s": float(result.time[-1] - result.time[0]),
        "breakout_time_s": result.breakout_time,
        "trajectory": {
            "start_q": result.q[0], "end_q": result.q[-1],
            "joint_motion_s": {j: [p.start, p.end] for j, p in zip(joints, result.cycle.trajectory.paths)},
            "limit_violations": [{"joint": j, "limit": side, "limit_rad": lim, "reached_rad": val,
                                  "excess_rad": exc} for j, side, lim, val, exc in violations]},
        "soil": {"resistive_force_N": load.resistive_force,
                 "digging_angle_deg": math.degrees(load.digging_angle), "eta_rad": load.eta,
                 "ground_z_m": profile.ground_z, "contact_start_s": profile.contact_start,
                 "contact_end_s": profile.contact_end},
        "peak_torque": peaks,
        "breakout": {**result.breakout,
                     "published_tau": {"lagrange_euler": [None] + list(result.published_tau.values())}},
        "pairs": result.pairs, "max_abs_diff": result.max_abs_diff, "max_rel_diff": result.max_rel_diff,
        "csv_columns": rows[0], "files": files,
    }


def _header_text(model, result: CycleResult) -> str:
    profile = result.soil
    load = profile.load
    return (f"model {model.name} ({model.chain.source}): {result.cycle_title}\n"
            f"{len(result.time)} samples over {result.time[-1] - result.time[0]:.2f} s, breakout at "
            f"t = {result.breakout_time:g} s; methods {', '.join(result.methods)}\n"
            f"soil load: Fr = {load.resistive_force:g} N at breakout, rho = "
            f"{math.degrees(load.digging_angle):.2f} deg, eta = {load.eta:g} rad; teeth below ground "
            f"(z < {profile.ground_z:g} m) from {profile.contact_start:.3f} s to {profile.contact_end:.3f} s\n\n")


def _breakout_text(result: CycleResult) -> str:
    breakout, methods = result.breakout, list(result.methods)
    text = (f"\nat the breakout, t = {result.breakout_time:g} s: Table I's state, angles as given (the cycle "
            f"passes through it, angles modulo 2π, to {breakout['max_state_diff']:.1e}) [N·m]\n")
    published = ["", *(f"{x:g}" for x in result.published_tau.values())]
    text += table(["joint", "q [rad]", "v [rad/s]", "a [rad/s²]"] + methods + ["paper L-E"],
                  [[j, f"{breakout['q'][i]:.4f}", f"{breakout['v'][i]:.4f}", f"{breakout['a'][i]:.4f}"]
                   + [f"{breakout['tau'][m][i]:.1f}" for m in methods] + [published[i]]
                   for i, j in enumerate(result.joint_names)])
    return text + (f"soil force {np.round(breakout['force_world_N'], 1).tolist()} N; its power on the "
                   f"moving teeth {breakout['soil_power_W']:.0f} W\n")


def _text(model, result: CycleResult, peaks, violations) -> str:
    methods = list(result.methods)
    text = _header_text(model, result)
    text += f"peak torque over the {len(result.time)} samples and the breakout instant [N·m] (at time [s])\n"
    text += table(["joint"] + methods,
                  [[j] + [f"{peaks[m][j]['tau_Nm']:.1f} ({peaks[m][j]['time_s']:.2f})" for m in methods]
                   for j in result.joint_names])
    text += _breakout_text(result)
    for j, side, lim, val, exc in violations:
        text += f"note: {j} reaches {val:.4f} rad, beyond its {side} limit {lim:g} rad by {exc:.3f} rad\n"
    if result.pairs:
        worst_pair = max(result.pairs.items(), key=lambda item: item[1]["rel"])[0]
        text += (f"\nlargest disagreement between methods over the cycle: max rel diff "
                 f"{result.max_rel_diff:.3e} ({worst_pair}; relative to the largest |tau| of the pair over the "
                 f"cycle), max abs diff {result.max_abs_diff:.3e} N·m\n")
    else:
        text += "\none method: no disagreement to measure\n"
    return text


def cycle_report(model, methods, samples: int, plot=None, csv_path=None, progress=None) -> Report:
    """The ``backhoe cycle`` report; its files are the CSV for ``csv_path`` and the PNG for ``plot`` if given.

    The caller checks those paths before (the evaluation takes a while) and
    writes the files after (:func:`backhoe.fileio.write_outputs`).
    ``progress`` defaults to a :class:`backhoe.progress.Progress` line on
    stderr (terminals only).
    """
    result = evaluate_cycle(model, methods, samples, progress=Progress() if progress is None else progress)
    peaks = peak_torques(result)
    cylinders = cycle_actuators.cycle_actuators(model, result)  # None without actuators
    rows = cycle_actuators.extend_rows(csv_rows(result), cylinders)
    limits = [None if j.limits is None else (j.limits.lower, j.limits.upper) for j in model.chain.joints]
    violations = result.cycle.trajectory.limit_violations(limits)
    files = _files(result, model.chain, rows, plot, csv_path, cycle_actuators.plottable(cylinders))
    data = _data(model, result, peaks, violations, rows, {key: file.path for key, file in files.items()})
    data["cylinders"] = cycle_actuators.summary(cylinders, result.time)
    text = _text(model, result, peaks, violations) + cycle_actuators.table_text(cylinders, result.time)
    return Report(data, text, rows, files=tuple(files.values()))
