"""warpcell: multi-phase-field simulation of epithelial monolayers on NVIDIA Warp."""

from warpcell.errors import ParameterError, SceneError, StabilityError, StoreError, WarpcellError
from warpcell.parameters import ModelParameters, Numerics
from warpcell.simulation import Simulation

__version__ = "0.1.0"
__all__ = ["Simulation", "ModelParameters", "Numerics", "WarpcellError", "ParameterError", "SceneError",
           "StoreError", "StabilityError", "__version__"]
