"""What a command writes besides its report: ``warning:`` lines, and its output files checked before the work.

The files themselves are written by :func:`backhoe.fileio.write_outputs`
(atomically, with one ``wrote FILE`` line each on stderr).
"""

from __future__ import annotations

import sys
from pathlib import Path

from backhoe.exceptions import BackhoeError
from backhoe.fileio import OutputFile, check_outputs, write_outputs
from backhoe.reports.plot import require_matplotlib


def emit_warnings(warnings) -> None:
    for line in warnings:
        print(f"warning: {line}", file=sys.stderr)


def check_files_before_work(plot=None, *others) -> None:
    """BackhoeError now, not after the computation, when a file cannot be written.

    ``plot`` (a PNG, or None) needs matplotlib; ``others`` are further
    output paths (None skipped).
    """
    if plot is not None:
        require_matplotlib()  # BackhoeError with the install hint
    check_outputs((plot, *others))


def write_or_print(text: str, path, overwrite: bool = True) -> None:
    """``text`` to the file ``path``, or to stdout when ``path`` is None.

    ``overwrite=False`` refuses an existing file (the ``--force`` option).
    """
    if path is None:
        sys.stdout.write(text)
        return
    if not overwrite and Path(path).is_file():
        raise BackhoeError(f"{path} exists; pass --force to overwrite it")
    write_outputs([OutputFile(str(path), text)])
