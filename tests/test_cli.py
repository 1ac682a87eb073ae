"""The command line: outputs, determinism, and bad input as one line with exit code 2."""

from __future__ import annotations

import csv
import io
import json

import pytest
from conftest import run

import backhoe
from backhoe.cli import main
from backhoe.model import params, presets
from backhoe.paper.state import PAPER_Q


def test_compare_json_has_the_documented_fields(capsys):
    code, out, err = run(capsys, "compare", "--state", "paper", "--load", "paper", "--format", "json")
    assert code == 0 and err == ""
    data = json.loads(out)
    for key in ("joints", "q", "v", "a", "tau", "max_abs_diff", "max_rel_diff", "warnings"):
        assert key in data
    assert data["joints"] == ["swing", "boom", "arm", "bucket"]
    assert data["q"] == list(PAPER_Q)
    assert "pinocchio" in data["tau"]
    expected = backhoe.inverse_dynamics(backhoe.load_model(), PAPER_Q, data["v"], data["a"], method="pinocchio",
                                        tip_force=data["load"]["force_world_N"])
    assert data["tau"]["pinocchio"] == expected.tolist()


def test_compare_outputs_are_deterministic(capsys):
    for fmt in ("json", "csv", "table"):
        first = run(capsys, "compare", "--format", fmt, "--load", "paper")[1]
        assert first == run(capsys, "compare", "--format", fmt, "--load", "paper")[1]


def test_compare_csv_parses(capsys):
    code, out, _ = run(capsys, "compare", "--format", "csv", "--q", "0,0.1,-1,0.2")
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0][:4] == ["joint", "q", "v", "a"] and "tau_pinocchio" in rows[0]
    assert [r[0] for r in rows[1:]] == ["swing", "boom", "arm", "bucket"]
    assert float(rows[2][1]) == 0.1


def test_literal_preset_warns_on_stderr_and_in_json(capsys):
    code, out, err = run(capsys, "compare", "--preset", "patel2014-literal", "--format", "json")
    assert code == 0
    lines = err.strip().splitlines()
    assert len(lines) == 2 and all(line.startswith("warning: link '") for line in lines)
    assert json.loads(out)["warnings"] == [line[len("warning: "):] for line in lines]


def test_urdf_command_refuses_unphysical_unless_allowed(capsys, tmp_path):
    target = tmp_path / "literal.urdf"
    code, _, err = run(capsys, "urdf", "--preset", "patel2014-literal", "-o", str(target))
    (line,) = err.splitlines()  # the findings are in the error line, not repeated as warnings before it
    assert code == 2 and not target.exists()
    assert "boom_link" in line and "bucket_link" in line
    assert line.endswith("pass --allow-unphysical to write it anyway") and "allow_unphysical=True" not in line
    code, _, _ = run(capsys, "urdf", "--preset", "patel2014-literal", "-o", str(target), "--allow-unphysical")
    assert code == 0 and target.read_text().startswith("<?xml")


def test_urdf_command_writes_the_committed_file(capsys):
    from pathlib import Path
    code, out, _ = run(capsys, "urdf")
    assert code == 0
    assert out == (Path(__file__).resolve().parent.parent / "urdf" / "backhoe_patel2014.urdf").read_text()


def test_params_command_writes_a_loadable_file_and_never_overwrites(capsys, tmp_path):
    target = tmp_path / "mine.json"
    assert run(capsys, "params", "-o", str(target))[0] == 0
    assert params.load(target) == presets.preset("patel2014")
    target.write_text("my edits")
    code, _, err = run(capsys, "params", "-o", str(target))
    assert code == 2 and "exists; pass --force" in err and target.read_text() == "my edits"
    assert run(capsys, "params", "-o", str(target), "--force")[0] == 0


def test_params_file_feeds_compare(capsys, tmp_path):
    target = tmp_path / "p.json"
    run(capsys, "params", "-o", str(target))
    by_file = json.loads(run(capsys, "compare", "--params", str(target), "--format", "json")[1])
    by_preset = json.loads(run(capsys, "compare", "--format", "json")[1])
    assert by_file["tau"] == by_preset["tau"]


BAD_INPUT = [  # argv, fragment of the one line on stderr
    (["compare", "--q", "1,2"], "--q: got 2 values ('1,2'), expected 4, one per joint"),
    (["compare", "--q", "0,x,0,0"], "--q: got 'x' in '0,x,0,0', expected 4 comma-separated numbers"),
    (["compare", "--q", "0,nan,0,0"], "--q: got 'nan', expected finite numbers"),
    (["compare", "--v", "0,0,0,0"], "--v and --a need --q"),
    (["compare", "--methods", "magic"], "unknown method 'magic'; available:"),
    (["compare", "--preset", "nope"], "unknown preset 'nope'; available: exactmpc, patel2014, patel2014-literal"),
    (["compare", "--params", "/nonexistent/p.json"], "parameter file /nonexistent/p.json: no such file"),
    (["compare", "--urdf", "/nonexistent/r.urdf"], "URDF /nonexistent/r.urdf: no such file"),
    (["compare", "--soil-force", "abc"], "argument --soil-force: got 'abc', expected a number"),
    (["compare", "--load", "heavy"], "argument --load: invalid choice: 'heavy'"),
    (["compare", "--eta", "0.2"], "--digging-angle and --eta need --soil-force"),
    (["compare", "--frobnicate"], "unrecognized arguments: --frobnicate"),
    (["check", "--samples", "0"], "argument --samples: got 0, expected a whole number from 1 to 10,000,000"),
    (["check", "--samples", "-5"], "argument --samples: got -5, expected a whole number from 1 to 10,000,000"),
    (["check", "--rtol", "-1"], "argument --rtol: got '-1', expected a number > 0"),
    (["urdf", "-o", "/nonexistent/dir/x.urdf"], "cannot write /nonexistent/dir/x.urdf: "
                                                "folder /nonexistent/dir does not exist"),
    (["params", "-o", "/nonexistent/dir/p.json"], "cannot write /nonexistent/dir/p.json: "
                                                  "folder /nonexistent/dir does not exist"),
    (["compare", "--tip-frame", "x"], "--tip-frame goes with --urdf"),
]


@pytest.mark.parametrize("argv, fragment", BAD_INPUT, ids=[" ".join(a) for a, _ in BAD_INPUT])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, fragment):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1, err
    assert fragment in err
    assert "Traceback" not in err
