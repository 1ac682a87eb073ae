"""The ``pinocchio.Model`` of a loaded model, read by Pinocchio's own URDF parser.

Pinocchio is imported here on first use only (``import pinocchio`` takes
about 0.12 s; ``import backhoe`` and the other methods never need it).
"""

from __future__ import annotations

import numpy as np

from backhoe.exceptions import URDFError


def pinocchio_model(chain, urdf_xml: str):
    """``pinocchio.buildModelFromXML(urdf_xml)`` with the chain's gravity, checked against the chain.

    Raises
    ------
    URDFError
        When Pinocchio reads other joints, in another order, than the chain
        has, or lacks the chain's tip frame.
    """
    import pinocchio  # for speed: only a caller of Pinocchio pays for its import

    model = pinocchio.buildModelFromXML(urdf_xml)
    names = tuple(model.names[1:])
    if names != chain.joint_names:
        raise URDFError(chain.source or chain.name,
                        f"Pinocchio reads joints {names}, the chain has {chain.joint_names}")
    if not model.existFrame(chain.tip_frame):
        raise URDFError(chain.source or chain.name, f"Pinocchio has no frame {chain.tip_frame!r}")
    model.gravity.linear = np.asarray(chain.gravity, dtype=float)
    return model
