"""Regenerate the committed URDFs from the presets.

    python scripts/generate_urdf.py          # writes urdf/ and backhoe/data/
    python scripts/generate_urdf.py --check  # exit 1 if a committed file is stale

The same bytes go to ``urdf/`` (for people and viewers) and to
``backhoe/data/`` (shipped in the wheel, found with importlib.resources).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from backhoe.fileio import write_text_atomic  # noqa: E402
from backhoe.model import chain, presets, urdf  # noqa: E402
from backhoe.model.load import shipped_urdf_name  # noqa: E402

SHIPPED_PRESETS = ("patel2014", "exactmpc")  # the literal preset is unphysical: not shipped
TARGETS = (ROOT / "urdf", ROOT / "backhoe" / "data")


def expected_files() -> dict:
    """Path -> text the generator writes."""
    out = {}
    for name in SHIPPED_PRESETS:
        xml = urdf.to_xml(chain.from_params(presets.preset(name)))
        for folder in TARGETS:
            out[folder / shipped_urdf_name(name)] = xml
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare, write nothing")
    args = parser.parse_args(argv)
    stale = []
    for path, text in expected_files().items():
        current = path.read_text(encoding="utf-8") if path.is_file() else None
        if current != text:
            stale.append(path)
            if not args.check:
                write_text_atomic(path, text)
    for path in stale:
        print(f"{'stale' if args.check else 'wrote'}: {path.relative_to(ROOT)}")
    return 1 if (args.check and stale) else 0


if __name__ == "__main__":
    sys.exit(main())
