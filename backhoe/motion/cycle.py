"""Torques along the paper's digging cycle, by every method (``backhoe cycle``).

The cycle is :func:`backhoe.motion.trajectory.paper_cycle` (section IX of the
paper, reconstructed; its docstring says how).  Along it acts a soil force
profile (:class:`SoilProfile`), and every requested method computes
``tau = M a + h + g - J_teethᵀ F`` at each time sample.  The report
(:mod:`backhoe.reports.cycle`) gives the peak torque per joint per method
over the samples and the breakout instant (:func:`peak_torques`), the
torques at the breakout next to the published ones, and the largest
disagreement between methods over the whole cycle (:func:`backhoe.metrics.pairwise`).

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
* **Direction.**  The soil load law of docs/DESIGN.md
  (:func:`backhoe.soil.soil_force_at`): ``F = Ft t + Fn n`` in the boom
  plane with the paper's ``F_r = 7626 N``, ``rho = 75.82°`` and Koivo's
  ``eta = 0.1 rad`` (:data:`backhoe.soil.PAPER_LOAD`), acting on the bucket
  at the teeth.  At the breakout the teeth move up and forwards, in about the
  direction of that force, so on this reconstruction the "resistive" force
  does positive work on the bucket (see the report).

The CSV time series is described in :mod:`backhoe.reports.cycle`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from backhoe import api
from backhoe.exceptions import BackhoeError
from backhoe.geometry import frame_positions, tip_position
from backhoe.metrics import pairwise
from backhoe.motion.trajectory import Cycle, paper_cycle, wrap_angle
from backhoe.progress import Progress
from backhoe.soil import PAPER_LOAD, SoilLoad, soil_force_at

PAPER_GROUND_Z = 0.0  # m, base frame
_CHUNK = 500  # states per call, so that progress can be shown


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
    return tip_position(chain, cycle.trajectory.evaluate(t)[0])[..., 2]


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
    breakout instant, shapes (nq,) and (3,), at the state as published
    (:func:`breakout_state_as_given`; ``cycle_q`` the cycle's own angles).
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


def breakout_state_as_given(cycle: Cycle) -> np.ndarray:
    """The breakout angles as published, shape (nq,), rad.

    The paper's cycle passes through Table I's state with the arm and bucket
    angles taken modulo 2π (5.1569 -> -1.1263 rad); the report shows and
    evaluates them as Table I gives them.  Another cycle's are its own.
    """
    if cycle.name == "paper":
        from backhoe.paper.state import PAPER_Q
        return np.asarray(PAPER_Q, dtype=float)
    return np.asarray(cycle.breakout_q, dtype=float)


def _breakout(model, methods, cycle: Cycle, profile: SoilProfile) -> dict:
    """The breakout instant: its state as given, the cycle's state, torques, soil force and power."""
    chain, t_b = model.chain, np.array(cycle.breakout_time)
    cycle_q, cycle_v, cycle_a = cycle.trajectory.evaluate(t_b)
    q_b, v_b, a_b = breakout_state_as_given(cycle), cycle.breakout_v, cycle.breakout_a
    f_b = profile.force(chain, t_b, q_b)
    tau_b = {m: api.inverse_dynamics(model, q_b, v_b, a_b, method=m, tip_force=f_b) for m in methods}
    teeth = frame_positions(chain, cycle_q)[-1]
    # teeth velocity by a central difference of the exact positions (only for the power figure)
    dt = 1e-6
    teeth_v = (frame_positions(chain, cycle.trajectory.evaluate(t_b + dt)[0])[-1]
               - frame_positions(chain, cycle.trajectory.evaluate(t_b - dt)[0])[-1]) / (2 * dt)
    state_diff = max(np.max(np.abs(wrap_angle(cycle_q - q_b))), np.max(np.abs(cycle_v - v_b)),
                     np.max(np.abs(cycle_a - a_b)))
    return {"time_s": float(t_b), "q": q_b, "v": v_b, "a": a_b, "cycle_q": cycle_q,
            "max_state_diff": float(state_diff), "force_world_N": f_b, "teeth_position_m": teeth,
            "teeth_velocity_m_s": teeth_v, "soil_power_W": float(np.dot(f_b, teeth_v)), "tau": tau_b}


def peak_torques(result: CycleResult) -> dict:
    """method -> joint -> {"tau_Nm": signed value of the largest |tau|, "time_s": when}.

    The largest over the samples and the breakout instant: the soil force
    peaks at the breakout, which in general falls between two samples.
    """
    time = np.append(result.time, result.breakout_time)
    out = {}
    for m in result.methods:
        tau = np.vstack([result.tau[m], result.breakout["tau"][m]])
        index = np.argmax(np.abs(tau), axis=0)
        out[m] = {j: {"tau_Nm": float(tau[index[i], i]), "time_s": float(time[index[i]])}
                  for i, j in enumerate(result.joint_names)}
    return out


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
        Receives status text, e.g. :class:`backhoe.progress.Progress`; default none.
    """
    from backhoe.paper.state import PUBLISHED_TAU
    if not model.chain.is_backhoe:
        raise BackhoeError(f"the digging cycle needs the backhoe's joints swing, boom, arm, bucket; "
                           f"model {model.name!r} has {', '.join(model.joint_names)}")
    methods = tuple(methods)
    if not methods:
        raise BackhoeError("cycle needs at least one method")
    if int(samples) != samples or samples < 2:
        raise BackhoeError(f"--samples: got {samples}, expected a whole number >= 2")
    progress = Progress(enabled=False) if progress is None else progress
    cycle = paper_cycle(model.joint_names) if cycle is None else cycle
    chain = model.chain
    profile = soil_profile(chain, cycle, load, ground_z)
    time, q, v, a = cycle.trajectory.sample(int(samples))
    force = profile.force(chain, time, q)
    tau = {}
    for k, name in enumerate(methods):
        tau[name] = _torques(model, name, q, v, a, force, progress, f"{name} ({k + 1}/{len(methods)})")
    progress.done()

    breakout = _breakout(model, methods, cycle, profile)
    pairs = pairwise(tau, batch_ndim=1, model=model)
    published = {i + 1: value for i, value in enumerate(PUBLISHED_TAU["lagrange_euler"])}
    return CycleResult(model.name, tuple(model.joint_names), methods, cycle, profile, time, q, v, a,
                       force, tau, breakout, pairs,
                       max((p["abs"] for p in pairs.values()), default=0.0),
                       max((p["rel"] for p in pairs.values()), default=0.0), published)


__all__ = ["SoilProfile", "soil_profile", "teeth_height", "CycleResult", "evaluate_cycle",
           "breakout_state_as_given", "peak_torques"]
