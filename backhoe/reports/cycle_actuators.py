"""The cylinders along the digging cycle (``backhoe cycle`` on a model with actuators).

Cylinder forces by virtual work on the first method's torques of the cycle,
the pressure on the loaded side against the working pressure, the matching
CSV columns and the panels of the cycle plot.  Nothing here recomputes the
cycle: it reads a :class:`backhoe.reports.cycle_eval.CycleResult`.

CSV columns, appended after the torques (SI):

* ``F_<cylinder>``: cylinder force, N (> 0 pushes);
* ``p_head_<cylinder>``, ``p_rod_<cylinder>``: head and rod pressures, Pa,
  only for cylinders declared with a bore.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from backhoe.actuation import hydraulics
from backhoe.actuation.cylinders import linkage, pressure_findings, stroke_findings
from backhoe.actuation.virtual_work import forces_from_torques
from backhoe.exceptions import ActuatorPoseError
from backhoe.model.actuators import CYLINDER_NAMES
from backhoe.model.linkage import lengths_and_moment_arms


@dataclass
class CycleActuators:
    """Forces (T, 3) N; per cylinder (head, rod) pressures (T,) Pa or None, working pressure Pa or None."""

    method: str
    forces: np.ndarray
    pressures: dict
    working_pressure: dict
    findings: list
    breakout_forces: np.ndarray | None = None  # (3,) N at the breakout instant, between two samples
    breakout_time: float = 0.0

    @property
    def loaded_pressure_ratio(self) -> dict:
        """Per cylinder with a bore: the larger of p_head, p_rod over the working pressure, (T,)."""
        return {n: np.maximum(*self.pressures[n]) / self.working_pressure[n]
                for n in CYLINDER_NAMES if self.pressures[n] is not None}


def cycle_actuators(model, result):
    """The cylinders along a cycle result: CycleActuators; None when the model declares no actuators;
    the error's text (str) when the linkage cannot take some pose of the cycle (the torques still stand)."""
    if model.actuators is None:
        return None
    geometry, actuators = linkage(model)
    method = result.methods[0]
    try:
        arms = lengths_and_moment_arms(geometry, actuators, result.q, model.joint_names)[1]
        forces = forces_from_torques(result.tau[method], arms, geometry.joint_index)
        breakout = getattr(result, "breakout", None)
        at_breakout = None if breakout is None else forces_from_torques(
            breakout["tau"][method], lengths_and_moment_arms(geometry, actuators, breakout["q"])[1],
            geometry.joint_index)
    except ActuatorPoseError as exc:
        return str(exc)
    pressures = cylinder_pressures(actuators, forces)
    working = {n: actuators.cylinders[n].working_pressure for n in CYLINDER_NAMES}
    findings = stroke_findings(model, result.q) + pressure_findings(model, forces)
    return CycleActuators(method, forces, pressures, working, findings, at_breakout,
                          0.0 if breakout is None else float(breakout["time_s"]))


def cylinder_pressures(actuators, forces) -> dict:
    """Per cylinder (head, rod) pressures, Pa, of forces (T, 3) N; None for a cylinder without a bore."""
    return {n: hydraulics.pressures(actuators.cylinders[n], forces[:, k]) for k, n in enumerate(CYLINDER_NAMES)}


def cylinder_csv_columns(forces, pressures) -> tuple:
    """(header, values (T, k)): ``F_<cylinder>``, then ``p_head_<cylinder>``, ``p_rod_<cylinder>`` per bore.

    The one naming of cylinder columns (``cycle`` and ``simulate``).
    """
    header = [f"F_{n}" for n in CYLINDER_NAMES]
    values = [forces]
    for n in CYLINDER_NAMES:
        if pressures[n] is not None:
            header += [f"p_head_{n}", f"p_rod_{n}"]
            values.append(np.column_stack(pressures[n]))
    return header, np.column_stack(values)


def csv_columns(act: CycleActuators) -> tuple:
    """(header, values (T, k)) of the actuator columns."""
    return cylinder_csv_columns(act.forces, act.pressures)


def extend_rows(rows: list, act) -> list:
    """The cycle's CSV rows with the actuator columns appended (unchanged without them)."""
    if not isinstance(act, CycleActuators):
        return rows
    header, values = csv_columns(act)
    return [rows[0] + header] + [row + [float(x) for x in extra] for row, extra in zip(rows[1:], values)]


def summary(act, time) -> dict | None:
    """JSON: per cylinder the peak force (signed; over the samples and the breakout instant) and the peak
    loaded pressure over the working pressure (over the samples), with times."""
    if not isinstance(act, CycleActuators):
        return None if act is None else {"error": act}
    return _summary_of(act, time)


def _summary_of(act: CycleActuators, time) -> dict[str, Any]:
    ratio = act.loaded_pressure_ratio
    cylinders: dict[str, dict[str, float]] = {}
    out = {"method": act.method, "findings": act.findings, "cylinders": cylinders}
    for k, n in enumerate(CYLINDER_NAMES):
        forces, times = act.forces[:, k], np.asarray(time, dtype=float)
        if act.breakout_forces is not None:
            forces, times = np.append(forces, act.breakout_forces[k]), np.append(times, act.breakout_time)
        i = int(np.argmax(np.abs(forces)))
        entry = {"peak_force_N": float(forces[i]), "peak_force_time_s": float(times[i]),
                 "working_pressure_Pa": act.working_pressure[n]}
        if n in ratio:
            j = int(np.argmax(ratio[n]))
            entry.update(peak_pressure_over_working=float(ratio[n][j]), peak_pressure_time_s=float(time[j]))
        cylinders[n] = entry
    return out


def table_text(act, time) -> str:
    """Lines for the cycle's table: peak forces and pressures."""
    if not isinstance(act, CycleActuators):
        return "" if act is None else f"\nnote: cylinders not evaluated along the cycle: {act}\n"
    data = _summary_of(act, time)["cylinders"]
    lines = [f"\ncylinders (virtual work on {act.method}): peak force, peak loaded-side pressure / working pressure"]
    for n, e in data.items():
        pressure = (f"{e['peak_pressure_over_working']:.2f} of {e['working_pressure_Pa'] / 1e5:g} bar at "
                    f"{e['peak_pressure_time_s']:.2f} s" if "peak_pressure_over_working" in e else "no bore declared")
        lines.append(f"  {n}: {e['peak_force_N'] / 1e3:.2f} kN at {e['peak_force_time_s']:.2f} s; {pressure}")
    lines += [f"note: {line}" for line in act.findings]
    return "\n".join(lines) + "\n"


def plottable(act) -> CycleActuators | None:
    """What the cycle plot draws: the cylinders, or nothing."""
    return act if isinstance(act, CycleActuators) else None


def draw_cylinder_panels(fig, grid, first_row: int, share, time, act: CycleActuators) -> list:
    """Two left-column panels of the cycle plot: cylinder forces, and pressure over working pressure."""
    colors = {"boom": "#1f78b4", "arm": "#33a02c", "bucket": "#e31a1c"}
    force_ax = fig.add_subplot(grid[first_row, 0], sharex=share)
    for k, n in enumerate(CYLINDER_NAMES):
        force_ax.plot(time, act.forces[:, k] / 1e3, color=colors[n], lw=1.6, label=f"{n} cylinder")
    force_ax.axhline(0.0, color="#999999", lw=0.6)
    force_ax.set_ylabel("cylinder force\n[kN] (> 0 pushes)")
    force_ax.legend(loc="lower left", fontsize=8, ncol=3, framealpha=0.9)
    ratio_ax = fig.add_subplot(grid[first_row + 1, 0], sharex=share)
    ratios = act.loaded_pressure_ratio
    for n, value in ratios.items():
        ratio_ax.plot(time, value, color=colors[n], lw=1.6, label=f"{n}")
    ratio_ax.axhline(1.0, color="#b30000", lw=1.0, ls="--", label="working pressure")
    ratio_ax.set_ylabel("loaded-side pressure /\nworking pressure")
    ratio_ax.set_ylim(0.0, max(1.1, 1.05 * max((float(np.max(v)) for v in ratios.values()), default=1.0)))
    if ratios:
        ratio_ax.legend(loc="upper left", fontsize=8, ncol=4, framealpha=0.9)
    else:
        ratio_ax.text(0.5, 0.5, "no bores declared: forces only", transform=ratio_ax.transAxes, ha="center",
                      va="center", fontsize=9, color="#555555")
    return [force_ax, ratio_ax]
