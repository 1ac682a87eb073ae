"""What a command writes besides its report: ``warning:`` lines, and its output files checked before the work.

The files themselves are written by :func:`backhoe.fileio.write_outputs`
(atomically, with one ``wrote FILE`` line each on stderr).
"""

from __future__ import annotations

import sys

from backhoe.fileio import OutputFile, check_outputs, write_outputs
from backhoe.reports.plot import require_matplotlib


def emit_warnings(warnings) -> None:
    for line in warnings:
        print(f"warning: {line}", file=sys.stderr)


def output_paths(args, *options) -> dict:
    """option -> the path given to it (or None), e.g. ``{"--plot": "cycle.png", "--csv": None}``."""
    return {option: getattr(args, option.lstrip("-").replace("-", "_")) for option in options}


def check_files_before_work(args, *options) -> None:
    """BackhoeError now, not after the computation, when an output of ``options`` cannot be written.

    ``options`` are the command's output options (``"--plot"``,
    ``"--csv"``); a ``--plot`` needs matplotlib; an existing file needs
    ``--force`` (``args.force``); no two may name one file.
    """
    paths = output_paths(args, *options)
    if paths.get("--plot") is not None:
        require_matplotlib()  # BackhoeError with the install hint
    check_outputs(paths, overwrite=args.force)


def write_or_print(text: str, path, overwrite: bool = False) -> None:
    """``text`` to the file ``path``, or to stdout when ``path`` is None.

    An existing file is refused unless ``overwrite`` (the ``--force`` option).
    """
    if path is None:
        sys.stdout.write(text)
        return
    write_outputs([OutputFile(str(path), text)], overwrite=overwrite)
