"""Torques along a digging cycle, by every method: what ``backhoe cycle`` reports.

Along the cycle (:func:`backhoe.motion.trajectory.paper_cycle`) and its soil
force profile (:func:`backhoe.motion.cycle.soil_profile`), every requested
method computes ``tau = M a + h + g - J_teethᵀ F`` at each time sample
(:func:`evaluate_cycle`).  The report (:mod:`backhoe.reports.cycle`) gives
the peak torque per joint per method over the samples and the breakout
instant (:func:`peak_torques`), the torques at the breakout next to the
published ones, and the largest disagreement between methods over the whole
cycle (:func:`backhoe.metrics.pairwise`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from backhoe import api
from backhoe.exceptions import BackhoeError
from backhoe.geometry import frame_positions
from backhoe.metrics import pairwise
from backhoe.motion.cycle import PAPER_GROUND_Z, SoilProfile, soil_profile
from backhoe.motion.trajectory import Cycle, paper_cycle, wrap_angle
from backhoe.paper.state import PAPER_Q, PUBLISHED_TAU
from backhoe.progress import Progress
from backhoe.soil import PAPER_LOAD, SoilLoad

_CHUNK = 500  # states per call, so that progress can be shown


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


def evaluate_cycle(model, methods, samples: int, cycle: Cycle | None = None, load: SoilLoad = PAPER_LOAD,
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


__all__ = ["CycleResult", "evaluate_cycle", "breakout_state_as_given", "peak_torques"]
