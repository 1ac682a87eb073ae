"""backhoe: inverse dynamics of a swing-boom-arm-bucket excavator, three ways, cross-checked.

>>> import backhoe
>>> bh = backhoe.load_model("patel2014")
>>> tau = backhoe.inverse_dynamics(bh, q, v, a, method="newton_euler", tip_force=F)
"""

from backhoe.api import gravity, inverse_dynamics, mass_matrix, velocity_term
from backhoe.dynamics import METHODS, available_methods
from backhoe.exceptions import (BackhoeError, ParameterError, ParameterFileError, StateError,
                         UnknownNameError, UnphysicalModelError, URDFError)
from backhoe.model.load import Model, load_model
from backhoe.model.params import ParameterSet
from backhoe.paper.eq14 import paper_load_vector
from backhoe.soil import soil_force

__all__ = [
    "load_model", "Model", "ParameterSet", "inverse_dynamics", "mass_matrix", "gravity",
    "velocity_term", "soil_force", "paper_load_vector", "METHODS", "available_methods",
    "BackhoeError", "ParameterError", "ParameterFileError", "URDFError", "StateError",
    "UnknownNameError", "UnphysicalModelError",
]
__version__ = "0.1.0"
