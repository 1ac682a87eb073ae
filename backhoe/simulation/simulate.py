"""``backhoe.simulate``: the machine under a controller, tracking a reference, batched.

Each RK4 step (:mod:`backhoe.simulation.integrators`) evaluates, at each of
its four stages and for the whole batch at once: the reference (precomputed
on the grid of half steps), the soil force at the simulated teeth, the
controller's torque, the actuator limits (a clip), and the forward dynamics.
The controller's model torque (the inverse dynamics of its model motion,
:mod:`backhoe.simulation.controllers`) and the plant's terms are taken at
the same configuration in one call of the backend: M(q) and the inverse
dynamics of two motions, the controller's and the plant's bias
``ID(q, v, 0, F)``, then ``M a = tau - bias`` is solved
(:meth:`backhoe.api.Evaluator.mass_and_inverse_dynamics`).  Computed
torque's model motion has the measured velocity, so where no soil pushes
one motion serves both: ``bias = ID(q, v, a_c) - M a_c``.  A method with
its own forward dynamics (Pinocchio's ABA) is called for the controller's
torque and for the plant separately: ABA is cheaper than M and a solve.  The state of a trajectory is
``(q, v, W)`` with ``W = ∫ tauᵀ v dt`` the actuators' work, integrated with
the same order as the motion.

Batches
-------
N trajectories run side by side on the batch axis: gains ``kp``, ``kd``
(``(..., nq)``), payload masses (``(...)``) and initial states
(``(..., nq)``) broadcast to one batch shape ``B``.  Trajectories with the
same payload share a model and one dynamics call per stage.

Divergence
----------
Before every stage the batch is checked: a trajectory whose state is not
finite, or one of whose joints spins faster than ``max_speed``, stops at
that instant with a :class:`~backhoe.simulation.results.Divergence` naming
the time and the joint; the step is then redone for the others, which
finish.  Its time series hold NaN from there on.
"""

from __future__ import annotations

import math

import numpy as np

from backhoe import api, dynamics
from backhoe.exceptions import BackhoeError, StateError
from backhoe.simulation import controllers
from backhoe.simulation.energy import kinetic_energy, potential_energy
from backhoe.simulation.integrators import rk4_step
from backhoe.simulation.payload import with_payload
from backhoe.simulation.reference import reference_for
from backhoe.simulation.results import Divergence, Recorder, SimulationResult
from backhoe.simulation.soil_contact import SoilContact, cycle_contact

DEFAULT_DT = 1e-3           # s
DEFAULT_RECORD_DT = 0.01    # s between recorded samples
DEFAULT_MAX_SPEED = 100.0   # rad/s: far beyond any excavator joint, reached only by a blow-up
DEFAULT_LIMITS_DT = 0.01    # s between evaluations of the pose-dependent torque limits (held in between)


class _Diverged(Exception):
    """Raised by the right-hand side when stage states leave the bounds."""

    def __init__(self, rows, stage, reasons):
        self.rows, self.stage, self.reasons = rows, stage, reasons


def _check_dt(dt) -> float:
    try:
        dt = float(dt)
    except (TypeError, ValueError):
        raise StateError("dt", repr(dt), "a time step > 0 s") from None
    if not math.isfinite(dt) or dt <= 0.0:
        raise StateError("dt", repr(dt), "a time step > 0 s")
    return dt


def _limits_function(model, torque_limits):
    """(description, callable(model, q) -> (lower, upper) or None)."""
    if isinstance(torque_limits, str) and torque_limits == "cylinders":
        if getattr(model, "actuators", None) is None:
            return "none (the model declares no cylinders)", None
        from backhoe.actuation.api import torque_limits_of_valid  # the loop's states are checked at every stage
        return "cylinders at working pressure", torque_limits_of_valid
    if torque_limits is None:
        return "none", None
    if callable(torque_limits):
        return "given function", lambda m, q: torque_limits(q)
    bounds = np.asarray(torque_limits, dtype=float)
    if bounds.shape != (2, model.nq) or np.any(np.isnan(bounds)) or np.any(bounds[0] > bounds[1]):
        raise StateError("torque_limits", f"shape {bounds.shape}" if bounds.shape != (2, model.nq)
                         else bounds.tolist(), f"'cylinders', None, a function of q, or (lower, upper) of "
                         f"shape (2, {model.nq}), N·m, lower <= upper")
    return "given bounds", lambda m, q: (bounds[0], bounds[1])


def _soil_for(model, reference, soil):
    """(description, SoilContact or None)."""
    if isinstance(soil, SoilContact):
        return "given profile at the simulated teeth", soil
    if soil == "auto":
        soil = "cycle" if reference.cycle is not None else None
    if soil is None or soil == "none":
        return "none", None
    if soil == "cycle":
        if reference.cycle is None:
            raise BackhoeError(f"soil 'cycle' needs a digging cycle as the reference, got {reference.name}")
        return "the cycle's profile at the simulated teeth", cycle_contact(model.chain, reference.cycle)
    raise BackhoeError(f"soil: got {soil!r}, expected 'auto', 'cycle', 'none' or a SoilContact")


class _Batch:
    """The per-trajectory parameters of the rows still running, grouped by model.

    ``groups`` holds (model, its :class:`backhoe.api.Evaluator` for the run's
    method, rows) of every model with rows running.
    """

    def __init__(self, models, model_index, kp, kd, method):
        self.models, self.model_index, self.kp, self.kd = models, model_index, kp, kd
        self.evaluators = [api.evaluator(method, m) for m in models]  # resolved once per run
        self.select(np.arange(len(model_index)))

    def select(self, rows):
        self.rows = rows
        self.kp_rows, self.kd_rows = self.kp[rows], self.kd[rows]
        index = self.model_index[rows]
        if len(self.models) == 1:
            self.groups = [(self.models[0], self.evaluators[0], slice(None))]
        else:
            self.groups = [(m, e, np.flatnonzero(index == k))
                           for k, (m, e) in enumerate(zip(self.models, self.evaluators)) if np.any(index == k)]


class _ClosedLoop:
    """The right-hand side of the closed loop on the grid of half steps."""

    def __init__(self, model, method, control, batch, grid, limits, contact):
        self.model, self.method, self.control, self.batch = model, method, control, batch
        self.q_ref, self.v_ref, self.a_ref, self.soil_factor = grid
        self.limits, self.contact = limits, contact
        self.limits_every = 0  # steps between limit evaluations; 0: at every stage
        self.held = None       # (lower, upper) of the latest evaluation, for the rows running
        self.in_ground = None  # (N,) teeth below the ground at the step's start; None: no soil this step
        self.nq = model.nq
        self.max_speed = DEFAULT_MAX_SPEED
        self.first = None  # (tau_command, tau, a, force) of a step's first stage, for the record
        self._swing = None  # the swing angles (bytes) of the soil's full force held in _full_force
        self._full_force = None
        self._buffers = None  # see _motion_buffers

    def _check(self, stage, q, v):
        speed = np.abs(v)
        if speed.max(initial=0.0) <= self.max_speed and math.isfinite(q.sum()):
            return
        bad_speed = ~(speed <= self.max_speed)
        bad = bad_speed.any(axis=1) | ~np.isfinite(q).all(axis=1)
        reasons = []
        for row in np.flatnonzero(bad):
            if not np.isfinite(q[row]).all() or not np.isfinite(v[row]).all():
                joint = int(np.argmax(~(np.isfinite(q[row]) & np.isfinite(v[row]))))
                reasons.append((joint, "has a non-finite state"))
            else:
                joint = int(np.argmax(speed[row]))
                reasons.append((joint, f"spins at {speed[row, joint]:.4g} rad/s, beyond {self.max_speed:g} rad/s"))
        raise _Diverged(np.flatnonzero(bad), stage, reasons)

    def _limits(self, q):
        """(lower, upper), each (N, nq), N·m, from each group's model."""
        groups = self.batch.groups
        if len(groups) == 1:
            return self.limits(groups[0][0], q)
        lower, upper = np.empty(q.shape), np.empty(q.shape)
        for m, _, rows in groups:
            lower[rows], upper[rows] = self.limits(m, q[rows])
        return lower, upper

    def _soil_at_full(self, q):
        """The soil's full force at the teeth (N, 3), N, evaluated again only when the swing angles change
        (its direction depends on q[:, 0] alone; the digging cycle holds the swing still)."""
        swing = q[:, 0].tobytes()
        if swing != self._swing:
            self._swing, self._full_force = swing, self.contact.full_force(self.model.chain, q)
        return self._full_force

    def _soil(self, stage, q):
        """The soil force at the simulated teeth (N, 3) N, or None where no tooth is loaded."""
        if self.first is None and self.contact is not None:  # the contact, tested once per step
            loaded = self.soil_factor[stage:stage + 3].any()
            self.in_ground = self.contact.below(self.model.chain, q) if loaded else None
        factor = self.soil_factor[stage]
        if factor == 0.0 or self.in_ground is None:
            return None
        return self.contact.force(self.model.chain, factor, q, self.in_ground, self._soil_at_full(q))

    def _model_torque(self, evaluator, q, v, force, model_v, model_a):
        """The controller's ID(q, v_m, a_m) (n, nq) and the plant's (M, bias) at the same q, or None for a
        method with its own forward dynamics (ABA); bias = ID(q, v, 0, F)."""
        if evaluator.has_own_forward_dynamics:
            return evaluator.inverse_dynamics(q, model_v, model_a), None
        if force is None and self.control.moves_at_measured_velocity:  # one motion: ID(q, v, a) = M a + ID(q, v, 0)
            mass, tau = evaluator.mass_and_inverse_dynamics(q, model_v[None], model_a[None])
            return tau[0], (mass, tau[0] - np.einsum("nij,nj->ni", mass, model_a))
        velocities, accelerations, forces = self._motion_buffers(len(q))
        velocities[0], velocities[1], accelerations[0] = model_v, v, model_a  # accelerations[1] stays 0
        if force is not None:
            forces[1] = force                                                 # forces[0] stays 0
        mass, tau = evaluator.mass_and_inverse_dynamics(q, velocities, accelerations,
                                                        None if force is None else forces)
        return tau[0], (mass, tau[1])

    def _motion_buffers(self, n):
        """(v, a, F) of the two motions of n states, (2, n, nq), (2, n, nq), (2, n, 3): reused stage after
        stage (the backend reads them and keeps nothing); a's and F's rows 1 and 0 stay zero."""
        if self._buffers is None or self._buffers[0].shape[1] != n:
            self._buffers = (np.empty((2, n, self.nq)), np.zeros((2, n, self.nq)), np.zeros((2, n, 3)))
        return self._buffers

    def derivative(self, stage, x):
        nq = self.nq
        q, v = x[:, :nq], x[:, nq:2 * nq]
        self._check(stage, q, v)
        first_stage = self.first is None
        force = self._soil(stage, q)
        feedback, model_v, model_a = self.control.command(self.batch.kp_rows, self.batch.kd_rows, q, v,
                                                          self.q_ref[stage], self.v_ref[stage], self.a_ref[stage])
        groups = self.batch.groups
        if len(groups) == 1:
            model_tau, plant = self._model_torque(groups[0][1], q, v, force, model_v, model_a)
            plants = [plant]
        else:
            model_tau, plants = np.empty(q.shape), []
            for _, evaluator, rows in groups:
                model_tau[rows], plant = self._model_torque(evaluator, q[rows], v[rows],
                                                            None if force is None else force[rows],
                                                            model_v[rows], model_a[rows])
                plants.append(plant)
        command = model_tau if feedback is None else feedback + model_tau
        tau = self._limited(command, stage, q, first_stage)
        if len(groups) == 1:
            a = self._accelerations(groups[0][1], plants[0], q, v, tau, force)
        else:
            a = np.empty(q.shape)
            for (_, evaluator, rows), plant in zip(groups, plants):
                a[rows] = self._accelerations(evaluator, plant, q[rows], v[rows], tau[rows],
                                              None if force is None else force[rows])
        if first_stage:
            self.first = (command, tau, a, force)
        rate = np.empty(x.shape)  # d/dt (q, v, W)
        rate[:, :nq], rate[:, nq:2 * nq] = v, a
        np.einsum("ij,ij->i", tau, v, out=rate[:, -1])
        return rate

    def _limited(self, command, stage, q, first_stage):
        """The command (N, nq) N·m clipped to the actuator limits, evaluated at the step's start every
        ``limits_every`` steps and held in between; the command itself where there are no limits."""
        if self.limits is None:
            return command
        if self.limits_every == 0 or self.held is None or (first_stage and (stage // 2) % self.limits_every == 0):
            self.held = self._limits(q)
        lower, upper = self.held
        return np.minimum(np.maximum(command, lower), upper)

    @staticmethod
    def _accelerations(evaluator, plant, q, v, tau, force):
        if plant is None:
            return evaluator.forward_dynamics(q, v, tau, force)
        mass, bias = plant
        return evaluator.accelerations(mass, tau - bias)


def _broadcast_batch(kp, kd, payload, q0, v0):
    """Every per-trajectory input flattened to (N, ...) rows, and the batch shape."""
    payload = np.asarray(payload, dtype=float)
    shapes = [np.shape(x)[:-1] for x in (kp, kd, q0, v0) if x is not None] + [payload.shape]
    try:
        batch = np.broadcast_shapes(*shapes)
    except ValueError:
        raise StateError("batch", ", ".join(str(s) for s in shapes),
                         "gains, payload and initial states whose batch shapes broadcast together") from None
    n = int(np.prod(batch, dtype=int))

    def rows(x, width):
        return np.broadcast_to(x, batch + ((width,) if width else ())).reshape((n, width) if width else (n,))

    return batch, n, rows


def simulate(model, reference=None, *, controller: str = "pd", method: str = api.FORWARD_DEFAULT_METHOD,
             dt: float = DEFAULT_DT, kp=None, kd=None, frequency=None, payload=0.0, q0=None, v0=None, soil="auto",
             torque_limits="cylinders", limits_dt: float = DEFAULT_LIMITS_DT, record_every=None,
             max_speed: float = DEFAULT_MAX_SPEED):
    """Integrate the machine in closed loop along a reference motion.

    Parameters
    ----------
    model : Model
    reference : None, path, Cycle, Trajectory or Reference
        None: the digging cycle; a path: a CSV of q(t) (see
        :mod:`backhoe.simulation.reference`).
    controller : {"pd", "computed-torque"}
        See :mod:`backhoe.simulation.controllers`.
    method : str
        The dynamics of the plant and of the controller's model terms.
    dt : float
        RK4 step, s, > 0.  The run covers the reference's span in
        ``ceil(span / dt)`` steps (the reference holds still after its end).
    kp, kd : array, shape (nq,) or (..., nq), or a number, optional
        Gains (units of the controller); default: the controller's.
    frequency : float, optional
        Natural frequency of the default gains, rad/s; default 100 rad/s,
        lowered where RK4 at ``dt`` could not integrate the loop stably
        (:mod:`backhoe.simulation.controllers`).
    payload : float or array, shape (...)
        Mass added at the bucket's COM, kg (:mod:`backhoe.simulation.payload`).
    q0, v0 : array, shape (nq,) or (..., nq), optional
        Initial state; default the reference's at its start.
    soil : "auto", "cycle", "none" or SoilContact
        "auto": the cycle's soil profile when the reference is the digging
        cycle, none otherwise.
    torque_limits : "cylinders", None, callable or array (2, nq)
        "cylinders": :func:`backhoe.actuation.joint_torque_limits` where the
        model declares cylinders (``model.actuators``), none otherwise; a
        function of q (N, nq) giving (lower, upper); or constant bounds, N·m.
    limits_dt : float
        s between evaluations of pose-dependent limits, held in between (a
        sample and hold at the rate of a limit scheduler: the cylinders'
        moment arms change little in 10 ms, and evaluating them costs
        several forward-dynamics calls); 0 evaluates them at every RK4 stage.
    record_every : int, optional
        Record the time series every this many steps (default: every
        10 ms); measures use every step.
    max_speed : float
        rad/s; a joint faster than this stops its trajectory as diverged.

    Returns
    -------
    SimulationResult
        Time series of shape ``B + (T, nq)``, ``B`` the broadcast batch shape
        of the gains, payload and initial states.
    """
    dt = _check_dt(dt)
    control = controllers.controller(controller)
    dynamics.backend(method)  # UnknownNameError listing the available ones, before any work
    ref = reference_for(model, reference)
    traj = ref.trajectory
    t0, span = traj.start, traj.duration
    n_steps = max(1, math.ceil(span / dt - 1e-9))
    if record_every is None:
        record_every = max(1, round(DEFAULT_RECORD_DT / dt))
    if int(record_every) != record_every or record_every < 1:
        raise StateError("record_every", repr(record_every), "a whole number of steps >= 1")
    if not (math.isfinite(float(max_speed)) and max_speed > 0):
        raise StateError("max_speed", repr(max_speed), "a speed > 0 rad/s")
    q_grid, v_grid, a_grid = traj.evaluate(t0 + 0.5 * dt * np.arange(2 * n_steps + 1))

    if frequency is not None and not (math.isfinite(float(frequency)) and frequency > 0.0):
        raise StateError("frequency", repr(frequency), "a natural frequency > 0 rad/s")
    default_kp, default_kd, omega = control.default_gains(model, method, q_grid, frequency, dt)
    kp = controllers.gains(kp, "kp", default_kp, model.nq)
    kd = controllers.gains(kd, "kd", default_kd, model.nq)
    q0 = q_grid[0] if q0 is None else api.as_state(q0, "q0", model.nq)
    v0 = v_grid[0] if v0 is None else api.as_state(v0, "v0", model.nq)
    batch_shape, n, rows_of = _broadcast_batch(kp, kd, payload, q0, v0)
    payload_rows = rows_of(np.asarray(payload, dtype=float), 0)
    masses, model_index = np.unique(payload_rows, return_inverse=True)
    models = [with_payload(model, m) for m in masses]

    limits_text, limits = _limits_function(model, torque_limits)
    soil_text, contact = _soil_for(model, ref, soil)
    factor = np.zeros(2 * n_steps + 1) if contact is None else contact.factor(
        t0 + 0.5 * dt * np.arange(2 * n_steps + 1))
    batch = _Batch(models, model_index.reshape(-1), rows_of(kp, model.nq).copy(), rows_of(kd, model.nq).copy(),
                   method)
    loop = _ClosedLoop(model, method, control, batch, (q_grid, v_grid, a_grid, factor), limits, contact)
    loop.max_speed = float(max_speed)
    if not (math.isfinite(float(limits_dt)) and limits_dt >= 0.0):
        raise StateError("limits_dt", repr(limits_dt), "a time >= 0 s")
    loop.limits_every = 0 if limits_dt == 0.0 else max(1, round(limits_dt / dt))
    recorder = Recorder(n, model.nq, n_steps, int(record_every), dt, t0, model.joint_names, batch_shape)
    x = np.concatenate([rows_of(q0, model.nq), rows_of(v0, model.nq), np.zeros((n, 1))], axis=1)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # a blow-up stops its trajectory
        divergences = _run(loop, recorder, batch, x, n_steps, dt, t0, q_grid)
    result = _result(model, models, ref, control, method, dt, recorder, batch, batch_shape, q_grid, v_grid,
                     divergences, limits_text, soil_text, payload_rows)
    result.gain_frequency = None if (kp is not default_kp and kd is not default_kd) else omega
    return result


def _run(loop, recorder, batch, x, n_steps, dt, t0, q_grid):
    """The time loop; returns the divergences."""
    divergences, nq = [], loop.nq
    rows = slice(None)  # all rows running: views, no gathering
    step = 0
    while step <= n_steps and len(batch.rows):
        loop.first = None
        try:
            if step == n_steps:  # the final state: measures and torques, no step
                loop.derivative(2 * step, x)
                recorder.take(step, rows, x, loop.first, q_grid[2 * step], nq)
                break
            x_next = rk4_step(loop.derivative, x, dt, 2 * step, 2 * step + 1, 2 * step + 2)
        except _Diverged as stop:
            time = t0 + 0.5 * dt * stop.stage
            lost = batch.rows[stop.rows]
            for row, (joint, reason) in zip(lost, stop.reasons):
                divergences.append(Divergence(recorder.index(row), time, loop.model.joint_names[joint], reason))
            recorder.close_all(lost, time)
            keep = np.setdiff1d(np.arange(len(batch.rows)), stop.rows)
            x = x[keep]
            batch.select(batch.rows[keep])
            loop.held = None
            rows = batch.rows
            continue
        recorder.take(step, rows, x, loop.first, q_grid[2 * step], nq)
        recorder.steps[rows] = step + 1
        x = x_next
        step += 1
    recorder.close_all(batch.rows, t0 + n_steps * dt)  # saturated until the end
    return divergences


def _result(model, models, ref, control, method, dt, recorder, batch, batch_shape, q_grid, v_grid,
            divergences, limits_text, soil_text, payload_rows):
    steps_recorded = np.array(recorder.steps_recorded)
    time = recorder.t0 + dt * steps_recorded
    nq = model.nq

    def shaped(array):  # (T, N, ...) -> B + (T, ...)
        return np.moveaxis(array, 0, 1).reshape(batch_shape + (len(time),) + array.shape[2:])

    s = recorder.series
    kinetic = np.full(s["work"].shape, np.nan)
    potential = np.full(s["work"].shape, np.nan)
    cylinder = _cylinder_forces(model, s)
    for k, m in enumerate(models):
        rows = np.flatnonzero(batch.model_index == k)
        q, v = s["q"][:, rows], s["v"][:, rows]
        done = np.isfinite(q).all(axis=-1)
        kinetic[:, rows] = np.where(done, kinetic_energy(m, np.where(done[..., None], q, 0.0),
                                                         np.where(done[..., None], v, 0.0), method), np.nan)
        potential[:, rows] = np.where(done, potential_energy(m.chain, np.where(done[..., None], q, 0.0)), np.nan)
    samples = np.maximum(recorder.samples, 1)[:, None]
    return SimulationResult(
        model.name, tuple(model.joint_names), method, control.name, ref.name, dt,
        batch.kp.reshape(batch_shape + (nq,)), batch.kd.reshape(batch_shape + (nq,)),
        payload_rows.reshape(batch_shape), time,
        shaped(s["q"]), shaped(s["v"]), shaped(s["a"]), q_grid[2 * steps_recorded], v_grid[2 * steps_recorded],
        shaped(s["tau"]), shaped(s["tau_command"]), shaped(s["force"]),
        recorder.error_max.reshape(batch_shape + (nq,)),
        np.sqrt(recorder.error_sq / samples).reshape(batch_shape + (nq,)),
        recorder.tau_peak.reshape(batch_shape + (nq,)),
        shaped(kinetic), shaped(potential), shaped(s["work"]),
        recorder.steps.reshape(batch_shape),
        sorted((e for e in recorder.events if e is not None), key=lambda e: (e.start, e.trajectory, e.joint)),
        divergences,
        limits_text, soil_text, None if cylinder is None else shaped(cylinder))


def _cylinder_forces(model, series):
    """Cylinder forces (T, N, 3) N at the recorded samples, where the model has cylinders; else None.

    Virtual work on the applied joint torques (the torques the cylinders
    deliver, after the limits): ``F_c = tau_c / (dl_c/dq_c)``.  The moment
    arms depend on the linkage only, not on a payload.  NaN after a
    trajectory stops.
    """
    if getattr(model, "actuators", None) is None:
        return None
    from backhoe.actuation.api import cylinder_moment_arms, linkage
    from backhoe.actuation.virtual_work import forces_from_torques
    q, tau = series["q"], series["tau"]
    done = np.isfinite(q).all(axis=-1)  # (T, N): samples before any stop
    out = np.full(q.shape[:2] + (3,), np.nan)
    out[done] = forces_from_torques(tau[done], cylinder_moment_arms(model, q[done]), linkage(model)[0].joint_index)
    return out
