"""What a closed-loop run produced, and the measures taken from it.

Shapes: a run of batch shape ``B`` (``()`` for one trajectory) recorded at
``T`` instants gives time series of shape ``B + (T, nq)`` (``(T, 3)`` for
the soil force, ``(T,)`` for energies) and per-joint measures of shape
``B + (nq,)``.  A trajectory that diverged holds NaN in its time series
after the instant it stopped; its measures cover the steps it completed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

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

    trajectory: tuple[int, ...]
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

    trajectory: tuple[int, ...]
    time: float
    joint: str
    reason: str

    def __str__(self) -> str:
        which = f"trajectory {self.trajectory}" if self.trajectory else "the simulation"
        return f"{which} diverged at t = {self.time:.4f} s: joint {self.joint} {self.reason}; stopped there"


@dataclass(kw_only=True)
class SimulationResult:
    """A closed-loop run (see the module docstring for shapes), built by keyword.

    Its arrays are read-only views (a run's record is not edited in place).

    Attributes
    ----------
    model_name : str
    joint_names : tuple of str, length nq
    method, controller : str
        The dynamics method and the controller's name.
    reference : str
        What the run tracked.
    dt : float
        RK4 step, s.
    kp, kd : ndarray, shape B + (nq,)
        Gains in use (units of the controller).
    payload : ndarray, shape B
        Mass added at the bucket's COM, kg.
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
    torque_limits, soil : str
        What limited the torques and what soil pushed, in words.
    cylinder_forces : ndarray, shape B + (T, 3), or None
        Boom, arm and bucket cylinder forces, N, where the model has cylinders.
    gain_frequency : float or None
        Natural frequency of the default gains in use, rad/s; None when both
        gains were given.
    warnings : list of str
        What the run's numbers alone do not say: default gains lowered for
        stability, a tracking error beyond the failure threshold
        (:mod:`backhoe.simulation.simulate`).
    """

    model_name: str
    joint_names: tuple[str, ...]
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
    saturations: list[SaturationEvent] = field(default_factory=list)
    divergences: list[Divergence] = field(default_factory=list)
    torque_limits: str = "none"
    soil: str = "none"
    cylinder_forces: np.ndarray | None = None
    gain_frequency: float | None = None
    warnings: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray):  # a view: no copy, and the caller's array keeps its flags
                view = value.view()
                view.setflags(write=False)
                setattr(self, name, view)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """B, the batch shape of the run (``()`` for one trajectory)."""
        return self.steps.shape

    @property
    def diverged(self) -> bool:
        """Whether some trajectory of the batch stopped as diverged."""
        return bool(self.divergences)

    def energy_balance(self) -> np.ndarray:
        """E(t) - E(0) - actuator work, shape B + (T,), J: soil work plus integration error."""
        total = self.kinetic + self.potential
        return total - total[..., :1] - self.actuator_work


class Recorder:
    """Time series at every ``every``-th step, running measures at every step, saturation events."""

    def __init__(self, n_rows, nq, n_steps, every, dt, t0, joint_names, batch_shape):
        self.every, self.dt, self.t0 = every, dt, t0
        self.joint_names, self.batch_shape = joint_names, batch_shape
        self.steps_recorded = list(range(0, n_steps, every)) + [n_steps]
        size = len(self.steps_recorded)
        self.series = {k: np.full((size, n_rows, nq), np.nan) for k in ("q", "v", "a", "tau", "tau_command")}
        self.series["force"] = np.full((size, n_rows, 3), np.nan)
        self.series["work"] = np.full((size, n_rows), np.nan)
        self.error_max = np.zeros((n_rows, nq))
        self.error_sq = np.zeros((n_rows, nq))
        self.tau_peak = np.zeros((n_rows, nq))
        self.samples = np.zeros(n_rows)
        self.steps = np.zeros(n_rows, dtype=int)
        self.saturated = np.zeros((n_rows, nq), dtype=bool)
        self.any_saturated = False
        self.open_events = {}  # (row, joint) -> [start, peak excess, returns]
        self.events = []
        self.last_closed = {}  # (row, joint) -> index in events of its latest interval

    def index(self, row) -> tuple:
        return tuple(int(i) for i in np.unravel_index(row, self.batch_shape)) if self.batch_shape else ()

    def take(self, step, rows, x, last, q_ref, nq):
        """Measures at the start of ``step`` (or the final state) for the running ``rows``."""
        command, tau, a, force = last
        q = x[:, :nq]
        error = q_ref - q
        _fold(np.maximum, self.error_max, rows, np.abs(error))
        _fold(np.add, self.error_sq, rows, error * error)
        _fold(np.add, self.samples, rows, 1.0)
        _fold(np.maximum, self.tau_peak, rows, np.abs(tau))
        if tau is not command:
            self._saturation(step, rows, command, tau)
        if step % self.every == 0 or step == self.steps_recorded[-1]:
            k = step // self.every if step % self.every == 0 else len(self.steps_recorded) - 1
            s = self.series
            s["q"][k, rows], s["v"][k, rows], s["a"][k, rows] = q, x[:, nq:2 * nq], a
            s["tau"][k, rows], s["tau_command"][k, rows], s["work"][k, rows] = tau, command, x[:, -1]
            s["force"][k, rows] = 0.0 if force is None else force

    def _saturation(self, step, rows, command, tau):
        now = command != tau
        if not now.any() and not self.any_saturated:  # nothing saturates, nothing did: no interval changes
            return
        rows = np.arange(len(self.steps))[rows]
        changed = now != self.saturated[rows]
        excess = np.abs(command - tau)
        for (r, j) in zip(*np.nonzero(now)):
            key = (rows[r], j)
            if key in self.open_events:
                self.open_events[key][1] = max(self.open_events[key][1], excess[r, j])
        for r, j in zip(*np.nonzero(changed)):
            key = (rows[r], j)
            if now[r, j]:
                self._open(key, self.t0 + step * self.dt, excess[r, j])
            else:
                self._close(key, self.t0 + step * self.dt)
        self.saturated[rows] = now
        self.any_saturated = bool(self.saturated.any())

    def _open(self, key, start, excess):
        index = self.last_closed.get(key)
        if index is not None and self.events[index].end >= start - 1.5 * self.dt:  # out for one step only
            event = self.events[index]
            self.events[index] = None
            self.open_events[key] = [event.start, max(event.peak_excess, excess), event.returns + 1]
        else:
            self.open_events[key] = [start, excess, 0]

    def _close(self, key, end):
        start, peak, returns = self.open_events.pop(key)
        row, joint = key
        self.last_closed[key] = len(self.events)
        self.events.append(SaturationEvent(self.index(row), self.joint_names[joint], start, end, float(peak),
                                           returns))

    def close_all(self, rows, end):
        for key in [k for k in self.open_events if k[0] in set(int(r) for r in rows)]:
            self._close(key, end)


def _fold(ufunc, target, rows, values):
    """target[rows] = ufunc(target[rows], values): in place where ``rows`` is a slice (a view of the rows)."""
    if isinstance(rows, slice):
        view = target[rows]
        ufunc(view, values, out=view)
    else:
        target[rows] = ufunc(target[rows], values)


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
