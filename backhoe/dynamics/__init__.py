"""Registry of inverse-dynamics implementations: name -> backend module.

Every backend module offers the same four functions on validated float64
arrays with one common batch shape ``B``:

* ``inverse_dynamics(model, q, v, a, tip_force)`` -> tau, shape (B..., nq);
  ``tip_force`` is (B..., 3) in world coordinates, or None;
* ``mass_matrix(model, q)`` -> M, shape (B..., nq, nq);
* ``gravity(model, q)`` -> g(q), shape (B..., nq);
* ``velocity_term(model, q, v)`` -> h(q, v) = C(q, v) v, shape (B..., nq).

``model`` is what the backend declares in ``TAKES``: ``"chain"`` (the neutral
:class:`~backhoe.model.chain.Chain` only: Lagrange-Euler, Newton-Euler, the printed
closed form) or ``"model"`` (the loaded :class:`~backhoe.model.Model`, for
Pinocchio, which needs its own parse of the URDF).  Modules are imported on
first use, so that Pinocchio is loaded only when it is asked for.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util

from backhoe.exceptions import UnknownNameError

METHODS = ("lagrange_euler", "newton_euler", "pinocchio", "paper")
_MODULES = {name: f"{__name__}.{'pinocchio_' if name == 'pinocchio' else name}" for name in METHODS}


@functools.lru_cache(maxsize=1)
def available_methods() -> tuple:
    """The registered methods whose module is present, in :data:`METHODS` order."""
    return tuple(n for n in METHODS if importlib.util.find_spec(_MODULES[n]) is not None)


def backend(name: str):
    """The backend module of a method; raises UnknownNameError listing the available ones."""
    if name not in available_methods():
        raise UnknownNameError("method", name, available_methods())
    return importlib.import_module(_MODULES[name])


def model_argument(name: str, model):
    """What the backend of ``name`` takes from a loaded model."""
    module = backend(name)
    return model.chain if module.TAKES == "chain" else model


def supports(name: str, model) -> bool:
    """Whether method ``name`` can evaluate ``model`` (``paper`` needs the backhoe's shape)."""
    module = backend(name)
    check = getattr(module, "supports", None)
    return True if check is None else bool(check(model.chain))
