"""``simulate`` sized before it runs, comparing methods under one loop, and warning where its numbers mislead.

Each test reproduces a defect of the code before this change (named in its
docstring): a traceback, a silent run of hours or gigabytes, a comparison
under different gains, a misleading header, a failure without a warning.
"""

from __future__ import annotations

import importlib
import json
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import load_named, run

import backhoe
from backhoe.exceptions import StateError
from backhoe.motion.trajectory import Trajectory, paper_cycle, through_waypoints
from backhoe.reports import simulate as simulate_reports
from backhoe.reports.simulate import AGREEMENT_RAD, simulate_report
from backhoe.simulation import budget
from backhoe.simulation.reference import Reference

simulate_module = importlib.import_module("backhoe.simulation.simulate")  # the name is also the function
CYCLE_S = 13.07  # the digging cycle's span (backhoe.motion.trajectory.paper_cycle)


@pytest.fixture(scope="module")
def bh():
    return load_named("patel2014")


def assert_one_line_error(code, out, err, *fragments):
    assert "Traceback" not in err, err
    assert (code, out) == (2, ""), (code, out, err)
    assert len(err.strip().splitlines()) == 1, err
    for fragment in fragments:
        assert fragment in err, err


def swinging_reference(amplitude_rad=0.5) -> Reference:
    """The digging cycle's boom, arm and bucket with a swing from 0 to ``amplitude_rad`` and back over 2 s."""
    cycle = paper_cycle().trajectory
    times = np.linspace(cycle.start, cycle.start + 2.0, 5)
    swing = through_waypoints(times, [0.0, amplitude_rad, 0.0, -amplitude_rad, 0.0])
    return Reference(Trajectory(cycle.joint_names, (swing,) + tuple(cycle.paths[1:])), "swinging cycle")


# --------------------------------------------------------------------------
# Runs sized up front: steps and memory


@pytest.mark.parametrize("dt", [1e-300, 1e-9, 1e-7])
def test_a_step_count_beyond_the_limit_is_refused_naming_dt_and_the_dt_that_fits(bh, dt):
    """Before: 1e-300 raised numpy's "Maximum allowed size exceeded", 1e-7 was killed at 24 GB."""
    with pytest.raises(StateError, match=r"dt: got .* RK4 steps over the reference's 13.07 s\), expected at most "
                                         r"1,000,000 steps per run: dt >= 1.307e-05 s"):
        backhoe.simulate(bh, dt=dt)


def test_a_step_longer_than_a_tenth_of_the_reference_is_refused(bh):
    """Before: --dt 20 took one step over the 13.07 s cycle and exited 0 with a bucket error of 4.6 rad."""
    with pytest.raises(StateError, match=r"dt: got 20.0 s \(1 step over the reference's 13.07 s\), expected at "
                                         r"least 10 steps: dt <= 1.307 s"):
        backhoe.simulate(bh, dt=20.0)


def test_the_smallest_allowed_dt_is_the_span_over_max_steps():
    """1.307e-5 s over the 13.07 s cycle is exactly 1,000,000 steps: allowed; one step more is not."""
    assert budget.check_steps(CYCLE_S, CYCLE_S / budget.MAX_STEPS) == budget.MAX_STEPS
    with pytest.raises(StateError, match="1,000,001 RK4 steps"):
        budget.check_steps(CYCLE_S, CYCLE_S / (budget.MAX_STEPS + 0.5))


def test_records_beyond_the_memory_budget_are_refused_with_the_estimate(bh):
    """653,500 steps x 3 trajectories, every step recorded: RunSize.bytes estimates 0.29 GB of grid and 424 bytes
    per sample and trajectory (53 floats), 1.12 GB in all; the 0.71 GB the grid leaves fit record_every >= 2."""
    with pytest.raises(StateError, match=r"record_every: got 1 \(653,501 recorded samples x 3 trajectories and "
                                         r"653,500 steps: about 1.12 GB\), expected a run within 1 GB: "
                                         r"record_every >= 2 steps, or a larger dt"):
        backhoe.simulate(bh, dt=2e-5, record_every=1, payload=[0.0, 10.0, 20.0])


def test_a_reference_in_milliseconds_is_refused_up_front(capsys, tmp_path):
    """Before: the cycle with its time column in ms (13,070 s, 3.6 h) ran silently for hours."""
    cycle = paper_cycle().trajectory
    t = np.linspace(cycle.start, cycle.start + cycle.duration, 60)
    q = cycle.evaluate(t)[0]
    path = tmp_path / "ms.csv"
    rows = [f"{1e3 * float(ti)!r}," + ",".join(repr(float(x)) for x in row) for ti, row in zip(t, q)]
    path.write_text("\n".join(["t," + ",".join(f"q_{j}" for j in cycle.joint_names)] + rows) + "\n")
    assert_one_line_error(*run(capsys, "simulate", "--reference", path),
                          "dt: got 0.001 s (13,070,000 RK4 steps over the reference's 1.307e+04 s)",
                          "is the reference's time column in seconds?")


def test_the_cli_states_the_step_limit_for_a_tiny_dt(capsys):
    """Before: --dt 1e-9 said "out of memory; use fewer --samples" (simulate has no --samples)."""
    assert_one_line_error(*run(capsys, "simulate", "--dt", "1e-9"), "backhoe simulate: error: dt: got 1e-09 s",
                          "at most 1,000,000 steps per run")


# --------------------------------------------------------------------------
# Options that are not numbers of the right kind


def test_dt_true_is_not_one_second(bh):
    """Before: simulate(dt=True) ran with dt = 1 s (float(True))."""
    with pytest.raises(StateError, match=r"dt: got True, expected a time step > 0 s"):
        backhoe.simulate(bh, dt=True)


def test_a_huge_frequency_is_refused_not_an_overflow(bh, capsys):
    """Before: --frequency 1e300 raised OverflowError from ω² in the default gains."""
    with pytest.raises(StateError, match=r"frequency: got 1e\+300, expected a natural frequency > 0, at most "
                                         r"1e\+06 rad/s"):
        backhoe.simulate(bh, dt=0.05, frequency=1e300)
    assert_one_line_error(*run(capsys, "simulate", "--frequency", "1e300"), "frequency: got 1e+300")


def test_a_torque_limits_string_other_than_cylinders_is_refused(bh):
    """Already refused by SimulationOptions on the starting code (kept as a regression test)."""
    with pytest.raises(StateError, match=r"torque_limits: got 'foo', expected 'cylinders', None, a function"):
        backhoe.simulate(bh, dt=0.05, torque_limits="foo")


@pytest.mark.parametrize("limits, what", [
    (lambda q: (np.zeros(3), np.ones(3)), r"shapes \(\(3,\), \(3,\)\)"),
    (lambda q: (np.full(4, np.nan), np.ones(4)), "NaN"),
    (lambda q: (np.ones(4), -np.ones(4)), "lower > upper"),
    (lambda q: 5.0, "a value of type float"),
])
def test_a_limits_function_returning_the_wrong_thing_is_named(bh, limits, what):
    """Before: a raw broadcast error, or "inputs are too large for float64" for NaN."""
    with pytest.raises(StateError, match=rf"torque_limits: got {what} from the function, expected a function of q"):
        backhoe.simulate(bh, dt=0.05, torque_limits=limits)


@pytest.mark.parametrize("value", ["-inf", "-1e-3", "-nan"])
def test_a_negative_number_reaches_the_range_check(capsys, value):
    """Before: argparse took "-inf" and "-1e-3" for options: "argument --dt: expected one argument"."""
    code, out, err = run(capsys, "simulate", "--dt", value)
    assert_one_line_error(code, out, err, f"argument --dt: got {value!r}, expected a")
    assert "expected one argument" not in err


# --------------------------------------------------------------------------
# Comparisons that compare


def test_several_methods_run_the_loop_of_the_first_methods_gains(bh):
    """Before: at dt = 0.005 paper's default gains (13.87 rad/s) differed from pinocchio's (11.32), and the runs
    differed by 3.12 rad, exit 1.  With one set of gains they agree within AGREEMENT_RAD (the digging cycle
    holds the swing still, which paper models as still)."""
    report = simulate_report(bh, ("pinocchio", "paper"), "pd", 0.005)
    assert report.data["others"]["paper"]["joints"]["bucket"]["kp"] == report.data["joints"]["bucket"]["kp"]
    assert report.data["method_differences"]["pinocchio vs paper"]["q_rad"] <= AGREEMENT_RAD
    assert not report.failed


def test_paper_is_refused_for_a_reference_that_moves_the_swing(bh):
    """Before: paper 'tracked' a ±0.5 rad swing with a 500 mrad error and 322,690 N·m, exit 0.  The travel,
    1.124 rad, is the quintic spline's through 0, 0.5, 0, -0.5, 0 (it overshoots the waypoints)."""
    with pytest.raises(StateError, match=r"method: got 'paper', expected a method that models joint swing: the "
                                         r"reference moves it over 1.124 rad, and 'paper' holds it at rest"):
        backhoe.simulate(bh, swinging_reference(), method="paper", dt=0.01)
    with pytest.raises(StateError, match="'paper' holds it at rest"):  # refused before any method runs
        simulate_report(bh, ("pinocchio", "paper"), "pd", 0.01, reference=swinging_reference())


# --------------------------------------------------------------------------
# Warnings and the header


def test_lowered_gains_and_failed_tracking_are_warned(bh, capsys):
    """Before: --dt 0.01 ended with a bucket error of 2.23 rad, gains lowered to 11.32 rad/s, and no warning
    (2.23 rad and 11.32 rad/s: this run; the rule is controllers.stable_frequency)."""
    result = backhoe.simulate(bh, dt=0.01)
    assert result.warnings[0].startswith("default gains lowered from 100 to 11.32 rad/s")
    assert "tracking failed at joint bucket: error up to 2.233 rad, beyond 0.1 rad" in result.warnings
    code, out, err = run(capsys, "simulate", "--dt", "0.01", "--format", "json")
    assert "warning: default gains lowered" in err and "warning: tracking failed at joint bucket" in err
    assert json.loads(out)["warnings"] == result.warnings


def test_gains_given_by_frequency_are_not_warned_as_lowered(bh):
    result = backhoe.simulate(bh, dt=0.01, frequency=5.0)
    assert not any("lowered" in w for w in result.warnings)


def test_the_header_after_a_divergence_states_the_steps_taken(capsys):
    """Before: the header still said "1307 RK4 steps ... over 13.070 s" after the run stopped.  Unlimited torques
    at 100 rad/s and dt = 0.01 s diverge (RK4 cannot integrate those poles: see controllers.stable_frequency)."""
    code, out, err = run(capsys, "simulate", "--dt", "0.01", "--frequency", "100", "--torque-limits", "none")
    assert code == 1
    header = out.splitlines()[1]
    assert " of 1307 RK4 steps of dt = 0.01 s, stopped at t = " in header and header.endswith("of 13.070 s")


def test_one_step_is_singular():
    """Before: "1 RK4 steps"."""
    one = SimpleNamespace(time=np.array([0.0, 0.5]), dt=0.5, steps=np.array(1), divergences=[])
    assert simulate_reports._steps_text(one) == "1 RK4 step of dt = 0.5 s over 0.500 s"


def test_progress_is_shown_for_a_long_run_and_not_for_a_short_one(bh, monkeypatch):
    """A run shorter than PROGRESS_AFTER_S shows nothing; with the delay at 0 every step may report."""
    lines = []
    backhoe.simulate(bh, dt=0.05, progress=lines.append)
    assert lines == []
    monkeypatch.setattr(simulate_module, "PROGRESS_AFTER_S", 0.0)
    monkeypatch.setattr(simulate_module, "PROGRESS_EVERY_S", 0.0)
    backhoe.simulate(bh, dt=0.01, progress=lines.append)
    assert lines and lines[0].startswith("simulate pinocchio: step 64 of 1,307 (4%), about ")
