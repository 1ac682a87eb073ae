"""The picture of ``backhoe toolforces --plot``: the ISO 6015 tool-force envelope, maxima marked.

Left: the bucket-cylinder tool force against the bucket angle (it depends on
nothing else).  Right: the arm-cylinder tool force over arm and bucket
angles, as filled contours, from every k-th angle of a grid of more than
:data:`CONTOUR_ANGLES` angles per range (the figure says so; the maxima
marked are the whole grid's).  Deterministic like the cycle plot (fixed
size, no software stamp).
"""

from __future__ import annotations

import io

import numpy as np

from backhoe.reports.plot import DPI, kept_indices, require_matplotlib

FIGURE_SIZE_IN = (13.0, 5.6)
CONTOUR_ANGLES = 361  # per range: finer than the figure's pixels per contour band


def toolforces_figure_png(result, model_name: str, reference_force=None) -> bytes:
    """PNG bytes of a :class:`backhoe.actuation.tool_forces.ToolForces`; ``reference_force`` (N) drawn if given."""
    require_matplotlib()
    # lazy, for speed: matplotlib is optional and slow to import
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGURE_SIZE_IN, dpi=DPI)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(1, 2, width_ratios=(1.0, 1.15), wspace=0.2, left=0.06, right=0.97,
                            top=0.84, bottom=0.11)
    fig.suptitle(f"ISO 6015 tool forces at the bucket teeth: model {model_name}", fontsize=13,
                 fontweight="bold")
    fig.text(0.5, 0.905, f"each cylinder alone, pushing at its working pressure (bucket "
                         f"{result.bucket_working_pressure / 1e5:g} bar, arm {result.arm_working_pressure / 1e5:g} "
                         f"bar), over the joint limits; weights left out", ha="center", fontsize=9.5,
             color="#333333")
    _bucket_panel(fig.add_subplot(grid[0, 0]), result, reference_force)
    _arm_panel(fig, fig.add_subplot(grid[0, 1]), result)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI, metadata={"Software": None})
    return buffer.getvalue()


def _bucket_panel(ax, result, reference_force):
    gamma = np.degrees(result.bucket_angles)
    ax.plot(gamma, result.bucket_force / 1e3, color="#08519c", lw=2.0, label="bucket-cylinder tool force")
    ax.plot([np.degrees(result.bucket_max_angle)], [result.bucket_max / 1e3], marker="o", ms=8,
            color="#b30000", ls="none", label=f"maximum {result.bucket_max / 1e3:.2f} kN at "
                                               f"{np.degrees(result.bucket_max_angle):.1f}°")
    if reference_force is not None:
        ax.axhline(reference_force / 1e3, color="#636363", lw=1.2, ls="--",
                   label=f"paper's breakout force {reference_force / 1e3:.3f} kN")
    ax.set_xlabel("bucket angle q_bucket [deg]")
    ax.set_ylabel("tool force [kN]")
    ax.set_ylim(0.0, 1.1 * max(result.bucket_max, reference_force or 0.0) / 1e3)
    ax.set_xlim(gamma[0], gamma[-1])
    ax.grid(True, color="#e0e0e0", lw=0.5)
    ax.legend(loc="lower center", fontsize=8.5, framealpha=0.9)
    ax.set_title("bucket cylinder (breakout force)", fontsize=10.5)


def _arm_panel(fig, ax, result):
    rows, columns = kept_indices(len(result.arm_angles), CONTOUR_ANGLES), kept_indices(len(result.bucket_angles),
                                                                                        CONTOUR_ANGLES)
    beta, gamma = np.degrees(result.arm_angles[rows]), np.degrees(result.bucket_angles[columns])
    force_kN = result.arm_torque_factor[rows][:, None] / result.arm_tip_radius[columns][None, :] / 1e3
    from matplotlib.ticker import MaxNLocator  # lazy, for speed: matplotlib is optional and slow to import
    levels = MaxNLocator(nbins=14).tick_values(0.0, result.arm_max / 1e3)
    filled = ax.contourf(gamma, beta, force_kN, levels=levels, cmap="viridis")
    ax.contour(gamma, beta, force_kN, levels=levels[::2], colors="white", linewidths=0.4)
    if len(rows) < len(result.arm_angles) or len(columns) < len(result.bucket_angles):
        ax.text(0.99, 0.99, f"contours from {len(rows)} x {len(columns)} of the {len(result.arm_angles)} x "
                            f"{len(result.bucket_angles)} angles", transform=ax.transAxes, ha="right", va="top",
                fontsize=7.5, color="white")
    bar = fig.colorbar(filled, ax=ax, pad=0.02)
    bar.set_label("arm-cylinder tool force [kN]")
    b_max, g_max = (np.degrees(x) for x in result.arm_max_angles)
    ax.plot([g_max], [b_max], marker="o", ms=8, color="#b30000", mec="white", ls="none", clip_on=False,
            label=f"maximum {result.arm_max / 1e3:.2f} kN (bucket curled in: shortest tip radius)")
    b_far, g_far = (np.degrees(x) for x in result.arm_max_full_radius_angles)
    ax.plot([g_far], [b_far], marker="s", ms=7, color="#fd8d3c", mec="black", ls="none",
            label=f"{result.arm_max_full_radius / 1e3:.2f} kN at the largest tip radius")
    ax.set_xlabel("bucket angle q_bucket [deg]")
    ax.set_ylabel("arm angle q_arm [deg]")
    ax.legend(loc="lower left", fontsize=8.5, framealpha=0.9)
    ax.set_title("arm cylinder (tangential to the arc about the arm joint)", fontsize=10.5)
