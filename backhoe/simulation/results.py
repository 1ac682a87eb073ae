"""What a closed-loop run produced, and the measures taken from it.

Shapes: a run of batch shape ``B`` (``()`` for one trajectory) recorded at
``T`` instants gives time series of shape ``B + (T, nq)`` (``(T, 3)`` for
the soil force, ``(T,)`` for energies) and per-joint measures of shape
``B + (nq,)``.  A trajectory that diverged holds NaN in its time series
after the instant it stopped; its measures cover the steps it completed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class SaturationEvent:
    """A joint's commanded torque outside its limits from ``start`` to ``end`` (s).

    ``trajectory`` is the index into the batch (a tuple, ``()`` for one run);
    ``peak_excess`` the largest amount by which the command passed the
    limit, N·m; ``returns`` how often the command came back inside the
    limits for a single step only (chattering at the limit), which does not
    end the interval.
    """

    trajectory: tuple
    joint: str
    start: float
    end: float
    peak_excess: float
    returns: int = 0

    def __str__(self) -> str:
        which = f"trajectory {self.trajectory}: " if self.trajectory else ""
        chatter = f", back inside for single steps {self.returns} times" if self.returns else ""
        return (f"{which}{self.joint} torque saturated from t = {self.start:.3f} s to {self.end:.3f} s "
                f"(command beyond the limit by up to {self.peak_excess:.4g} N·m{chatter})")


@dataclass(frozen=True)
class Divergence:
    """A trajectory stopped at ``time`` (s) because ``joint`` left the bounds (``reason``)."""

    trajectory: tuple
    time: float
    joint: str
    reason: str

    def __str__(self) -> str:
        which = f"trajectory {self.trajectory}" if self.trajectory else "the simulation"
        return f"{which} diverged at t = {self.time:.4f} s: joint {self.joint} {self.reason}; stopped there"


@dataclass
class SimulationResult:
    """A closed-loop run (see the module docstring for shapes).

    Attributes
    ----------
    time : ndarray, shape (T,)
        Recorded instants, s.
    q, v, a : ndarray, shape B + (T, nq)
        Simulated state and acceleration, rad, rad/s, rad/s².
    q_ref, v_ref : ndarray, shape (T, nq)
        The reference at the recorded instants.
    tau : ndarray, shape B + (T, nq)
        Applied joint torques (after saturation), N·m.
    tau_command : ndarray, shape B + (T, nq)
        What the controller asked for, N·m.
    force : ndarray, shape B + (T, 3)
        Soil force on the bucket at the teeth, world frame, N.
    error_max, error_rms : ndarray, shape B + (nq,)
        Tracking error ``q_ref - q``: largest magnitude and RMS over every
        step (not only the recorded ones), rad.
    tau_peak : ndarray, shape B + (nq,)
        Largest applied |tau| over every step, N·m.
    kinetic, potential, actuator_work : ndarray, shape B + (T,)
        J.  ``actuator_work`` is ∫ tauᵀ v dt, integrated with the state by
        RK4; the energy balance ``kinetic + potential - E(0) - actuator_work``
        is the work of the soil force plus the integration error.
    steps : ndarray, shape B
        Steps completed (all of them unless the trajectory diverged).
    saturations : list of SaturationEvent
    divergences : list of Divergence
    cylinder_forces : ndarray, shape B + (T, 3), or None
        Boom, arm and bucket cylinder forces, N, where the model has cylinders.
    """

    model_name: str
    joint_names: tuple
    method: str
    controller: str
    reference: str
    dt: float
    kp: np.ndarray
    kd: np.ndarray
    payload: np.ndarray
    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    q_ref: np.ndarray
    v_ref: np.ndarray
    tau: np.ndarray
    tau_command: np.ndarray
    force: np.ndarray
    error_max: np.ndarray
    error_rms: np.ndarray
    tau_peak: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    actuator_work: np.ndarray
    steps: np.ndarray
    saturations: list = field(default_factory=list)
    divergences: list = field(default_factory=list)
    torque_limits: str = "none"
    soil: str = "none"
    cylinder_forces: Optional[np.ndarray] = None

    @property
    def batch_shape(self) -> tuple:
        return self.steps.shape

    @property
    def diverged(self) -> bool:
        return bool(self.divergences)

    def energy_balance(self) -> np.ndarray:
        """E(t) - E(0) - actuator work, shape B + (T,), J: soil work plus integration error."""
        total = self.kinetic + self.potential
        return total - total[..., :1] - self.actuator_work


def max_trajectory_difference(results) -> dict:
    """Largest |q_i - q_j| (rad) and |v_i - v_j| (rad/s) between runs, per pair of method names."""
    out = {}
    for i, first in enumerate(results):
        for second in results[i + 1:]:
            out[f"{first.method} vs {second.method}"] = {
                "q_rad": float(np.nanmax(np.abs(first.q - second.q))),
                "v_rad_s": float(np.nanmax(np.abs(first.v - second.v))),
                "tau_Nm": float(np.nanmax(np.abs(first.tau - second.tau)))}
    return out
