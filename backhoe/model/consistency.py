"""Physical consistency of a chain's bodies, reported as findings.

A rigid body is physically possible when its inertia about the COM is
positive definite and its principal moments satisfy the triangle
inequalities (I1 + I2 >= I3 and permutations); for a body of positive mass
this is the same as a positive definite 4x4 pseudo-inertia.  An
inconsistency is a *finding*, not an error: computations go on and report
it (docs/DESIGN.md), because auditing a flawed model is part of the job.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Relative slack for round-off in the inequalities (of the largest moment).
_RTOL = 1e-12


@dataclass(frozen=True)
class Finding:
    """One inconsistency of one body."""

    link: str
    condition: str
    detail: str

    def __str__(self) -> str:
        return f"link {self.link!r}: {self.condition}: {self.detail}"


def body_findings(name: str, mass: float, inertia_com: np.ndarray) -> list:
    """Findings for one body: mass [kg], inertia about the COM (3, 3) [kg·m²]."""
    moments = np.linalg.eigvalsh(0.5 * (inertia_com + inertia_com.T))
    scale = max(float(np.max(np.abs(moments))), 1e-300)
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if mass == 0.0:
        if scale > 1e-300 and np.any(np.abs(moments) > 0.0):
            return [Finding(name, "massless body with non-zero inertia",
                            f"principal moments ({shown}) kg·m²")]
        return []
    out = []
    if moments[0] <= _RTOL * scale:
        out.append(Finding(name, "inertia about the COM not positive definite",
                           f"principal moments ({shown}) kg·m², smallest {moments[0]:.6g} <= 0"))
    gap = moments[0] + moments[1] - moments[2]
    if not out and gap < -_RTOL * scale:  # only meaningful for positive moments
        out.append(Finding(name, "triangle inequality I1 + I2 >= I3 violated",
                           f"principal moments ({shown}) kg·m²: "
                           f"{moments[0]:.6g} + {moments[1]:.6g} - {moments[2]:.6g} = {gap:.6g} < 0"))
    return out


def chain_findings(chain) -> list:
    """Physical-consistency findings of every body of a :class:`~backhoe.model.chain.Chain`."""
    out = []
    for body in chain.bodies:
        out.extend(body_findings(body.name, body.mass, body.inertia))
    return out


def massless_warnings(chain) -> list:
    """A line per moving joint whose body and everything beyond it has no mass."""
    out, mass_beyond = [], 0.0
    for joint, body in zip(reversed(chain.joints), reversed(chain.bodies)):
        mass_beyond += body.mass
        if mass_beyond == 0.0:
            out.append(f"joint {joint.name!r}: its link and everything beyond it have no mass; "
                       "without a tip force its torque is always 0")
    return out[::-1]
