"""The cylinders along the digging cycle (``backhoe cycle`` on a model with actuators).

Cylinder forces by virtual work on the first method's torques of the cycle,
the pressure on the loaded side against the working pressure, the matching
CSV columns and the panels of the cycle plot.  Nothing here recomputes the
cycle: :class:`CylinderTally` reads its chunks
(:class:`backhoe.reports.cycle_eval.CycleChunk`) as they come, keeps the
peaks (running maxima, over every sample and the breakout instant), the
findings (the first :data:`FINDINGS_SHOWN`, numbered in the whole cycle, and
how many there were) and the series the plot draws (the samples the
cycle's result keeps), and gives each chunk's CSV columns.

CSV columns, appended after the torques (SI):

* ``F_<cylinder>``: cylinder force, N (> 0 pushes);
* ``p_head_<cylinder>``, ``p_rod_<cylinder>``: head and rod pressures, Pa,
  only for cylinders declared with a bore.

Where the linkage cannot take a pose of the cycle, the cylinders are an
error text (the torques still stand); rows from that chunk on leave the
cylinder cells empty (none are written when it is the first chunk).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from backhoe.actuation import hydraulics
from backhoe.actuation.cylinders import linkage, pressure_findings, stroke_findings
from backhoe.actuation.virtual_work import forces_from_torques
from backhoe.exceptions import ActuatorPoseError
from backhoe.model.actuators import CYLINDER_NAMES
from backhoe.model.linkage import lengths_and_moment_arms
from backhoe.model.load import Model

FINDINGS_SHOWN = 10  # lines per kind of finding, then "... and N more"
# the tails of backhoe.actuation.cylinders' findings, for counts that add up over several chunks
_STROKE_TAIL, _PRESSURE_TAIL = "samples out of stroke", "samples beyond the working pressure"
_MORE = re.compile(r"^\.\.\. and (\d+) more ")
_SAMPLE = re.compile(r"(?<=sample )(\d+)")


def renumbered(text: str, offset: int) -> str:
    """``text`` with each ``sample i`` of a chunk's message made ``sample offset + i`` of the whole cycle."""
    return _SAMPLE.sub(lambda match: str(int(match.group(1)) + offset), text) if offset else text


@dataclass
class CycleActuators:
    """The cylinders along a cycle.

    ``forces`` (K, 3) N and ``loaded_pressure_ratio`` (cylinder with a bore
    -> (K,), the larger of p_head, p_rod over the working pressure) on the
    series the cycle's result keeps; ``peaks`` cylinder -> the JSON entry
    of :func:`summary` (over every sample); ``working_pressure`` Pa or None.
    """

    method: str
    forces: np.ndarray
    loaded_pressure_ratio: dict
    working_pressure: dict
    findings: list
    peaks: dict


class _Findings:
    """The first lines of one kind of finding over the chunks, and how many there were."""

    def __init__(self, tail: str):
        self.tail, self.count = tail, 0
        self.lines: list[str] = []

    def add(self, lines: list, offset: int) -> None:
        more = _MORE.match(lines[-1]) if lines else None
        shown = lines[:-1] if more else lines
        self.count += len(shown) + (int(more.group(1)) if more else 0)
        self.lines += [renumbered(line, offset) for line in shown[:FINDINGS_SHOWN - len(self.lines)]]

    def result(self) -> list:
        extra = self.count - len(self.lines)
        return self.lines + ([f"... and {extra} more {self.tail}"] if extra > 0 else [])


class _Peak:
    """The largest |x| so far, its signed value and when (the first on ties, as np.argmax)."""

    def __init__(self) -> None:
        self.size, self.value, self.time = -1.0, 0.0, 0.0

    def add(self, values: np.ndarray, time: np.ndarray) -> None:
        i = int(np.argmax(np.abs(values)))
        if abs(values[i]) > self.size:
            self.size, self.value, self.time = float(abs(values[i])), float(values[i]), float(time[i])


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




@dataclass
class CylinderTally:
    """The cylinders along a cycle, folded in chunk by chunk (see the module docstring).

    Parameters
    ----------
    model : Model
        With actuators.
    method : str
        Whose torques the forces come from (the cycle's first method).
    samples, stride : int
        The cycle's sample count and the stride of its kept series.
    """

    model: Model
    method: str
    samples: int
    stride: int
    error: str | None = None
    _parts: list = field(default_factory=list)

    def __post_init__(self) -> None:
        self.geometry, self.actuators = linkage(self.model)
        self.cylinders = [self.actuators.cylinders[n] for n in CYLINDER_NAMES]
        self.bored = [n for n, c in zip(CYLINDER_NAMES, self.cylinders) if hydraulics.bore_areas(c) is not None]
        self.force_peaks = {n: _Peak() for n in CYLINDER_NAMES}
        self.ratio_peaks = {n: _Peak() for n in self.bored}
        self.stroke, self.pressure = _Findings(_STROKE_TAIL), _Findings(_PRESSURE_TAIL)
        self.header_columns: list | None = None

    def header(self) -> list:
        """The CSV columns: ``F_<cylinder>``, then ``p_head_``/``p_rod_`` of the cylinders with a bore."""
        return [f"F_{n}" for n in CYLINDER_NAMES] + [f"p_{side}_{n}" for n in self.bored for side in ("head", "rod")]

    def add(self, chunk) -> np.ndarray | None:
        """Fold in a CycleChunk; its CSV columns, shape (n, k), or None once the linkage has failed."""
        if self.error is not None:
            return None
        try:
            arms = lengths_and_moment_arms(self.geometry, self.actuators, chunk.q, self.model.joint_names)[1]
            forces = forces_from_torques(chunk.tau[self.method], arms, self.geometry.joint_index)
            self.stroke.add(stroke_findings(self.model, chunk.q, limit=FINDINGS_SHOWN), chunk.first)
        except ActuatorPoseError as exc:
            self.error = renumbered(str(exc), chunk.first)
            return None
        self.pressure.add(pressure_findings(self.model, forces, limit=FINDINGS_SHOWN), chunk.first)
        columns, ratios = [forces], {}
        for k, (n, c) in enumerate(zip(CYLINDER_NAMES, self.cylinders)):
            self.force_peaks[n].add(forces[:, k], chunk.time)
            pressures = hydraulics.pressures(c, forces[:, k])  # None without a bore
            if pressures is not None:
                head, rod = pressures
                ratios[n] = np.maximum(head, rod) / c.working_pressure
                self.ratio_peaks[n].add(ratios[n], chunk.time)
                columns.append(np.column_stack((head, rod)))
        index = np.arange(chunk.first, chunk.first + len(chunk.time))
        kept = np.flatnonzero((index % self.stride == 0) | (index == self.samples - 1))
        self._parts.append((forces[kept], {n: r[kept] for n, r in ratios.items()}))
        return np.column_stack(columns)

    def result(self, breakout: dict):
        """CycleActuators, or the error's text (str) when the linkage cannot take some pose of the cycle."""
        if self.error is not None:
            return self.error
        try:
            at_breakout = forces_from_torques(
                breakout["tau"][self.method],
                lengths_and_moment_arms(self.geometry, self.actuators, breakout["q"])[1], self.geometry.joint_index)
        except ActuatorPoseError as exc:
            return str(exc)
        peaks = {}
        for k, (n, c) in enumerate(zip(CYLINDER_NAMES, self.cylinders)):
            force = self.force_peaks[n]
            force.add(at_breakout[k:k + 1], np.array([breakout["time_s"]]))
            peaks[n] = {"peak_force_N": force.value, "peak_force_time_s": force.time,
                        "working_pressure_Pa": c.working_pressure}
            if n in self.ratio_peaks:
                ratio = self.ratio_peaks[n]
                peaks[n].update(peak_pressure_over_working=ratio.value, peak_pressure_time_s=ratio.time)
        forces = np.concatenate([part[0] for part in self._parts], axis=0)
        ratios = {n: np.concatenate([part[1][n] for part in self._parts]) for n in self.bored}
        working = {n: c.working_pressure for n, c in zip(CYLINDER_NAMES, self.cylinders)}
        return CycleActuators(self.method, forces, ratios, working, self.stroke.result() + self.pressure.result(),
                              peaks)


def cylinder_tally(model, methods, samples: int, stride: int) -> CylinderTally | None:
    """A CylinderTally on the first method's torques; None when the model declares no actuators."""
    return None if model.actuators is None else CylinderTally(model, methods[0], samples, stride)


def summary(act) -> dict | None:
    """JSON: per cylinder the peak force (signed; over the samples and the breakout instant) and the peak
    loaded pressure over the working pressure (over the samples), with times."""
    if not isinstance(act, CycleActuators):
        return None if act is None else {"error": act}
    return {"method": act.method, "findings": act.findings, "cylinders": act.peaks}


def table_text(act) -> str:
    """Lines for the cycle's table: peak forces and pressures."""
    if not isinstance(act, CycleActuators):
        return "" if act is None else f"\nnote: cylinders not evaluated along the cycle: {act}\n"
    data = act.peaks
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
