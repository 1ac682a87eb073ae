"""The contract every backend module of :mod:`backhoe.dynamics` satisfies.

A backend is a *module* (imported on first use), checked against these
protocols when the registry hands it out (:func:`backhoe.dynamics.backend`).
All arrays are validated float64 by :mod:`backhoe.api` before they reach a
backend, with one common batch shape ``B`` (any number of leading
dimensions, possibly none) and SI units: q rad, v rad/s, a rad/s², forces
N in the world frame, torques N·m, M kg·m² (all joints are revolute).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class Backend(Protocol):
    """One inverse-dynamics implementation.

    ``TAKES`` says what the functions receive as ``model``: ``"chain"``, the
    neutral :class:`backhoe.model.chain.Chain` (Lagrange-Euler, Newton-Euler,
    the printed closed form), or ``"model"``, the loaded
    :class:`backhoe.model.load.Model` (Pinocchio, which parses the URDF
    itself).
    """

    TAKES: str

    def inverse_dynamics(self, model, q, v, a, tip_force=None):
        """tau = M a + h + g - J_tipᵀ F, shape (B..., nq).

        q, v, a (B..., nq); ``tip_force`` (B..., 3), world frame, applied at
        the tip frame's origin, or None.
        """

    def mass_matrix(self, model, q):
        """M(q), shape (B..., nq, nq), symmetric."""

    def gravity(self, model, q):
        """g(q) = dV/dq, shape (B..., nq)."""

    def velocity_term(self, model, q, v):
        """h(q, v) = C(q, v) v, shape (B..., nq)."""


@runtime_checkable
class PartialBackend(Backend, Protocol):
    """A backend that evaluates only some models, and only some of their joints.

    ``supports(chain)`` tells whether it can evaluate a chain;
    ``SUPPORTS_TEXT`` says, for an error message, what it needs;
    ``EVALUATED_JOINTS`` names the joints it evaluates (it reports 0 for the
    others, which comparisons leave out).
    """

    SUPPORTS_TEXT: str
    EVALUATED_JOINTS: tuple

    def supports(self, chain) -> bool:
        """Whether the backend can evaluate ``chain``."""
