"""Command results and their three renderings: table (people), JSON and CSV (machines).

Rendering is deterministic: the same result gives byte-identical text.
JSON floats are written with ``repr`` (shortest round-trip), CSV with
``repr`` too; tables round for reading.
"""

from __future__ import annotations

import csv
import io
import json
import math
import unicodedata
from dataclasses import dataclass, field


@dataclass
class Report:
    """What a command produced.

    ``data`` is the JSON object; ``table`` the text for people; ``rows`` the
    CSV (first row the header); ``failed`` makes the command exit 1;
    ``warnings`` are the command's own findings (one ``warning:`` line each,
    listed in JSON ``warnings`` after the model's); ``files`` the
    :class:`~backhoe.fileio.OutputFile` s to write (CSV, PNG), in the order
    of their ``wrote`` lines, which the caller writes with
    :func:`backhoe.fileio.write_outputs`.
    """

    data: dict
    table: str
    rows: list = field(default_factory=list)
    failed: bool = False
    warnings: tuple = ()
    files: tuple = ()


def _clean(value):
    """JSON-safe copy: numpy scalars and arrays to lists, non-finite floats to None."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def to_json(data: dict) -> str:
    return json.dumps(_clean(data), indent=2, allow_nan=False) + "\n"


def to_csv(rows) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    for row in rows:
        writer.writerow([repr(float(x)) if isinstance(x, float) else x for x in _clean(list(row))])
    return buffer.getvalue()


def render(report: Report, fmt: str) -> str:
    if fmt == "json":
        return to_json(report.data)
    if fmt == "csv":
        return to_csv(report.rows)
    return report.table


def _width(text: str) -> int:
    """Columns the text takes on a terminal (combining accents take none)."""
    return sum(0 if unicodedata.combining(ch) else 1 for ch in text)


def _pad(text: str, width: int, left: bool) -> str:
    fill = " " * (width - _width(text))
    return text + fill if left else fill + text


WIDEST_FIXED = 16  # characters: a number wider in ``floatfmt`` is written in exponent notation


def number_text(value, floatfmt: str = "{:.6g}") -> str:
    """``value`` in ``floatfmt``, or as ``1.234568e+308`` where that would be wider than :data:`WIDEST_FIXED`.

    A fixed-point format such as ``{:.6f}`` writes 1e308 with 309 digits.
    """
    text = floatfmt.format(value)
    return text if len(text) <= WIDEST_FIXED else f"{value:.6e}"


def table(header, rows, floatfmt: str = "{:.6g}") -> str:
    """A plain aligned text table: first column left-aligned, the others right-aligned.

    Numbers are written by :func:`number_text` (``floatfmt``, exponent notation where that is too wide).
    """
    cells = [[c if isinstance(c, str) else number_text(c, floatfmt) for c in row] for row in rows]
    widths = [max(_width(str(h)), *(_width(r[i]) for r in cells)) if cells else _width(str(h))
              for i, h in enumerate(header)]
    def line(items):
        return "  ".join(_pad(str(x), w, left=(i == 0)) for i, (x, w) in enumerate(zip(items, widths)))
    out = [line(header), line(["-" * w for w in widths])]
    out += [line(r) for r in cells]
    return "\n".join(out) + "\n"
