"""Pressures, flows and power of a cylinder from its force and its rate (docs/DESIGN.md, "Signs and hydraulics").

::

    A_head = pi D² / 4,  A_rod = pi (D² - d²) / 4
    F > 0 (pushing, head side):  p_head = (F + p_back A_rod) / A_head,  p_rod = p_back
    F < 0 (pulling, rod side):   p_rod = (-F + p_back A_head) / A_rod,  p_head = p_back
    Q = A_head l' extending,  A_rod |l'| retracting   (oil into the cylinder, m³/s)
    P = F l'                                           (W, > 0 when the cylinder does work)

With no back pressure this is the design notes' ``p_head = F / A_head``,
``p_rod = -F / A_rod``.  A cylinder declared without a bore has no pressures
and no flow: the functions return None for it.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from backhoe.model.actuators import Cylinder


def bore_areas(cylinder: Cylinder) -> tuple[float, float] | None:
    """(A_head, A_rod), m²; None without a bore (the declaration gives bore and rod diameter both or neither)."""
    head, rod = cylinder.area_head, cylinder.area_rod
    return None if head is None or rod is None else (head, rod)


def pressures(cylinder: Cylinder, force: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray] | None:
    """(p_head, p_rod), arrays like ``force`` (N), in Pa; None without a bore."""
    areas = bore_areas(cylinder)
    if areas is None:
        return None
    area_head, area_rod = areas
    force = np.asarray(force, dtype=float)
    back = cylinder.back_pressure
    head = np.where(force > 0.0, (force + back * area_rod) / area_head, back)
    rod = np.where(force < 0.0, (-force + back * area_head) / area_rod, back)
    return head, rod


def flow(cylinder: Cylinder, rate: npt.ArrayLike) -> np.ndarray | None:
    """Oil flow into the cylinder, m³/s, from its rate l' (m/s); None without a bore."""
    areas = bore_areas(cylinder)
    if areas is None:
        return None
    area_head, area_rod = areas
    rate = np.asarray(rate, dtype=float)
    return np.where(rate > 0.0, area_head * rate, -area_rod * rate)


def power(force: npt.ArrayLike, rate: npt.ArrayLike) -> np.ndarray:
    """Hydraulic (mechanical) power F l', W."""
    return np.asarray(force, dtype=float) * np.asarray(rate, dtype=float)


def force_range(cylinder: Cylinder) -> tuple[float, float]:
    """(most pulling, most pushing) force at the working pressure, N; (-inf, inf) without a bore.

    Pushing: working pressure on the head side against the back pressure on
    the rod side; pulling: the other way round.
    """
    areas = bore_areas(cylinder)
    p, back = cylinder.working_pressure, cylinder.back_pressure
    if areas is None or p is None:  # no bore: bore, rod and pressure are declared all or none
        return -np.inf, np.inf
    area_head, area_rod = areas
    push = p * area_head - back * area_rod
    pull = p * area_rod - back * area_head
    return -pull, push
