"""The soil load at the bucket teeth (docs/DESIGN.md, "The soil load at the teeth").

A resistive force of magnitude ``Fr`` acts on the bucket at the teeth, in
the boom plane.  With ``e_f`` the swing frame's forward axis and ``e_u`` up::

    Ft = Fr cos(eta),  Fn = Fr sin(eta)           (Koivo et al.: eta = 0.1 rad)
    t = cos(rho) e_f + sin(rho) e_u,  n = -sin(rho) e_f + cos(rho) e_u
    F = Ft t + Fn n                               (world frame, on the bucket)

and the actuators supply ``tau = M a + h + g - J_teethᵀ F``.  The paper's
eq. (14) is another formula; :func:`backhoe.paper.eq14.paper_load_vector`
evaluates it as printed so that the audit can measure it against ``-Jᵀ F``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from backhoe.exceptions import StateError
from backhoe.geometry import body_frames

KOIVO_ETA = 0.1  # rad

# The ranges the convention gives the three numbers.  Fr is a magnitude; rho
# turns t once round the boom plane; eta splits Fr into parts Ft = Fr cos(eta)
# and Fn = Fr sin(eta) that are both >= 0 (the direction of F is rho + eta, so
# every direction is still reachable).  Outside them a value is a typo, not a
# load: SoilLoad refuses it.
RESISTIVE_FORCE_MIN = 0.0                       # N
DIGGING_ANGLE_RANGE = (-math.pi, math.pi)       # rad
ETA_RANGE = (0.0, math.pi / 2)                  # rad


@dataclass(frozen=True)
class SoilLoad:
    """A soil load at the teeth: its magnitude and the two angles that turn it in the boom plane.

    Attributes
    ----------
    resistive_force : float
        Fr, N, >= 0.
    digging_angle : float
        rho, rad, in [-pi, pi]: the direction of t from the forward axis, towards up.
    eta : float
        rad, in [0, pi/2]: Ft = Fr cos(eta) along t, Fn = Fr sin(eta) along n.

    Raises
    ------
    StateError
        A value that is not a finite number in its range, naming the field.
    """

    resistive_force: float
    digging_angle: float
    eta: float = KOIVO_ETA

    def __post_init__(self) -> None:
        _check_range("resistive_force", self.resistive_force, RESISTIVE_FORCE_MIN, math.inf, "N, a magnitude")
        _check_range("digging_angle", self.digging_angle, *DIGGING_ANGLE_RANGE, "rad")
        _check_range("eta", self.eta, *ETA_RANGE, "rad")

    @property
    def tangential(self) -> float:
        """Ft = Fr cos(eta), N."""
        return self.resistive_force * math.cos(self.eta)

    @property
    def normal(self) -> float:
        """Fn = Fr sin(eta), N."""
        return self.resistive_force * math.sin(self.eta)


def _check_range(name: str, value, low: float, high: float, unit: str) -> None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise StateError(name, repr(value), f"a number ({unit})") from None
    if not (math.isfinite(number) and low <= number <= high):
        span = f">= {low:.6g}" if high == math.inf else f"from {low:.6g} to {high:.6g}"
        raise StateError(name, repr(value), f"a finite number {span} ({unit})")


PAPER_LOAD = SoilLoad(7626.0, math.radians(75.82), KOIVO_ETA)  # Table I


def soil_force(forward_axis: npt.ArrayLike, load: SoilLoad) -> np.ndarray:
    """World force on the bucket at the teeth.

    Parameters
    ----------
    forward_axis : array_like, shape (..., 3)
        e_f, the swing frame's forward axis (horizontal unit vector).
    load : SoilLoad

    Returns
    -------
    ndarray, shape (..., 3)
        F = Ft t + Fn n, world frame, N.
    """
    return resolved_force(forward_axis, load.resistive_force, load.digging_angle, load.eta)


def resolved_force(forward_axis: npt.ArrayLike, resistive_force: npt.ArrayLike, digging_angle: npt.ArrayLike,
                   eta: npt.ArrayLike) -> np.ndarray:
    """F = Ft t + Fn n for arrays of Fr [N], rho [rad], eta [rad] of shape (...,); returns (..., 3)."""
    e_f = np.asarray(forward_axis, dtype=float)
    e_u = np.array([0.0, 0.0, 1.0])
    fr, rho, eta = (np.asarray(x, dtype=float)[..., None] for x in (resistive_force, digging_angle, eta))
    tangent = np.cos(rho) * e_f + np.sin(rho) * e_u
    normal = -np.sin(rho) * e_f + np.cos(rho) * e_u
    return fr * np.cos(eta) * tangent + fr * np.sin(eta) * normal


def forward_axis(chain: Any, q: npt.ArrayLike) -> np.ndarray:
    """e_f: the first body's x axis, made horizontal, shape (..., 3).

    For the backhoe this is the swing frame's forward axis
    (cos q_swing, sin q_swing, 0).  For another chain it is the same
    construction, world x when the first body's x axis is vertical.
    """
    (rot, _), = body_frames(chain, q, bodies=1)
    x_axis = rot[..., :, 0] * np.array([1.0, 1.0, 0.0])
    norm = np.linalg.norm(x_axis, axis=-1, keepdims=True)
    safe = np.where(norm > 1e-9, norm, 1.0)
    return np.where(norm > 1e-9, x_axis / safe, np.array([1.0, 0.0, 0.0]))


def soil_force_at(chain: Any, q: npt.ArrayLike, load: SoilLoad) -> np.ndarray:
    """The soil force for states q of a chain.

    Parameters
    ----------
    chain : Chain
        A model's chain (``model.chain``).  Typed ``Any``: this module sits
        below the model layer and may not import it.
    q : array_like, shape (..., nq)
        Joint angles, rad.
    load : SoilLoad

    Returns
    -------
    ndarray, shape (..., 3)
        World frame, N, on the bucket at the teeth.
    """
    return soil_force(forward_axis(chain, q), load)
