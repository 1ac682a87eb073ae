"""The sampled commands in bounded memory: `cycle` in chunks, `toolforces` on a bounded grid, their ranges.

The expected figures of the chunked evaluations are those of the same
evaluation in one chunk (how both commands computed them before), so a
difference in chunking shows as a difference in bytes.
"""

from __future__ import annotations

import importlib
import io
import subprocess
import sys

import numpy as np
import pytest
from conftest import run

import backhoe
from backhoe.progress import Progress
from backhoe.reports import cycle as cycle_module
from backhoe.reports import cycle_eval
from backhoe.reports.report import to_csv, to_json

tf = importlib.import_module("backhoe.actuation.tool_forces")  # the package's name is the function
BAD_SAMPLES = [0, -3, 2.5, "10", True, 10**9]


@pytest.fixture(scope="module")
def model():
    return backhoe.load_model("patel2014")


def _cycle(model, samples, csv_path=None):
    report = cycle_module.cycle_report(model, ["newton_euler", "lagrange_euler"], samples, csv_path=csv_path,
                                       progress=Progress(enabled=False))
    return report


# --------------------------------------------------------------------------
# cycle: chunks give the figures of one chunk, byte for byte


def test_sample_times_are_linspace_float_for_float():
    for samples, first, stop in [(2, 0, 2), (200, 0, 200), (1001, 0, 500), (1001, 500, 1001), (7, 3, 7)]:
        expected = np.linspace(0.0, 13.07, samples)[first:stop]
        assert np.array_equal(cycle_eval.sample_times(0.0, 13.07, samples, first, stop), expected)


def test_cycle_in_chunks_equals_cycle_in_one_chunk(model, monkeypatch, tmp_path):
    samples = 1234
    whole = _cycle(model, samples, tmp_path / "whole.csv")  # 1234 < CHUNK_SAMPLES: one chunk
    monkeypatch.setattr(cycle_eval, "CHUNK_SAMPLES", 500)
    chunked = _cycle(model, samples, tmp_path / "chunked.csv")
    assert to_json(chunked.data) == to_json(whole.data | {"files": {"csv": str(tmp_path / "chunked.csv")}})
    assert chunked.table == whole.table
    assert to_csv(chunked.rows) == to_csv(whole.rows)
    assert (tmp_path / "chunked.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()


def test_the_plot_draws_every_kth_sample_and_says_so(model, monkeypatch):
    monkeypatch.setattr(cycle_eval, "KEPT_SAMPLES", 50)
    monkeypatch.setattr(cycle_eval, "CHUNK_SAMPLES", 500)
    result = cycle_eval.evaluate_cycle(model, ["newton_euler"], 1000)
    assert result.samples == 1000 and result.stride == 21  # ceil(999 / 49)
    full = np.linspace(result.cycle.trajectory.start, result.cycle.trajectory.end, 1000)
    assert np.array_equal(result.time, np.append(full[::21], full[-1]))  # every 21st and the last
    assert result.decimation == "every 21th of the 1,000 samples and the last (49 points)"
    assert "drawn: every 21th" in result.subtitle


def test_an_interrupted_csv_leaves_the_target_as_it_was(model, monkeypatch, tmp_path):
    target = tmp_path / "c.csv"
    target.write_text("before\n", encoding="utf-8")
    monkeypatch.setattr(cycle_eval, "CHUNK_SAMPLES", 500)
    calls = []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return np.zeros((len(args[2][0]), 4))
    monkeypatch.setattr(cycle_eval, "_torques", failing)
    with pytest.raises(KeyboardInterrupt):
        _cycle(model, 1200, target)
    assert target.read_text(encoding="utf-8") == "before\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.csv"]  # no temporary left


def test_format_csv_beyond_the_rows_held_in_memory_is_refused_up_front(capsys):
    samples = cycle_module.ROWS_IN_MEMORY + 1
    code, out, err = run(capsys, "cycle", "--samples", str(samples), "--format", "csv")
    assert (code, out) == (2, "")
    assert "--format csv: 100,001 samples would hold about" in err and "--csv FILE" in err
    assert len(err.strip().splitlines()) == 1


def test_progress_names_the_samples_on_a_terminal(model):
    class Terminal(io.StringIO):
        def isatty(self):
            return True
    stream = Terminal()
    cycle_eval.evaluate_cycle(model, ["newton_euler"], 1200, progress=Progress(stream))
    assert "cycle: newton_euler (1/1)   0% of 1,200 samples" in stream.getvalue()


# --------------------------------------------------------------------------
# cycle: one range, stated and checked


def test_cycle_help_and_check_state_one_range(capsys):
    help_text = " ".join(run(capsys, "cycle", "--help")[1].split())
    assert "time samples, 2 to 10,000,000" in help_text
    for bad in ("1", "10000001", "2.5", "many"):
        code, out, err = run(capsys, "cycle", "--samples", bad)
        assert code == 2 and "expected a whole number of time samples from 2 to 10,000,000" in err


@pytest.mark.parametrize("samples", BAD_SAMPLES + [1])
def test_evaluate_cycle_names_bad_samples(model, samples):
    with pytest.raises(backhoe.StateError, match=r"^samples: got .*, expected a whole number of time samples "
                                                 r"from 2 to 10,000,000$"):
        cycle_eval.evaluate_cycle(model, ["newton_euler"], samples)


# --------------------------------------------------------------------------
# toolforces: a bounded grid, a minimum with its reason, named errors


@pytest.mark.parametrize("samples", BAD_SAMPLES + [1, 30, 1002])
def test_tool_forces_names_bad_samples(model, samples):
    with pytest.raises(backhoe.StateError, match=r"^samples: got .*, expected a whole number of angles per joint "
                                                 r"range from 31 to 361 \(fewer step over the maxima"):
        backhoe.tool_forces(model, samples=samples)


def test_toolforces_cli_refuses_too_few_samples_and_the_help_says_the_range(capsys):
    code, out, err = run(capsys, "toolforces", "--samples", "1")
    assert (code, out) == (2, "") and "from 31 to 361 (fewer step over the maxima" in err
    assert "angles per joint range, 31 to 361" in " ".join(run(capsys, "toolforces", "--help")[1].split())


def test_the_smallest_grid_is_within_a_thousandth_of_a_fine_one(model):
    """The reason for MIN_GRID (module docstring of backhoe.actuation.tool_forces): the finest grid as reference."""
    fine = tf.tool_forces_of(*_ranges(model), samples=tf.MAX_GRID)
    coarse = backhoe.tool_forces(model, samples=tf.MIN_GRID)
    for name in ("bucket_max", "arm_max", "arm_max_full_radius"):
        assert getattr(coarse, name) == pytest.approx(getattr(fine, name), rel=1e-3), name


def _ranges(model):
    geometry, actuators = tf.linkage(model)
    arm, bucket = (model.chain.joints[i].limits for i in geometry.joint_index[1:])
    return geometry, actuators, (arm.lower, arm.upper), (bucket.lower, bucket.upper)


def test_tool_forces_keep_memory_linear_in_samples(model):
    result = backhoe.tool_forces(model, samples=351)
    held = sum(value.nbytes for value in vars(result).values() if isinstance(value, np.ndarray))
    assert held == 5 * 351 * 8  # five arrays of 351 angles: nothing of the 351 x 351 grid


def test_the_blockwise_maximum_is_the_grid_maximum(model, monkeypatch):
    monkeypatch.setattr(tf, "GRID_BLOCK", 1000)  # 5 rows of 181 at a time
    result = backhoe.tool_forces(model)
    grid = result.arm_force
    i, j = np.unravel_index(int(np.argmax(grid)), grid.shape)
    assert result.arm_max == grid[i, j]
    assert result.arm_max_angles == (float(result.arm_angles[i]), float(result.bucket_angles[j]))


def test_tool_forces_of_one_pose_still_allowed(model):
    geometry, actuators, arm, bucket = _ranges(model)
    result = tf.tool_forces_of(geometry, actuators, (arm[0], arm[0]), (bucket[0], bucket[0]), samples=1)
    assert result.arm_force.shape == (1, 1)
    with pytest.raises(backhoe.StateError, match="from 1 to 361"):
        tf.tool_forces_of(geometry, actuators, arm, bucket, samples=0)


# --------------------------------------------------------------------------
# Peak memory, measured in a child process


def _peak_rss_mb(*argv) -> float:
    code = ("import resource, sys; from backhoe.cli import main; sys.argv = ['backhoe'] + sys.argv[1:]; "
            "code = main(); print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss); sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    return int(done.stdout.strip().splitlines()[-1]) / 1024  # ru_maxrss is in KiB on Linux


@pytest.mark.slow  # about 30 s
def test_cycle_memory_does_not_grow_with_samples(tmp_path):
    """500,000 samples with the CSV streamed: the old code held every sample and every row (about 1 GB)."""
    peak = _peak_rss_mb("cycle", "--samples", "500000", "--methods", "newton_euler", "--format", "json",
                        "--csv", str(tmp_path / "c.csv"))
    assert peak < 500, f"{peak:.0f} MB"  # 165-350 MB measured here, whatever the count
    assert sum(1 for _ in open(tmp_path / "c.csv", encoding="utf-8")) == 500_001


@pytest.mark.slow  # about 12 s
def test_toolforces_at_its_largest_grid_stays_under_half_a_gigabyte():
    peak = _peak_rss_mb("toolforces", "--samples", str(tf.MAX_GRID), "--format", "csv")
    assert peak < 500, f"{peak:.0f} MB"
