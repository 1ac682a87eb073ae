"""The link parameters in the paper's convention, read off a neutral chain.

The printed expressions (:mod:`backhoe.paper.closed_form`) take, per link i,
the COM (x̄_i, ȳ_i) from the paper's DH frame {i} at the link's *distal* end
and Izz_i about that origin.  :func:`paper_parameters` reads them off any
neutral chain of the backhoe's shape (COM from the proximal joint, inertia
about the COM)::

    a_i  = x translation of the next joint's (or the tip's) origin
    x̄_i  = com_x - a_i,      ȳ_i = com_z          (neutral link frame)
    Izz_i = I_com[y, y] + m_i (x̄_i² + ȳ_i²)       (about the distal origin)

so that one physical model gives the same torques in the closed form as in
the three other methods, whatever reading its parameter set was written in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PaperParameters:
    """Link parameters in the paper's convention, links 2, 3, 4 (boom, arm, bucket).

    Attributes
    ----------
    length : ndarray, shape (3,)
        a2, a3, a4, m.
    mass : ndarray, shape (3,)
        m2, m3, m4, kg.
    x_bar, y_bar : ndarray, shape (3,)
        COM from the distal frame {i}, along the link and up in the boom
        plane, m.
    izz : ndarray, shape (3,)
        Izz about the origin of frame {i}, kg·m².
    g : float
        |g|, m/s².

    :mod:`backhoe.paper.symbolic` fills the same fields with sympy symbols.
    """

    length: np.ndarray
    mass: np.ndarray
    x_bar: np.ndarray
    y_bar: np.ndarray
    izz: np.ndarray
    g: float


def paper_parameters(chain) -> PaperParameters:
    """The paper's a_i, m_i, (x̄_i, ȳ_i) and Izz_i of a backhoe chain (neutral form in).

    ``chain`` must have the backhoe's shape
    (:func:`backhoe.dynamics.paper.supports`).
    """
    lengths = np.array([chain.joints[2].origin[0, 3], chain.joints[3].origin[0, 3],
                        chain.tip_origin[0, 3]], dtype=float)
    bodies = chain.bodies[1:4]
    mass = np.array([b.mass for b in bodies], dtype=float)
    x_bar = np.array([b.com[0] for b in bodies], dtype=float) - lengths
    y_bar = np.array([b.com[2] for b in bodies], dtype=float)
    # Izz about the distal origin (the neutral y axis is the paper's joint axis): planar parallel axes
    izz = np.array([b.inertia[1, 1] for b in bodies], dtype=float) + mass * (x_bar ** 2 + y_bar ** 2)
    return PaperParameters(lengths, mass, x_bar, y_bar, izz, float(-chain.gravity[2]))
