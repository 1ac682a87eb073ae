"""The public face: ``backhoe.__all__`` importable and without duplicates, typed and documented."""

from __future__ import annotations

import importlib
import inspect
import subprocess
import sys

import pytest

import backhoe


def test_every_name_in_all_is_importable_from_backhoe():
    names = ", ".join(backhoe.__all__)
    result = subprocess.run([sys.executable, "-c", f"from backhoe import {names}"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert all(hasattr(backhoe, name) for name in backhoe.__all__)


def test_all_has_no_duplicates():
    repeated = sorted({name for name in backhoe.__all__ if backhoe.__all__.count(name) > 1})
    assert not repeated, repeated


def test_the_version_stays_importable_and_the_eq14_load_stays_in_the_paper():
    assert isinstance(backhoe.__version__, str) and backhoe.__version__
    assert "paper_load_vector" not in backhoe.__all__
    assert callable(importlib.import_module("backhoe.paper.eq14").paper_load_vector)


FUNCTIONS = [name for name in backhoe.__all__ if inspect.isfunction(getattr(backhoe, name))]


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_public_function_is_annotated_and_has_numpydoc_sections(name):
    function = getattr(backhoe, name)
    signature = inspect.signature(function)
    unannotated = [p for p in signature.parameters if signature.parameters[p].annotation is inspect.Parameter.empty]
    assert not unannotated, f"{name}: parameters without a type: {unannotated}"
    assert signature.return_annotation is not inspect.Signature.empty, f"{name}: no return type"
    doc = inspect.getdoc(function) or ""
    sections = ("Parameters\n----------",) * bool(signature.parameters) + ("Returns\n-------",)
    for section in sections:
        assert section in doc, f"{name}: no {section.splitlines()[0]} section"
