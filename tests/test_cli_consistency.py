"""One rule for every command: outputs, overwriting, option and key names, and what a comparison compares.

Each test here failed on the code before these rules (say which in its
docstring where it is not obvious): paper was compared at a moving swing,
two outputs could name one file, ``urdf -o`` and ``cycle --csv`` replaced
files silently, ``actuators`` had ``--method`` alone, ``simulate --method``
was taken as ``--methods``, ``simulate``'s CSV named its cylinder columns
``F_cyl_<cylinder>`` and had no pressures, and a 309-digit number broke
``compare``'s table.
"""

from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import run

import backhoe
from backhoe.cli import COMMANDS
from backhoe.cli.parser import build_parser
from backhoe.fileio import OutputFile, write_outputs
from backhoe.model.actuators import CYLINDER_NAMES

README = Path(__file__).resolve().parents[1] / "README.md"
SWINGING = ["--q", "0,0.3,-1.2,-0.8", "--v", "1,0,0,0"]  # the state: the swing turns at 1 rad/s


def assert_one_line_error(code, out, err, *fragments):
    assert "Traceback" not in err, err
    assert (code, out) == (2, ""), (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and " error: " in lines[0], err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def never(*args, **kwargs):
    raise AssertionError("the computation ran before the outputs were checked")


# --------------------------------------------------------------------------
# compare: a method that cannot follow the state


def test_compare_leaves_paper_out_of_the_defaults_when_the_swing_moves(capsys):
    """Before: paper was compared, 51 N·m (4.4 %) away from the others, exit 0, no note."""
    code, out, err = run(capsys, "compare", *SWINGING, "--format", "json")
    data = json.loads(out)
    assert code == 0
    assert "paper" not in data["methods"] and "paper" not in data["tau"]
    assert data["methods"] == ["lagrange_euler", "newton_euler", "pinocchio"]
    note = "paper leaves out the swing and takes it at rest, but the state has v_swing = 1 rad/s"
    assert err == f"warning: {note}: paper left out of the comparison\n"
    assert data["warnings"] == [f"{note}: paper left out of the comparison"]
    assert data["max_rel_diff"] < 1e-12  # the three full methods agree to round-off


def test_compare_leaves_paper_out_when_the_swing_accelerates(capsys):
    code, out, err = run(capsys, "compare", "--q", "0,0.3,-1.2,-0.8", "--a", "0.5,0,0,0", "--format", "csv")
    assert code == 0 and "tau_paper" not in out.splitlines()[0]
    assert "a_swing = 0.5 rad/s²" in err and "paper left out" in err


def test_compare_refuses_paper_named_in_methods_when_the_swing_moves(capsys):
    assert_one_line_error(*run(capsys, "compare", *SWINGING, "--methods", "pinocchio,paper"),
                          "backhoe compare: error: --methods: got paper, which cannot follow this state",
                          "v_swing = 1 rad/s", "leave paper out")


def test_compare_keeps_paper_when_only_the_planar_joints_move(capsys):
    code, out, err = run(capsys, "compare", "--q", "0,0.3,-1.2,-0.8", "--v", "0,1,-0.5,0.2", "--a", "0,1,1,1",
                         "--format", "json")
    data = json.loads(out)
    assert (code, err) == (0, "") and "paper" in data["methods"]
    assert data["max_rel_diff"] < 1e-9  # paper is exact with the swing at rest (docs/DESIGN.md)


def test_a_huge_angle_keeps_the_compare_table_in_columns(capsys):
    """Before: q = 1e308 in "{:.6f}" printed 309 digits and pushed that row's columns out of line."""
    code, out, _ = run(capsys, "compare", "--q", "1e308,0.3,-1.2,-0.8")
    assert code == 0
    lines = out.splitlines()
    rows = lines[1:lines.index(next(line for line in lines if line.startswith("bucket"))) + 1]
    assert len({len(line) for line in rows}) == 1, rows  # header, rule and every joint row: one width
    assert "1.000000e+308" in out


# --------------------------------------------------------------------------
# Outputs: never two on one file, never an existing file without --force


@pytest.mark.parametrize(("command", "argv", "report"), [
    ("cycle", ["--samples", "5", "--csv", "same.png", "--plot", "same.png"], "cycle_report"),
    ("simulate", ["--dt", "0.05", "--csv", "./s.png", "--plot", "s.png"], "simulate_report"),
])
def test_two_outputs_on_one_file_are_refused_before_the_computation(capsys, tmp_path, monkeypatch, command, argv,
                                                                    report):
    """Before: both were written (the CSV replaced by PNG bytes), two "wrote" lines, exit 0."""
    pytest.importorskip("matplotlib")  # without it, the install hint comes first
    from backhoe.cli import motion
    monkeypatch.setattr(motion, report, never)
    monkeypatch.chdir(tmp_path)
    assert_one_line_error(*run(capsys, command, *argv), f"backhoe {command}: error: --plot and --csv: "
                          "two outputs name one file", "expected a different file for each")
    assert not list(tmp_path.iterdir())


def test_write_outputs_refuses_one_path_twice(tmp_path, capsys):
    path = tmp_path / "a.csv"
    with pytest.raises(backhoe.BackhoeError, match="two outputs name one file"):
        write_outputs([OutputFile(str(path), "x"), OutputFile(str(tmp_path / "." / "a.csv"), "y")])
    assert not path.exists() and capsys.readouterr() == ("", "")


WRITERS = {  # command -> (argv writing FILE, the report function replaced to prove the check comes first, or None)
    "urdf": (["-o", "FILE.urdf"], None),
    "params": (["-o", "FILE.json"], None),
    "cycle": (["--samples", "5", "--csv", "FILE.csv"], "cycle_report"),
    "simulate": (["--dt", "0.05", "--csv", "FILE.csv"], "simulate_report"),
    "toolforces": (["--samples", "31", "--plot", "FILE.png"], "toolforces_report"),
}


def _existing_output(tmp_path, argv):
    name = next(a for a in argv if a.startswith("FILE"))
    path = tmp_path / name
    path.write_text("the user's file\n")
    return path, [str(path) if a == name else a for a in argv]


@pytest.mark.parametrize("command", sorted(WRITERS))
def test_every_command_refuses_an_existing_output_without_force(capsys, tmp_path, monkeypatch, command):
    """Before: urdf, cycle, simulate and toolforces replaced the file silently; params alone refused."""
    argv, report = WRITERS[command]
    if "--plot" in argv:
        pytest.importorskip("matplotlib")
    if report is not None:
        from backhoe.cli import actuation, motion
        monkeypatch.setattr(actuation if command == "toolforces" else motion, report, never)
    path, argv = _existing_output(tmp_path, argv)
    option = "--output" if command in ("urdf", "params") else argv[argv.index(str(path)) - 1]
    assert_one_line_error(*run(capsys, command, *argv),
                          f"backhoe {command}: error: {option}: {path} exists; pass --force to overwrite it")
    assert path.read_text() == "the user's file\n"


@pytest.mark.parametrize("command", sorted(WRITERS))
def test_every_command_overwrites_with_force(capsys, tmp_path, command):
    argv, _ = WRITERS[command]
    if "--plot" in argv:
        pytest.importorskip("matplotlib")
    path, argv = _existing_output(tmp_path, argv)
    extra = ["--allow-unphysical"] if command == "urdf" else []
    code, _, err = run(capsys, command, *argv, *extra, "--force")
    assert code == 0, err
    assert f"wrote {path}" in err and path.read_bytes() != b"the user's file\n"


# --------------------------------------------------------------------------
# Option names


def test_no_command_accepts_an_abbreviated_option():
    """argparse's allow_abbrev is off on the parser and every subcommand."""
    parser = build_parser(COMMANDS)
    subparsers = next(a for a in parser._actions if a.dest == "command").choices
    assert parser.allow_abbrev is False
    assert {name: p.allow_abbrev for name, p in subparsers.items()} == dict.fromkeys(COMMANDS, False)


def test_simulate_method_is_not_taken_for_methods(capsys):
    """Before: ``--method paper`` ran as ``--methods paper``."""
    code, out, err = run(capsys, "simulate", "--method", "paper")
    assert (code, out) == (2, "") and "unrecognized arguments: --method paper" in err


def test_check_samples_must_be_spelled_out(capsys):
    code, out, err = run(capsys, "check", "--sample", "5")
    assert (code, out) == (2, "") and "unrecognized arguments: --sample 5" in err


def test_actuators_takes_methods_with_one_method(capsys):
    """Before: ``--methods`` was unknown to actuators (exit 2)."""
    code, out, err = run(capsys, "actuators", "--methods", "pinocchio", "--format", "json")
    assert (code, err) == (0, "")
    assert json.loads(out)["method"] == "pinocchio"


def test_actuators_method_still_works_and_says_it_is_deprecated(capsys):
    code, old, err = run(capsys, "actuators", "--method", "pinocchio", "--format", "json")
    assert code == 0 and err == "warning: --method is deprecated; use --methods\n"
    _, new, _ = run(capsys, "actuators", "--methods", "pinocchio", "--format", "json")
    old_data, new_data = json.loads(old), json.loads(new)
    assert old_data.pop("warnings") == ["--method is deprecated; use --methods"]
    assert new_data.pop("warnings") == [] and old_data == new_data


@pytest.mark.parametrize(("argv", "fragment"), [
    (["--methods", "pinocchio,paper"], "--methods: got 'pinocchio,paper', expected one method"),
    (["--method", "pinocchio,paper"], "--method: got 'pinocchio,paper', expected one method"),
    (["--methods", "pinocchio", "--method", "paper"], "give --methods, not both"),
    (["--methods", "nonsense"], "nonsense"),
])
def test_actuators_refuses_anything_but_one_method(capsys, argv, fragment):
    assert_one_line_error(*run(capsys, "actuators", *argv), fragment)


# --------------------------------------------------------------------------
# JSON keys carry their unit; the old bare ones stay readable for one version


def test_actuators_json_keys_carry_their_unit_beside_the_deprecated_bare_ones(capsys):
    """Before: ``cylinders.boom.length``, ``force``, ``pins`` ... without a unit, unlike every other command."""
    data = json.loads(run(capsys, "actuators", "--format", "json")[1])
    suffixed = {"length": "length_m", "velocity": "velocity_m_s", "moment_arm": "moment_arm_m", "force": "force_N",
                "pressure_head": "pressure_head_Pa", "pressure_rod": "pressure_rod_Pa", "flow": "flow_m3_s",
                "power": "power_W"}
    for name in CYLINDER_NAMES:
        cylinder = data["cylinders"][name]
        assert {old: cylinder[old] for old in suffixed} == {old: cylinder[new] for old, new in suffixed.items()}
    for old, new in (("tip_force", "tip_force_N"), ("force_balance", "force_balance_N"), ("pins", "pin_forces_N")):
        assert data[old] == data[new] and data["deprecated_keys"][old] == new
    assert data["deprecated_keys"]["cylinders.<cylinder>.length"] == "cylinders.<cylinder>.length_m"


def test_toolforces_json_keys_carry_their_unit_beside_the_deprecated_bare_ones(capsys):
    data = json.loads(run(capsys, "toolforces", "--samples", "31", "--format", "json")[1])
    for old, new in (("working_pressure", "working_pressure_Pa"), ("arm_angles", "arm_angles_rad"),
                     ("bucket_angles", "bucket_angles_rad")):
        assert data[old] == data[new] and data["deprecated_keys"][old] == new


UNIT_SUFFIX = re.compile(r"_(m|m_s|rad|rad_s|rad_s2|s|N|Nm|Pa|m3_s|W|J|kg|deg)$")
BARE = {"q", "v", "a", "tau", "kp", "kd", "abs", "rel", "magnitude", "scale", "max_abs_diff", "max_rel_diff",
        "samples", "steps", "seed", "rtol"}  # the Conventions' names, the gains, dimensionless numbers


def _unlabelled_numbers(value, skip, path=""):
    """(path, key) of every key that holds a number or a list of numbers and says no unit.

    An object under a key with a unit (``force_balance_N``: cylinder -> N)
    carries it for its entries; the deprecated keys (``skip``) are not read.
    """
    for key, item in value.items():
        if key in skip or key in BARE or UNIT_SUFFIX.search(key):
            continue
        if isinstance(item, dict):
            yield from _unlabelled_numbers(item, skip, f"{path}.{key}")
        elif isinstance(item, (int, float)) and not isinstance(item, bool) or (
                isinstance(item, list) and item and all(isinstance(x, (int, float)) for x in item)):
            yield path, key


@pytest.mark.parametrize("argv", [["actuators"], ["toolforces", "--samples", "31"]])
def test_the_renamed_commands_follow_the_one_key_convention(capsys, argv):
    """Every number's key (the deprecated ones aside) ends in its unit or is one of the named bare ones."""
    data = json.loads(run(capsys, *argv, "--format", "json")[1])
    deprecated = {key.rsplit(".", 1)[-1] for key in data.pop("deprecated_keys")}
    assert list(_unlabelled_numbers(data, deprecated | {"bucket_max_over_paper"})) == []  # a ratio


# --------------------------------------------------------------------------
# CSV: one naming of the cylinder columns


def _csv(text):
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array(rows[1:], dtype=float)


def test_simulate_csv_names_cylinder_columns_as_cycle_does_and_adds_the_pressures(capsys, tmp_path):
    """Before: ``F_cyl_<cylinder>`` and no pressures; cycle wrote ``F_<cylinder>``, ``p_head_``, ``p_rod_``."""
    sim, cyc = tmp_path / "s.csv", tmp_path / "c.csv"
    assert run(capsys, "simulate", "--dt", "0.05", "--csv", sim)[0] == 0
    assert run(capsys, "cycle", "--samples", "5", "--csv", cyc)[0] == 0
    sim_header, sim_values = _csv(sim.read_text())
    cyc_header, _ = _csv(cyc.read_text())
    cylinder_columns = [c for c in cyc_header if c.startswith(("F_", "p_head_", "p_rod_"))]
    assert len(cylinder_columns) == 9  # patel2014 declares bores on all three cylinders
    assert set(cylinder_columns) <= set(sim_header)
    for name in CYLINDER_NAMES:  # the deprecated name, last, is the same column
        np.testing.assert_array_equal(sim_values[:, sim_header.index(f"F_cyl_{name}")],
                                      sim_values[:, sim_header.index(f"F_{name}")])
    # a pushing force loads the head side: p_head = (F + p_back A_rod) / A_head (backhoe.actuation.hydraulics)
    model = backhoe.load_model("patel2014")
    boom = model.actuators.cylinders["boom"]
    f, p_head = sim_values[:, sim_header.index("F_boom")], sim_values[:, sim_header.index("p_head_boom")]
    area_head = np.pi * boom.bore ** 2 / 4
    area_rod = area_head - np.pi * boom.rod_diameter ** 2 / 4
    push = f > 0
    assert push.any()
    np.testing.assert_allclose(p_head[push], (f[push] + boom.back_pressure * area_rod) / area_head, rtol=1e-12)


# --------------------------------------------------------------------------
# README


def test_the_readme_says_the_compiler_free_install_needs_a_clean_checkout():
    text = " ".join(README.read_text(encoding="utf-8").split())
    sentence = text[text.index("CC=false pip install ."):][:300]
    assert "clean checkout" in sentence and "build folder left behind" in sentence
