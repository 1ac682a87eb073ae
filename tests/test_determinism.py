"""Deterministic outputs and atomic file writes.

Determinism: the same command run twice, each time in a fresh process with a
different ``PYTHONHASHSEED`` (so that an iteration over a set or a hash-ordered
mapping would show), gives byte-identical JSON, CSV and URDF, on stdout and
in files.

Atomic writes: an output file is written to a temporary file in the same
folder, flushed to disk and renamed over the target, so that an interrupted
write (an error, Ctrl-C, or the process killed outright) never leaves a
half-written file in place of a good one, and an error leaves no temporary
file behind.
"""

from __future__ import annotations

import errno
import os
import signal
import stat
import subprocess
import sys
import textwrap

import pytest
from conftest import erd_urdf

import backhoe
from backhoe import fileio
from backhoe.cli import main
from backhoe.model import presets

# --------------------------------------------------------------------------
# Determinism across processes


def cli(argv, cwd, hash_seed: int, script: str | None = None) -> subprocess.CompletedProcess:
    """``backhoe ARGV`` in a child process (``python -m backhoe.cli``, or ``python -c SCRIPT ARGV``)."""
    env = dict(os.environ, PYTHONHASHSEED=str(hash_seed))
    start = ["-m", "backhoe.cli"] if script is None else ["-c", script]
    result = subprocess.run([sys.executable, *start, *map(str, argv)], cwd=cwd, env=env,
                            capture_output=True, timeout=300)
    # 1 is `check` finding a disagreement: other tests judge that; here only the bytes matter.
    assert result.returncode in (0, 1), result.stderr.decode()
    return result


@pytest.fixture(scope="module")
def unphysical_and_products_params(tmp_path_factory):
    """A parameter file with products of inertia, in the literal reading (floats that need all 17 digits)."""
    import json
    data = presets.patel2014_literal()
    data["links"]["arm"]["inertia"].update({"ixy": 0.0123456789012345, "ixz": -0.1 / 3, "iyz": 2.0 ** -20})
    path = tmp_path_factory.mktemp("params") / "p.json"
    path.write_text(json.dumps(data))
    return path


STDOUT_COMMANDS = {
    "compare json": ["compare", "--state", "paper", "--load", "paper", "--format", "json"],
    "compare csv": ["compare", "--q", "0.1,0.2,-1.3,0.4", "--v", "0.3,-0.2,0.1,0.5", "--soil-force", "5000",
                    "--format", "csv"],
    "check json": ["check", "--samples", "25", "--seed", "7", "--format", "json"],
    "check csv": ["check", "--samples", "25", "--seed", "7", "--format", "csv"],
    "urdf stdout": ["urdf"],
    "params stdout": ["params", "--preset", "patel2014-literal"],
    "cycle csv": ["cycle", "--samples", "40", "--format", "csv"],
}  # `audit --format json`: test_audit_json_is_byte_identical_across_processes


@pytest.mark.slow  # processes
@pytest.mark.parametrize("name", list(STDOUT_COMMANDS))
def test_stdout_is_byte_identical_across_processes(tmp_path, capsys, monkeypatch, name):
    """A fresh process and this one (another hash seed, warm caches) print the same bytes.

    One child process per command, not two.
    """
    _same_here_and_in_a_process(STDOUT_COMMANDS[name], tmp_path, capsys, monkeypatch)


def _same_here_and_in_a_process(argv, folder, capsys, monkeypatch, script: str | None = None):
    """``backhoe ARGV`` prints the same bytes in a child process (see :func:`cli`) and in this one."""
    other_seed = 2 if os.environ.get("PYTHONHASHSEED") == "1" else 1  # never this process's seed
    first = cli(argv, folder, hash_seed=other_seed, script=script)
    monkeypatch.chdir(folder)
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    assert first.stdout, f"empty output of {argv}"
    assert first.stdout == out.encode("utf-8"), argv
    assert (first.returncode, first.stderr) == (code, err.encode("utf-8")), argv


# The audit's sympy proof (backhoe.paper.symbolic.check) is most of `backhoe audit`'s time: a child
# that redid it made this the slowest test of the suite.  This child reuses this process's proof
# (its verdicts and differing terms, plain strings, pickled) and recomputes all the rest: every
# numeric section, the proof's summary per group, the findings and the JSON text.  So that the
# proof's own machinery (canonical forms, the differing terms in order, their text) still runs under
# the other hash seed, the child also compares a small pair of expressions and writes the result.
_PROBE = textwrap.dedent("""
    s = symbolic.symbols()
    printed = (s["m2"] * s["g"] * s["a2"] * symbolic.c("23") + s["xbar3"] * s["S3"] * s["C4"]
               + s["Izz4"] * symbolic.s("234"))
    derived = (-s["m2"] * s["g"] * s["a2"] * symbolic.c("23") + s["Izz2"] * s["S2"] ** 2
               + 2 * s["xbar3"] * s["S3"] * s["C4"])
    probe = json.dumps(symbolic.compare_expressions("probe", printed, derived).as_dict())
""")

_AUDIT_WITH_THIS_PROOF = textwrap.dedent("""
    import json, pickle, sys
    from backhoe.paper import symbolic
    with open("proof.pickle", "rb") as handle:
        proof = pickle.load(handle)
    symbolic.check = lambda: proof
""") + _PROBE + textwrap.dedent("""
    with open("probe.json", "w", encoding="utf-8") as handle:
        handle.write(probe)
    from backhoe.cli import main
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.slow  # a process: imports and the audit's numbers, about a second
@pytest.mark.xdist_group("sympy_proof")  # this process's proof, shared with the audit's tests
def test_audit_json_is_byte_identical_across_processes(tmp_path, capsys, monkeypatch):
    import json
    import pickle
    symbolic = pytest.importorskip("backhoe.paper.symbolic")
    (tmp_path / "proof.pickle").write_bytes(pickle.dumps(symbolic.check()))
    _same_here_and_in_a_process(["audit", "--format", "json"], tmp_path, capsys, monkeypatch,
                                script=_AUDIT_WITH_THIS_PROOF)
    here = {"json": json, "symbolic": symbolic}
    exec(_PROBE, here)
    assert [d["monomial"] for d in json.loads(here["probe"])["differences"]] == [
        "Izz2", "Izz4", "a2*g*m2", "xbar3"]  # one term on each side only, one of each text form
    assert (tmp_path / "probe.json").read_text(encoding="utf-8") == here["probe"]


@pytest.mark.slow  # processes
def test_outputs_of_other_models_are_byte_identical(tmp_path, capsys, monkeypatch, unphysical_and_products_params):
    ur5 = erd_urdf("ur5")
    for argv in (["compare", "--urdf", ur5, "--tip-frame", "tool0", "--format", "json"],
                 ["check", "--urdf", ur5, "--samples", "10", "--format", "csv"],
                 ["urdf", "--urdf", ur5],
                 ["urdf", "--params", unphysical_and_products_params, "--allow-unphysical"],
                 ["compare", "--params", unphysical_and_products_params, "--format", "json"]):
        _same_here_and_in_a_process(argv, tmp_path, capsys, monkeypatch)


FILE_COMMANDS = {  # name -> (argv with {out} for the output file, output file name)
    "urdf -o": (["urdf", "-o", "{out}"], "robot.urdf"),
    "urdf -o literal": (["urdf", "--preset", "patel2014-literal", "--allow-unphysical", "-o", "{out}"], "lit.urdf"),
    "params -o": (["params", "-o", "{out}"], "p.json"),
    "cycle --csv": (["cycle", "--samples", "40", "--csv", "{out}", "--format", "json"], "cycle.csv"),
}


@pytest.mark.slow  # processes
@pytest.mark.parametrize("name", list(FILE_COMMANDS))
def test_files_are_byte_identical_across_processes(tmp_path, name):
    argv, filename = FILE_COMMANDS[name]
    outputs = []
    for seed in (1, 2):
        folder = tmp_path / f"run{seed}"
        folder.mkdir()
        result = cli([a.replace("{out}", filename) for a in argv], folder, seed)
        outputs.append(((folder / filename).read_bytes(), result.stdout))
        assert sorted(p.name for p in folder.iterdir()) == [filename], "a temporary file was left behind"
    assert outputs[0][0] and outputs[0] == outputs[1]


def test_file_equals_stdout(tmp_path, capsys):
    """-o FILE writes exactly what stdout would show."""
    for command in (["urdf"], ["params"]):
        assert main(command) == 0
        shown = capsys.readouterr().out
        target = tmp_path / f"{command[0]}.out"
        assert main(command + ["-o", str(target)]) == 0
        assert target.read_text(encoding="utf-8") == shown


# --------------------------------------------------------------------------
# Atomic writes


GOOD = b"the good file\n"
NEW = b"<?xml version='1.0'?>\n" + b"x" * 100_000


def _leftovers(folder, keep):
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


def test_write_replaces_through_a_synced_temporary_file_in_the_same_folder(tmp_path, monkeypatch):
    target = tmp_path / "out.urdf"
    target.write_bytes(GOOD)
    events = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        events.append("fsync")
        real_fsync(fd)

    def replace(src, dst):
        events.append(("replace", os.path.dirname(src), os.path.dirname(dst), os.path.basename(src)))
        assert target.read_bytes() == GOOD  # untouched until the rename
        with open(src, "rb") as handle:  # the temporary file is complete before it
            assert handle.read() == NEW
        real_replace(src, dst)

    monkeypatch.setattr(fileio.os, "fsync", fsync)
    monkeypatch.setattr(fileio.os, "replace", replace)
    fileio.write_bytes_atomic(target, NEW)
    assert target.read_bytes() == NEW
    assert events[0] == "fsync" and events[1][0] == "replace"
    assert events[1][1] == events[1][2] == str(tmp_path)  # same folder: the rename is atomic
    assert events[1][3].startswith(".out.urdf.")  # hidden while it exists
    assert _leftovers(tmp_path, {"out.urdf"}) == []


def test_failed_rename_keeps_the_original_and_removes_the_temporary(tmp_path, monkeypatch):
    target = tmp_path / "out.urdf"
    target.write_bytes(GOOD)

    def replace(src, dst):
        raise OSError(errno.EXDEV, "Invalid cross-device link")

    monkeypatch.setattr(fileio.os, "replace", replace)
    with pytest.raises(backhoe.BackhoeError, match=f"cannot write {target}: Invalid cross-device link"):
        fileio.write_bytes_atomic(target, NEW)
    assert target.read_bytes() == GOOD
    assert _leftovers(tmp_path, {"out.urdf"}) == []


def test_disk_full_midway_keeps_the_original_and_removes_the_temporary(tmp_path, monkeypatch):
    target = tmp_path / "out.csv"
    target.write_bytes(GOOD)

    def fsync(fd):  # the data went partly into the temporary file, then the disk filled up
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(fileio.os, "fsync", fsync)
    with pytest.raises(backhoe.BackhoeError, match="No space left on device"):
        fileio.write_text_atomic(target, NEW.decode())
    assert target.read_bytes() == GOOD
    assert _leftovers(tmp_path, {"out.csv"}) == []


def test_interrupt_midway_propagates_keeps_the_original_and_removes_the_temporary(tmp_path, monkeypatch):
    target = tmp_path / "out.json"
    target.write_bytes(GOOD)

    def fsync(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(fileio.os, "fsync", fsync)
    with pytest.raises(KeyboardInterrupt):  # not turned into an ordinary error
        fileio.write_bytes_atomic(target, NEW)
    assert target.read_bytes() == GOOD
    assert _leftovers(tmp_path, {"out.json"}) == []


def test_new_file_is_not_created_when_the_write_fails(tmp_path, monkeypatch):
    monkeypatch.setattr(fileio.os, "fsync", lambda fd: (_ for _ in ()).throw(OSError(errno.EIO, "I/O error")))
    with pytest.raises(backhoe.BackhoeError, match="I/O error"):
        fileio.write_bytes_atomic(tmp_path / "new.urdf", NEW)
    assert _leftovers(tmp_path, set()) == []


def test_cli_write_failure_is_one_line_and_keeps_the_original(tmp_path, monkeypatch, capsys):
    target = tmp_path / "robot.urdf"
    target.write_bytes(GOOD)
    monkeypatch.setattr(fileio.os, "replace", lambda src, dst: (_ for _ in ()).throw(
        OSError(errno.EACCES, "Permission denied")))
    code = main(["urdf", "-o", str(target), "--force"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [f"backhoe urdf: error: cannot write {target}: Permission denied"]
    assert target.read_bytes() == GOOD
    assert _leftovers(tmp_path, {"robot.urdf"}) == []


_KILL_MIDWAY = textwrap.dedent("""
    import os, signal, sys
    real_fdopen = os.fdopen

    class HalfThenKilled:
        # a stream that writes half of what it is given, then the process dies (SIGKILL: no cleanup)
        def __init__(self, fd, mode="r", *args, **kwargs):
            self.stream = real_fdopen(fd, mode, *args, **kwargs)
        def __enter__(self):
            return self
        def __exit__(self, *exc):
            self.stream.close()
        def write(self, data):
            self.stream.write(data[:len(data) // 2])
            self.stream.flush()
            os.kill(os.getpid(), signal.SIGKILL)
        def __getattr__(self, name):
            return getattr(self.stream, name)

    os.fdopen = HalfThenKilled
    from backhoe.cli import main
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.slow  # processes
@pytest.mark.parametrize("argv", [["urdf", "--force", "-o"], ["params", "--force", "-o"],
                                  ["cycle", "--samples", "20", "--force", "--csv"]])
def test_process_killed_midway_leaves_the_good_file(tmp_path, argv):
    target = tmp_path / "output"
    target.write_bytes(GOOD)
    result = subprocess.run([sys.executable, "-c", _KILL_MIDWAY, *argv, str(target)],
                            capture_output=True, timeout=300)
    assert result.returncode == -signal.SIGKILL, result.stderr.decode()
    assert target.read_bytes() == GOOD
    # What a kill leaves is the hidden, half-written temporary file (proof that the kill came
    # midway through the write), never a half-written target.
    (leftover,) = _leftovers(tmp_path, {"output"})
    assert leftover.startswith(".output.") and leftover.endswith(".tmp")
    assert (tmp_path / leftover).stat().st_size > 0


def test_written_files_get_ordinary_permissions(tmp_path):
    """Not mkstemp's 0600: a new file as open() would make it, an existing one keeps its mode."""
    umask = os.umask(0o022)
    os.umask(umask)
    new = tmp_path / "new.urdf"
    fileio.write_bytes_atomic(new, NEW)
    assert stat.S_IMODE(new.stat().st_mode) == 0o666 & ~umask
    existing = tmp_path / "shared.urdf"
    existing.write_bytes(GOOD)
    existing.chmod(0o664)
    fileio.write_bytes_atomic(existing, NEW)
    assert stat.S_IMODE(existing.stat().st_mode) == 0o664
