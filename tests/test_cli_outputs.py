"""Output files of every command (one ``write_outputs``), the ``--plot`` rule, and a light ``import backhoe.cli``."""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import run

import backhoe
from backhoe.fileio import OutputFile, write_outputs

PLOT_COMMANDS = {  # command -> a fast argv besides --plot
    "cycle": ["--samples", "5"],
    "toolforces": ["--samples", "31"],  # the smallest allowed
    "simulate": ["--dt", "0.05"],
}


def assert_one_line_error(code, out, err, *fragments):
    assert "Traceback" not in err, err
    assert (code, out) == (2, ""), (code, out, err)
    assert len(err.strip().splitlines()) == 1, err
    for fragment in fragments:
        assert fragment in err, err


# --------------------------------------------------------------------------
# write_outputs


def test_write_outputs_writes_each_file_and_says_so_on_stderr_in_order(tmp_path, capsys):
    text, png = tmp_path / "a.csv", tmp_path / "b.png"
    write_outputs([OutputFile(str(text), "t,é\n"), OutputFile(str(png), b"\x89PNG")])
    assert text.read_bytes() == "t,é\n".encode()  # text as UTF-8
    assert png.read_bytes() == b"\x89PNG"
    out, err = capsys.readouterr()
    assert out == ""
    assert err == f"wrote {text}\nwrote {png}\n"


def test_write_outputs_refuses_a_directory_and_writes_none_of_the_files(tmp_path, capsys):
    folder = tmp_path / "out"
    folder.mkdir()
    first = tmp_path / "first.csv"
    with pytest.raises(backhoe.BackhoeError, match=f"^cannot write {folder}: it is a directory, expected a file name$"):
        write_outputs([OutputFile(str(first), "x"), OutputFile(str(folder), b"y")])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # first.csv too: every path is checked first
    assert not list(folder.iterdir())
    assert capsys.readouterr() == ("", "")


@pytest.mark.parametrize("command", sorted(PLOT_COMMANDS))
def test_an_unwritable_output_is_refused_before_the_computation(capsys, tmp_path, monkeypatch, command):
    """The report function is replaced by one that fails the test: the path is refused before it runs."""
    from backhoe.cli import actuation, motion
    module, report = {"cycle": (motion, "cycle_report"), "simulate": (motion, "simulate_report"),
                      "toolforces": (actuation, "toolforces_report")}[command]

    def never(*args, **kwargs):
        raise AssertionError("the computation ran before the output path was checked")

    monkeypatch.setattr(module, report, never)
    option = "--plot" if command == "toolforces" else "--csv"
    name = "p.png" if option == "--plot" else "c.csv"
    if option == "--plot":
        pytest.importorskip("matplotlib")  # without it, the install hint comes first
    target = tmp_path / "missing" / name
    assert_one_line_error(*run(capsys, command, *PLOT_COMMANDS[command], option, target),
                          f"backhoe {command}: error: cannot write {target}: folder {target.parent} does not exist")


def test_the_wrote_line_of_a_report_command_comes_before_its_warnings(capsys, tmp_path):
    """stderr of ``cycle --csv`` on the literal preset: the file, then the model's warnings (as before the split)."""
    path = tmp_path / "c.csv"
    code, out, err = run(capsys, "cycle", "--preset", "patel2014-literal", "--samples", "5", "--csv", path)
    assert code == 0 and out
    lines = err.splitlines()
    assert lines[0] == f"wrote {path}"
    assert len(lines) > 1 and all(line.startswith("warning: ") for line in lines[1:])  # its inertias are unphysical


# --------------------------------------------------------------------------
# Every --plot is a PNG


@pytest.mark.parametrize("command", sorted(PLOT_COMMANDS))
def test_every_plot_option_refuses_a_name_not_ending_in_png(capsys, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    assert_one_line_error(*run(capsys, command, *PLOT_COMMANDS[command], "--plot", "x.pdf"),
                          f"backhoe {command}: error: argument --plot: got 'x.pdf', expected a file name "
                          "ending in .png (the plot is written as PNG)")
    assert not list(tmp_path.iterdir()), "nothing is written"


# --------------------------------------------------------------------------
# `backhoe --help` stays instant


@pytest.mark.slow  # a process
def test_importing_the_cli_imports_neither_pinocchio_nor_matplotlib_nor_sympy():
    code = ("import sys, backhoe.cli; "
            "print(sorted(m for m in ('pinocchio', 'matplotlib', 'sympy') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


@pytest.mark.parametrize("command", ["cycle", "simulate", "toolforces"])
def test_running_out_of_memory_is_one_line_that_names_no_option_the_command_lacks(capsys, monkeypatch, command):
    """A MemoryError in any command is one line pointing at that command's help (simulate has no --samples)."""
    from backhoe.cli import actuation, motion
    module, report = {"cycle": (motion, "cycle_report"), "simulate": (motion, "simulate_report"),
                      "toolforces": (actuation, "toolforces_report")}[command]

    def exhausted(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(module, report, exhausted)
    code, out, err = run(capsys, command, "--format", "json")
    assert (code, out) == (2, "")
    assert err == (f"backhoe {command}: error: out of memory; ask for a smaller run "
                   f"(see backhoe {command} --help for the options that size it)\n")
