"""Fixed-step fourth-order Runge-Kutta (RK4), batched over trajectories.

Why RK4 and not ``scipy.integrate.solve_ivp``
---------------------------------------------
* **Batches.**  Every trajectory of a batch advances on the same time grid,
  so one call of the dynamics serves the whole batch at each stage.  An
  adaptive integrator chooses its steps from the error of all components
  together: one stiff trajectory (high gains, a saturating actuator) would
  shrink the steps of all the others, or the batch would have to be split
  into separate solves, one dynamics call per trajectory per stage.
* **Non-smooth right-hand sides.**  Actuator saturation (a clip) and soil
  contact (a force that switches on when the teeth go below the ground)
  make the right-hand side only continuous, or piecewise smooth.  An
  adaptive method rejects and retries steps around every such corner; a
  fixed step crosses it at a predictable cost.
* **Comparable runs.**  The cross-method check integrates the same closed
  loop with each method's forward dynamics; on one fixed grid the runs
  differ only by the dynamics, never by different step-size choices.
* **A controller's clock.**  A digital controller runs at a fixed rate; the
  step ``dt`` is that period's natural counterpart, and the cost of a run is
  known in advance: four dynamics calls per step.

The price is that the accuracy is not controlled automatically: the global
error is O(dt⁴) (halving dt divides it by about 16; tests measure this), so
the user picks dt (1 ms resolves the digging cycle's dynamics and the
default gains by orders of magnitude: their periods are above 0.1 s).
"""

from __future__ import annotations


def rk4_step(derivative, x, dt: float, t_start, t_middle, t_end):
    """One classical RK4 step.

    Parameters
    ----------
    derivative : callable
        ``derivative(t, x)`` -> dx/dt, same shape as ``x``.
    x : ndarray, shape (N, n)
        The states of N trajectories at ``t_start``.
    dt : float
        Step, s.
    t_start, t_middle, t_end : object
        The stage times t, t + dt/2, t + dt as the derivative wants them;
        they are passed to it unchanged (a caller may pass indices into
        precomputed grids of reference values).

    Returns
    -------
    ndarray, shape (N, n)
        The states at ``t_end``.
    """
    k1 = derivative(t_start, x)
    k2 = derivative(t_middle, x + (0.5 * dt) * k1)
    k3 = derivative(t_middle, x + (0.5 * dt) * k2)
    k4 = derivative(t_end, x + dt * k3)
    return x + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
