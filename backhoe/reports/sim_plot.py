"""The picture of a closed-loop run (``backhoe simulate --plot``): plots only draw.

Per moving joint, one row: reference against simulated angle, the tracking
error, and the applied torque against the commanded one with every
saturation interval shaded; a last row with the soil force and the energy
account.  matplotlib is imported inside the function (the Agg canvas, no
software stamp in the PNG: the same run gives the same bytes with the same
matplotlib).
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np

from backhoe.reports.plot import require_matplotlib

FIGURE_SIZE_IN = (14.0, 9.5)
DPI = 110
# matplotlib keyword arguments of each kind of line (Any: they go to plot() and axvspan() as **kwargs)
_REFERENCE: dict[str, Any] = dict(color="#9ecae1", lw=4.5)
_SIMULATED: dict[str, Any] = dict(color="#08306b", lw=1.2)
_COMMAND: dict[str, Any] = dict(color="#e6550d", lw=1.0, ls=(0, (4, 2)))
_SATURATED: dict[str, Any] = dict(color="#fcbba1", alpha=0.8, lw=0, zorder=0)


def simulation_figure_png(result, title: str, subtitle: str) -> bytes:
    """A PNG of one run (a :class:`~backhoe.simulation.results.SimulationResult` of one trajectory)."""
    require_matplotlib()
    # lazy, for speed: matplotlib is optional and slow to import
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    time, joints = result.time, list(result.joint_names)
    valid = np.isfinite(result.q).all(axis=-1)
    moving = [j for j in range(len(joints))
              if np.ptp(result.q_ref[:, j]) > 0.0 or np.nanmax(np.abs(result.q[:, j] - result.q_ref[:, j])) > 1e-9]
    fig = Figure(figsize=FIGURE_SIZE_IN, dpi=DPI)
    FigureCanvasAgg(fig)
    rows = len(moving) + 1
    grid = fig.add_gridspec(rows, 3, hspace=0.14, wspace=0.2, left=0.06, right=0.985, top=0.9, bottom=0.065)
    fig.suptitle(title, fontsize=13, fontweight="bold")
    fig.text(0.5, 0.935, subtitle, ha="center", va="center", fontsize=9.5, color="#333333")
    axes: list[Any] = []  # matplotlib Axes (imported on use, above)
    for row, j in enumerate(moving):
        angle, error, torque = (fig.add_subplot(grid[row, c], sharex=axes[0] if axes else None) for c in range(3))
        axes += [angle, error, torque]
        angle.plot(time, result.q_ref[:, j], label="reference", **_REFERENCE)
        angle.plot(time[valid], result.q[valid, j], label="simulated", **_SIMULATED)
        angle.set_ylabel(f"{joints[j]}\nangle [rad]")
        error.plot(time[valid], 1e3 * (result.q_ref[valid, j] - result.q[valid, j]), color="#54278f", lw=1.2)
        error.axhline(0.0, color="#999999", lw=0.6)
        error.set_ylabel("error q_ref - q\n[mrad]")
        torque.plot(time[valid], result.tau_command[valid, j] / 1e3, label="commanded", **_COMMAND)
        torque.plot(time[valid], result.tau[valid, j] / 1e3, label="applied", **_SIMULATED)
        torque.set_ylabel("torque\n[kN·m]")
        for event in (e for e in result.saturations if e.joint == joints[j]):
            torque.axvspan(event.start, max(event.end, event.start + result.dt), **_SATURATED)
            error.axvspan(event.start, max(event.end, event.start + result.dt), **_SATURATED)
        if row == 0:
            angle.legend(loc="best", fontsize=8)
            torque.legend(loc="best", fontsize=8, title="shaded: saturated" if result.saturations else None,
                          title_fontsize=8)
            angle.set_title("angle: reference and simulated", fontsize=10)
            error.set_title("tracking error", fontsize=10)
            torque.set_title("joint torque", fontsize=10)
    force, energy = (fig.add_subplot(grid[rows - 1, c], sharex=axes[0] if axes else None) for c in range(2))
    bottom = [force, energy] + axes[-1:]  # the last joint's torque ends the third column
    axes += [force, energy]
    force.plot(time[valid], np.linalg.norm(result.force[valid], axis=-1) / 1e3, color="#8c510a", lw=1.5)
    force.set_ylabel("soil force |F|\n[kN]")
    force.set_ylim(bottom=0.0)
    energy.plot(time[valid], result.kinetic[valid] / 1e3, label="kinetic", color="#3182bd", lw=1.2)
    energy.plot(time[valid], (result.potential[valid] - result.potential[0]) / 1e3, label="potential - V(0)",
                color="#31a354", lw=1.2)
    energy.plot(time[valid], result.actuator_work[valid] / 1e3, label="actuator work", color="#e6550d", lw=1.2)
    energy.plot(time[valid], result.energy_balance()[valid] / 1e3, label="balance (soil work)", color="#000000",
                lw=1.0, ls=(0, (3, 2)))
    energy.set_ylabel("energy [kJ]")
    energy.legend(loc="best", fontsize=7.5)
    _summary_box(fig.add_subplot(grid[rows - 1, 2]), result)
    for stop in result.divergences:
        for ax in axes:
            ax.axvline(stop.time, color="#b30000", lw=1.0)
        force.text(stop.time, 0.0, f" diverged: {stop.joint}", color="#b30000", fontsize=8, va="bottom")
    for ax in axes:
        ax.grid(True, color="#e0e0e0", lw=0.5)
        ax.set_xlim(time[0], time[-1])
        ax.tick_params(labelsize=8.5)
        if not any(ax is b for b in bottom):
            ax.tick_params(labelbottom=False)
    for ax in bottom:
        ax.set_xlabel("time [s]")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI, metadata={"Software": None})
    return buffer.getvalue()


def _summary_box(ax, result):
    """The run's measures as text in the free corner of the figure."""
    ax.axis("off")
    lines = ["tracking error, max / RMS [mrad]; peak |tau| [kN·m]"]
    for i, joint in enumerate(result.joint_names):
        lines.append(f"{joint:>8}: {1e3 * result.error_max[i]:8.3f} / {1e3 * result.error_rms[i]:7.3f};"
                     f" {result.tau_peak[i] / 1e3:7.2f}")
    lines.append(f"saturation intervals: {len(result.saturations)}")
    lines += [f"diverged at t = {d.time:.3f} s ({d.joint})" for d in result.divergences]
    ax.text(0.02, 0.72, "\n".join(lines), transform=ax.transAxes, va="top", ha="left", family="monospace",
            fontsize=8.5)
