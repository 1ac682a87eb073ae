"""The README's actuation example runs as written and says what the code computes."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_actuation_example_runs(capsys):
    block = next(b for b in re.findall(r"```python\n(.*?)```", README, re.S) if "cylinder_forces" in b)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    assert namespace["Fc"].shape == namespace["l"].shape == namespace["r"].shape == (3,)
    np.testing.assert_allclose(namespace["Fc"], namespace["Fb"], rtol=1e-9)
    np.testing.assert_allclose(namespace["angles"][:2],
                               np.asarray(namespace["PAPER_Q"][1:3]) - [0.0, 2 * np.pi], atol=1e-9)
    assert np.isinf(namespace["lower"][0]) and np.all(np.isfinite(namespace["upper"][1:]))
    assert "bar;" in capsys.readouterr().out


def test_readme_figures_are_the_code_s():
    """The numbers the README quotes for the presets, recomputed."""
    import backhoe
    bh = backhoe.load_model("patel2014")
    tool = backhoe.tool_forces(bh)
    assert "9.80 kN (bucket at 26°), 1.29 times" in README
    assert round(tool.bucket_max / 1e3, 2) == 9.80 and round(np.degrees(tool.bucket_max_angle)) == 26
    assert round(tool.bucket_max / 7626.0, 2) == 1.29
    assert round(tool.arm_max / 1e3) == 53 and round(tool.arm_max_full_radius / 1e3, 1) == 11.6
    lengths = backhoe.cylinder_lengths(backhoe.load_model("exactmpc"), [0, 0.5, -1, -0.5])
    assert "(1.18204, 1.15741, 1.03059 m" in README
    assert [round(x, 5) for x in lengths] == [1.18204, 1.15741, 1.03059]
    assert (ROOT / "docs" / "toolforces.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
