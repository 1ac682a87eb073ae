"""The backend registry: the explicit protocol, availability by importability, unknown names."""

from __future__ import annotations

import sys

import pytest

import backhoe
from backhoe import dynamics
from backhoe.dynamics.base import Backend, PartialBackend


@pytest.fixture
def fresh_registry(monkeypatch):
    """The registry's caches emptied before and after the test (module names may be patched)."""
    for cached in (dynamics._imported, dynamics.available_methods):
        cached.cache_clear()
    yield monkeypatch
    monkeypatch.undo()
    for cached in (dynamics._imported, dynamics.available_methods):
        cached.cache_clear()


@pytest.mark.parametrize("name", dynamics.METHODS)
def test_every_backend_module_satisfies_the_protocol(name):
    module = dynamics.backend(name)
    assert isinstance(module, Backend)
    assert module.TAKES in ("chain", "model")
    assert isinstance(module, PartialBackend) == (name == "paper")


def test_the_partial_backend_names_what_it_evaluates():
    model = backhoe.load_model()
    assert dynamics.evaluated_joints("paper", model) == ("boom", "arm", "bucket")
    assert dynamics.evaluated_joints("newton_euler", model) == model.joint_names
    assert dynamics.supports("paper", model) and dynamics.supports("lagrange_euler", model)


def test_a_method_whose_module_fails_to_import_is_not_available(fresh_registry, tmp_path):
    (tmp_path / "broken_backend.py").write_text("import a_module_that_is_not_there\n")
    fresh_registry.syspath_prepend(str(tmp_path))
    fresh_registry.setitem(dynamics._MODULES, "paper", "broken_backend")
    assert dynamics.available_methods() == ("lagrange_euler", "newton_euler", "pinocchio")
    with pytest.raises(backhoe.UnknownNameError, match="available: lagrange_euler, newton_euler, pinocchio"):
        dynamics.backend("paper")
    sys.modules.pop("broken_backend", None)


def test_a_module_without_the_protocol_is_refused(fresh_registry, tmp_path):
    (tmp_path / "half_backend.py").write_text('TAKES = "chain"\n\ndef mass_matrix(chain, q):\n    pass\n')
    fresh_registry.syspath_prepend(str(tmp_path))
    fresh_registry.setitem(dynamics._MODULES, "paper", "half_backend")
    with pytest.raises(TypeError, match="half_backend does not satisfy backhoe.dynamics.base.Backend"):
        dynamics.available_methods()
    sys.modules.pop("half_backend", None)


def test_an_unknown_method_lists_the_available_ones():
    with pytest.raises(backhoe.UnknownNameError, match="'rnea'.*available: " + ", ".join(dynamics.METHODS)):
        dynamics.backend("rnea")


def test_asking_for_one_method_does_not_import_pinocchio():
    import subprocess
    code = ("import sys, numpy as np, backhoe; bh = backhoe.load_model(); "
            "backhoe.inverse_dynamics(bh, np.zeros(4), np.zeros(4), np.zeros(4), method='newton_euler'); "
            "print('pinocchio' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert (result.returncode, result.stdout.strip()) == (0, "False"), result.stderr
