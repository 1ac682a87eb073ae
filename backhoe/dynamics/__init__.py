"""Registry of inverse-dynamics implementations: name -> backend module.

Every backend module satisfies :class:`backhoe.dynamics.base.Backend` (the
four functions, their shapes and units, and ``TAKES``); one that evaluates
only some models or joints (``paper``) also satisfies
:class:`~backhoe.dynamics.base.PartialBackend`.  Modules are imported on
first use; a method is available when its module imports (Pinocchio is an
installed dependency; ``paper`` imports with or without its compiled loop).
"""

from __future__ import annotations

import functools
import importlib

from backhoe.dynamics.base import Backend, PartialBackend
from backhoe.exceptions import UnknownNameError

METHODS = ("lagrange_euler", "newton_euler", "pinocchio", "paper")
_MODULES = {name: f"{__name__}.{'pinocchio_' if name == 'pinocchio' else name}" for name in METHODS}


@functools.cache
def _imported(name: str):
    """The backend module of a registered method, or None when importing it fails."""
    try:
        module = importlib.import_module(_MODULES[name])
    except ImportError:
        return None
    if not isinstance(module, Backend):
        raise TypeError(f"{_MODULES[name]} does not satisfy backhoe.dynamics.base.Backend")
    return module


@functools.lru_cache(maxsize=1)
def available_methods() -> tuple:
    """The registered methods whose module imports, in :data:`METHODS` order."""
    return tuple(n for n in METHODS if _imported(n) is not None)


def backend(name: str) -> Backend:
    """The backend module of a method; raises UnknownNameError listing the available ones.

    Imports only that method's module (Pinocchio is not loaded for another method).
    """
    module = _imported(name) if name in METHODS else None
    if module is None:
        raise UnknownNameError("method", name, available_methods())
    return module


def model_argument(name: str, model):
    """What the backend of ``name`` takes from a loaded model."""
    return model.chain if backend(name).TAKES == "chain" else model


def supports(name: str, model) -> bool:
    """Whether method ``name`` can evaluate ``model`` (``paper`` needs the backhoe's shape)."""
    module = backend(name)
    return bool(module.supports(model.chain)) if isinstance(module, PartialBackend) else True


def evaluated_joints(name: str, model) -> tuple:
    """The joint names method ``name`` evaluates on ``model`` (all of them unless it is partial)."""
    module = backend(name)
    return tuple(module.EVALUATED_JOINTS) if isinstance(module, PartialBackend) else tuple(model.joint_names)
