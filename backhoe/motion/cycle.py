"""Torques along the paper's digging cycle, by every method (``backhoe cycle``).

The cycle is :func:`backhoe.motion.trajectory.paper_cycle` (section IX of the
paper, reconstructed; its docstring says how).  Along it acts a soil force
profile (:class:`SoilProfile`), and every requested method computes
``tau = M a + h + g - J_teethᵀ F`` at each time sample.  The report gives the
peak torque per joint per method, the torques at the breakout instant next
to the published ones, and the largest disagreement between methods over the
whole cycle (per-state relative difference, as in
:func:`backhoe.reports.compare.differences`).

The soil force profile
----------------------
* **Ground.**  A horizontal plane at height ``ground_z`` in the base frame
  (default 0: the plane of the swing bearing, ``base_link``'s origin; the
  paper does not give the machine's height above the ground).  The bucket is
  in contact while the teeth are below it.  On the paper's cycle the teeth go
  below at t = 4.18 s, are 0.217 m deep at the breakout (t = 7.54 s) and come
  out at t = 7.75 s (with the ``patel2014`` boom foot, 0.4 m above the
  bearing; for the breakout to be in the ground at all, the ground must be
  above z = -0.217 m).  The crossings are found by bisection on the
  trajectory itself, so they do not depend on the number of samples.
* **Magnitude.**  ``F(t) = s(t) F_r`` with a smooth (C1) sin² ramp from 0
  where the teeth enter the ground to ``F_r`` at the breakout and back to 0
  where they leave it::

      s = sin²(π/2 (t - t_in) / (t_b - t_in))     t_in <= t <= t_b
      s = sin²(π/2 (t_out - t) / (t_out - t_b))   t_b <= t <= t_out
      s = 0                                       otherwise

  Only the contact interval that contains the breakout carries load.
* **Direction.**  The soil load law of DESIGN.md
  (:func:`backhoe.soil.soil_force_at`): ``F = Ft t + Fn n`` in the boom
  plane with the paper's ``F_r = 7626 N``, ``rho = 75.82°`` and Koivo's
  ``eta = 0.1 rad`` (:data:`backhoe.soil.PAPER_LOAD`), acting on the bucket
  at the teeth.  At the breakout the teeth move up and forwards, in about the
  direction of that force, so on this reconstruction the "resistive" force
  does positive work on the bucket (see the report).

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
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np

from backhoe import api
from backhoe.reports.compare import is_backhoe, pairwise
from backhoe.exceptions import BackhoeError
from backhoe.geometry import frame_positions
from backhoe.soil import PAPER_LOAD, SoilLoad, soil_force_at
from backhoe.motion.trajectory import Cycle, paper_cycle

PAPER_GROUND_Z = 0.0  # m, base frame
_CHUNK = 500  # states per call, so that progress can be shown


# --------------------------------------------------------------------------
# Progress


class Progress:
    """One self-overwriting status line on stderr, only when stderr is a terminal."""

    def __init__(self, stream=None, enabled=None):
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty and isatty()) if enabled is None else bool(enabled)
        self._shown = False

    def __call__(self, text: str) -> None:
        if self.enabled:
            self.stream.write("\r\x1b[K" + text)
            self.stream.flush()
            self._shown = True

    def done(self) -> None:
        if self.enabled and self._shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self._shown = False


# --------------------------------------------------------------------------
# Soil force along the cycle


@dataclass(frozen=True)
class SoilProfile:
    """The soil force along a cycle (see the module docstring).

    Attributes
    ----------
    load : SoilLoad
        Force magnitude at the breakout and its direction parameters.
    ground_z : float
        Ground plane height in the base frame, m.
    contact_start, breakout_time, contact_end : float
        When the teeth go below the ground, the breakout (full load), and
        when they come out, s.
    """

    load: SoilLoad
    ground_z: float
    contact_start: float
    breakout_time: float
    contact_end: float

    def factor(self, t) -> np.ndarray:
        """s(t) in [0, 1], same shape as ``t``."""
        t = np.asarray(t, dtype=float)
        t_in, t_b, t_out = self.contact_start, self.breakout_time, self.contact_end
        with np.errstate(divide="ignore", invalid="ignore"):
            rising = np.sin(0.5 * np.pi * (t - t_in) / (t_b - t_in)) ** 2 if t_b > t_in else np.ones_like(t)
            falling = np.sin(0.5 * np.pi * (t_out - t) / (t_out - t_b)) ** 2 if t_out > t_b else np.ones_like(t)
        out = np.where(t <= t_b, rising, falling)
        return np.where((t >= t_in) & (t <= t_out), out, 0.0)

    def force(self, chain, t, q) -> np.ndarray:
        """World force on the bucket at the teeth, shape (..., 3), N, for times t (...) and states q (..., nq)."""
        return self.factor(t)[..., None] * soil_force_at(chain, q, self.load)


def teeth_height(chain, cycle: Cycle, t) -> np.ndarray:
    """Height of the tip frame (the teeth) above the base frame's origin, m, shape of ``t``."""
    q = cycle.trajectory.evaluate(t)[0]
    return frame_positions(chain, q)[..., -1, 2]


def _bisect(height, above: float, below: float, iterations: int = 80) -> float:
    """The time between ``above`` (height >= 0) and ``below`` (height < 0) where height = 0."""
    for _ in range(iterations):
        middle = 0.5 * (above + below)
        if height(middle) >= 0.0:
            above = middle
        else:
            below = middle
    return 0.5 * (above + below)


def soil_profile(chain, cycle: Cycle, load: SoilLoad = PAPER_LOAD,
                 ground_z: float = PAPER_GROUND_Z, grid: int = 4001) -> SoilProfile:
    """The soil profile of a cycle: contact while the teeth are below ``ground_z``.

    Raises BackhoeError when the teeth are not below the ground at the
    breakout (there would be no load at all).
    """
    traj, t_b = cycle.trajectory, cycle.breakout_time

    def height(t):
        return float(teeth_height(chain, cycle, np.array(t))) - ground_z

    if not height(t_b) < 0.0:
        raise BackhoeError(f"the teeth are {height(t_b):.3f} m above the ground plane z = {ground_z:g} m "
                           f"at the breakout (t = {t_b:g} s); expected them in the ground")
    before = np.linspace(traj.start, t_b, grid)
    z = teeth_height(chain, cycle, before) - ground_z
    above = np.flatnonzero(z >= 0.0)
    t_in = traj.start if above.size == 0 else _bisect(height, before[above[-1]], before[above[-1] + 1])
    after = np.linspace(t_b, traj.end, grid)
    z = teeth_height(chain, cycle, after) - ground_z
    above = np.flatnonzero(z >= 0.0)
    t_out = traj.end if above.size == 0 else _bisect(height, after[above[0]], after[above[0] - 1])
    return SoilProfile(load, float(ground_z), float(t_in), float(t_b), float(t_out))


# --------------------------------------------------------------------------
# Evaluation


@dataclass
class CycleResult:
    """Everything computed along a cycle.

    Arrays: ``time`` (N,) s; ``q, v, a`` (N, nq); ``force`` (N, 3) N, world;
    ``tau`` method -> (N, nq) N·m.  ``breakout``: the same quantities at the
    breakout instant, shapes (nq,) and (3,).
    """

    model_name: str
    joint_names: tuple
    methods: tuple
    cycle: Cycle
    soil: SoilProfile
    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    force: np.ndarray
    tau: dict
    breakout: dict
    pairs: dict
    max_abs_diff: float
    max_rel_diff: float
    published_tau: dict = field(default_factory=dict)
    cycle_title: str = "Digging cycle of Patel & Prajapati (2014), section IX, reconstructed"

    @property
    def breakout_time(self) -> float:
        return self.cycle.breakout_time

    @property
    def subtitle(self) -> str:
        load = self.soil.load
        return (f"{len(self.time)} samples over {self.time[-1] - self.time[0]:.2f} s; soil load "
                f"Fr = {load.resistive_force:g} N at breakout (t = {self.breakout_time:g} s), "
                f"ρ = {math.degrees(load.digging_angle):.2f}°, η = {load.eta:g} rad, "
                f"teeth below ground z = {self.soil.ground_z:g} m from "
                f"{self.soil.contact_start:.2f} to {self.soil.contact_end:.2f} s")


def _torques(model, method, q, v, a, force, progress, label) -> np.ndarray:
    parts = []
    n = len(q)
    for start in range(0, n, _CHUNK):
        stop = min(n, start + _CHUNK)
        progress(f"cycle: {label} {100 * start // n:3d}%")
        parts.append(api.inverse_dynamics(model, q[start:stop], v[start:stop], a[start:stop],
                                          method=method, tip_force=force[start:stop]))
    return np.concatenate(parts, axis=0)


def evaluate_cycle(model, methods, samples: int, cycle: Cycle = None, load: SoilLoad = PAPER_LOAD,
                   ground_z: float = PAPER_GROUND_Z, progress=None) -> CycleResult:
    """Torques of every method at ``samples`` equally spaced times of the cycle.

    Parameters
    ----------
    model : Model
        A backhoe (joints swing, boom, arm, bucket).
    methods : sequence of str
    samples : int
        >= 2.
    cycle : Cycle, optional
        Default :func:`backhoe.motion.trajectory.paper_cycle`.
    progress : callable, optional
        Receives status text; default :class:`Progress` (stderr, terminals only).
    """
    from backhoe.paper.state import PUBLISHED_TAU
    if not is_backhoe(model):
        raise BackhoeError(f"the digging cycle needs the backhoe's joints swing, boom, arm, bucket; "
                           f"model {model.name!r} has {', '.join(model.joint_names)}")
    methods = tuple(methods)
    if not methods:
        raise BackhoeError("cycle needs at least one method")
    if int(samples) != samples or samples < 2:
        raise BackhoeError(f"--samples: got {samples}, expected a whole number >= 2")
    progress = Progress() if progress is None else progress
    cycle = paper_cycle(model.joint_names) if cycle is None else cycle
    chain = model.chain
    profile = soil_profile(chain, cycle, load, ground_z)
    time, q, v, a = cycle.trajectory.sample(int(samples))
    force = profile.force(chain, time, q)
    tau = {}
    for k, name in enumerate(methods):
        tau[name] = _torques(model, name, q, v, a, force, progress, f"{name} ({k + 1}/{len(methods)})")
    progress.done()

    t_b = np.array(cycle.breakout_time)
    q_b, v_b, a_b = cycle.trajectory.evaluate(t_b)
    f_b = profile.force(chain, t_b, q_b)
    tau_b = {m: api.inverse_dynamics(model, q_b, v_b, a_b, method=m, tip_force=f_b) for m in methods}
    teeth = frame_positions(chain, q_b)[-1]
    # teeth velocity by a central difference of the exact positions (only for the power figure)
    dt = 1e-6
    teeth_v = (frame_positions(chain, cycle.trajectory.evaluate(t_b + dt)[0])[-1]
               - frame_positions(chain, cycle.trajectory.evaluate(t_b - dt)[0])[-1]) / (2 * dt)
    breakout = {"time_s": float(t_b), "q": q_b, "v": v_b, "a": a_b,
                "table_i": {"q": cycle.breakout_q, "v": cycle.breakout_v, "a": cycle.breakout_a},
                "max_state_diff": float(max(np.max(np.abs(q_b - cycle.breakout_q)),
                                            np.max(np.abs(v_b - cycle.breakout_v)),
                                            np.max(np.abs(a_b - cycle.breakout_a)))),
                "force_world_N": f_b, "teeth_position_m": teeth, "teeth_velocity_m_s": teeth_v,
                "soil_power_W": float(np.dot(f_b, teeth_v)), "tau": tau_b}
    pairs = pairwise(tau, batch_ndim=1, model=model)
    published = {i + 1: value for i, value in enumerate(PUBLISHED_TAU["lagrange_euler"])}
    return CycleResult(model.name, tuple(model.joint_names), methods, cycle, profile, time, q, v, a,
                       force, tau, breakout, pairs,
                       max((p["abs"] for p in pairs.values()), default=0.0),
                       max((p["rel"] for p in pairs.values()), default=0.0), published)


# --------------------------------------------------------------------------
# Report


def csv_header(joint_names, methods) -> list:
    """The CSV columns (see the module docstring)."""
    return (["t"] + [f"{x}_{j}" for x in ("q", "v", "a") for j in joint_names] + ["Fx", "Fy", "Fz"]
            + [f"tau_{m}_{j}" for m in methods for j in joint_names])


def csv_rows(result: CycleResult) -> list:
    """Header and one row per sample."""
    table = np.column_stack([result.time, result.q, result.v, result.a, result.force]
                            + [result.tau[m] for m in result.methods])
    return [csv_header(result.joint_names, result.methods)] + [[float(x) for x in row] for row in table]


def peak_torques(result: CycleResult) -> dict:
    """method -> joint -> {"tau_Nm": signed value of largest |tau|, "time_s": when}."""
    out = {}
    for m in result.methods:
        index = np.argmax(np.abs(result.tau[m]), axis=0)
        out[m] = {j: {"tau_Nm": float(result.tau[m][index[i], i]), "time_s": float(result.time[index[i]])}
                  for i, j in enumerate(result.joint_names)}
    return out


def cycle_report(model, methods, samples: int, plot=None, csv_path=None, progress=None):
    """The ``backhoe cycle`` report; writes the CSV to ``csv_path`` and the PNG to ``plot`` if given."""
    from backhoe.fileio import check_writable, write_bytes_atomic, write_text_atomic
    from backhoe.reports.report import Report, table, to_csv
    if plot is not None:
        from backhoe.reports.plot import require_matplotlib
        require_matplotlib()  # before any work: BackhoeError with the install hint
    for path in (plot, csv_path):  # before any work
        if path is not None:
            check_writable(path)

    result = evaluate_cycle(model, methods, samples, progress=progress)
    joints, methods = list(result.joint_names), list(result.methods)
    peaks = peak_torques(result)
    rows = csv_rows(result)
    limits = [None if j.limits is None else (j.limits.lower, j.limits.upper) for j in model.chain.joints]
    violations = result.cycle.trajectory.limit_violations(limits)
    profile = result.soil
    load = profile.load
    breakout = result.breakout
    worst_pair = max(result.pairs.items(), key=lambda item: item[1]["rel"])[0] if result.pairs else None

    files = {}
    if csv_path is not None:
        write_text_atomic(csv_path, to_csv(rows))
        files["csv"] = str(csv_path)
    if plot is not None:
        from backhoe.reports.plot import cycle_figure_png
        write_bytes_atomic(plot, cycle_figure_png(result, model.chain))
        files["plot"] = str(plot)
    for path in files.values():
        print(f"wrote {path}", file=sys.stderr)

    data = {
        "model": model.name, "source": model.chain.source, "cycle": result.cycle.name,
        "joints": joints, "methods": methods, "samples": len(result.time),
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
        "breakout": {**breakout,
                     "published_tau": {"lagrange_euler": [None] + list(result.published_tau.values())}},
        "pairs": result.pairs, "max_abs_diff": result.max_abs_diff, "max_rel_diff": result.max_rel_diff,
        "csv_columns": rows[0], "files": files,
    }

    text = (f"model {model.name} ({model.chain.source}): {result.cycle_title}\n"
            f"{len(result.time)} samples over {data['duration_s']:.2f} s, breakout at "
            f"t = {result.breakout_time:g} s; methods {', '.join(methods)}\n"
            f"soil load: Fr = {load.resistive_force:g} N at breakout, rho = "
            f"{math.degrees(load.digging_angle):.2f} deg, eta = {load.eta:g} rad; teeth below ground "
            f"(z < {profile.ground_z:g} m) from {profile.contact_start:.3f} s to {profile.contact_end:.3f} s\n\n")
    text += "peak torque over the samples [N·m] (at time [s])\n"
    text += table(["joint"] + methods,
                  [[j] + [f"{peaks[m][j]['tau_Nm']:.1f} ({peaks[m][j]['time_s']:.2f})" for m in methods]
                   for j in joints])
    text += (f"\nat the breakout, t = {result.breakout_time:g} s (Table I state; the cycle's q, v, a "
             f"differ from it by {breakout['max_state_diff']:.1e}) [N·m]\n")
    published = ["", *(f"{x:g}" for x in result.published_tau.values())]
    text += table(["joint", "q [rad]", "v [rad/s]", "a [rad/s²]"] + methods + ["paper L-E"],
                  [[j, f"{breakout['q'][i]:.4f}", f"{breakout['v'][i]:.4f}", f"{breakout['a'][i]:.4f}"]
                   + [f"{breakout['tau'][m][i]:.1f}" for m in methods] + [published[i]]
                   for i, j in enumerate(joints)])
    text += (f"soil force {np.round(breakout['force_world_N'], 1).tolist()} N; its power on the "
             f"moving teeth {breakout['soil_power_W']:.0f} W\n")
    for j, side, lim, val, exc in violations:
        text += f"note: {j} reaches {val:.4f} rad, beyond its {side} limit {lim:g} rad by {exc:.3f} rad\n"
    if worst_pair is not None:
        text += (f"\nlargest disagreement between methods over the cycle: max rel diff "
                 f"{result.max_rel_diff:.3e} ({worst_pair}), max abs diff {result.max_abs_diff:.3e} N·m\n")
    else:
        text += "\none method: no disagreement to measure\n"
    return Report(data, text, rows)


__all__ = ["Progress", "SoilProfile", "soil_profile", "teeth_height", "CycleResult", "evaluate_cycle",
           "csv_header", "csv_rows", "peak_torques", "cycle_report"]
