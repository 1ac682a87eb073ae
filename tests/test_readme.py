"""The README's Python example runs as written, and its commands are the ones .ci/run runs."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_python_example_runs(capsys):
    block = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    assert namespace["tau"].shape == (4,) and namespace["M"].shape == (4, 4)
    assert np.isfinite(namespace["tau"]).all()
    assert "('swing', 'boom', 'arm', 'bucket')" in capsys.readouterr().out


def test_ci_runs_the_readme_test_command():
    commands = re.findall(r"```sh\n(.*?)\n```", README, re.S)
    assert commands[0].endswith("backhoe compare --state paper --load paper")
    assert commands[1] in (ROOT / ".ci" / "run").read_text(encoding="utf-8")
