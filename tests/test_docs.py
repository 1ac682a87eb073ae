"""The paths that README.md and the files of docs/ name exist in the repository.

A file moved or renamed without its documentation leaves a name that points
nowhere; this test lists every such name with the file that uses it.  What
counts as a named path:

* ``backhoe/...`` anywhere in the text, a file or a folder (the package);
* in an unlabelled code block (a layout listing), the leading path-like words
  of a line that starts at the margin (``urdf/``, ``scripts/bench.py``), and
  the entries of a tree: under a line ``backhoe/``, each line indented by two
  spaces names ``backhoe/<first word>``;
* a backticked relative path with a file extension or a final ``/``
  (``tests/test_urdf.py``, ``dynamics/paper.py``), found from the repository
  root or from ``backhoe/``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _is_text(path: Path) -> bool:
    try:
        path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:  # the figures
        return False
    return True


DOCUMENTS = [ROOT / "README.md", *sorted(p for p in (ROOT / "docs").rglob("*") if p.is_file() and _is_text(p))]

PACKAGE_PATH = re.compile(r"(?<![\w./-])backhoe/(?:[\w.-]+/?)*")
PATH_WORD = re.compile(r"^[\w.-]+/(?:[\w.-]+/?)*$")
BACKTICKED = re.compile(r"`([\w.-]+/(?:[\w.-]+/?)*)`")
EXTENSION = re.compile(r"\.\w+$")


def _unlabelled_code_blocks(text: str) -> list[str]:
    """The code blocks whose opening fence has no language (a closing fence never has one)."""
    blocks, current = [], None  # current: the lines of the open block, or None outside blocks
    label = ""
    for line in text.splitlines():
        if line.startswith("```"):
            if current is None:
                current, label = [], line[3:].strip()
            else:
                if not label:
                    blocks.append("\n".join(current))
                current = None
        elif current is not None:
            current.append(line)
    return blocks


def _layout_paths(block: str) -> set[str]:
    """Paths a layout listing names: leading path-like words at the margin, and tree entries."""
    paths, parent = set(), None
    for line in block.splitlines():
        words = re.split(r"\s{2,}", line.strip())
        if not line.startswith(" "):
            parent = line.strip() if line.strip() == "backhoe/" else None
            for word in words:
                if not PATH_WORD.match(word):
                    break
                paths.add(word)
        elif parent and re.match(r"^  \S", line):
            paths.add(parent + words[0])
    return paths


def named_paths(text: str) -> set[str]:
    """Every path the text names, as written (relative to the repository root or to backhoe/)."""
    paths = {p.rstrip(".") for p in PACKAGE_PATH.findall(text)}
    for block in _unlabelled_code_blocks(text):
        paths |= _layout_paths(block)
    paths |= {p for p in BACKTICKED.findall(text) if EXTENSION.search(p) or p.endswith("/")}
    return paths


def _exists(path: str) -> bool:
    return (ROOT / path).exists() or (not path.startswith("backhoe/") and (ROOT / "backhoe" / path).exists())


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_path_the_documentation_names_exists(document):
    missing = sorted(p for p in named_paths(document.read_text(encoding="utf-8")) if not _exists(p))
    assert not missing, f"{document.relative_to(ROOT)} names paths that do not exist: {', '.join(missing)}"


def test_the_path_finder_finds_each_kind_of_name():
    """What the finder extracts from each form a document uses (a finder that finds nothing passes all)."""
    text = ("The presets are in `backhoe/model/presets.py`, see backhoe/motion/.\n"
            "```\nbackhoe/\n  cli.py      the parser\n  model/      parameter sets,\n"
            "              presets (not a path)\nurdf/  scripts/  tests/\ndocs/DESIGN.md   notes\n"
            "cli -> reports -> api\n```\n"
            "```sh\nbackhoe/not/a/layout\n```\n"
            "Read `dynamics/paper.py` and `tests/data/`, not `dl_c/dq_c`.\n")
    assert named_paths(text) == {
        "backhoe/model/presets.py", "backhoe/motion/", "backhoe/", "backhoe/cli.py", "backhoe/model/",
        "urdf/", "scripts/", "tests/", "docs/DESIGN.md", "backhoe/not/a/layout", "dynamics/paper.py",
        "tests/data/"}
    assert _exists("dynamics/paper.py") and _exists("backhoe/model/") and not _exists("backhoe/presets.py")
    assert len(DOCUMENTS) >= 2  # README.md and docs/DESIGN.md at least
