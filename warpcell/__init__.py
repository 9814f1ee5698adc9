"""warpcell: multi-phase-field simulation of epithelial monolayers on NVIDIA Warp.

The engine (``Simulation``, ``ModelParameters``, ``Numerics``) is imported on first use, so the
I/O modules (``warpcell.scene``, ``warpcell.trajectory``, ``warpcell.checkpoint``) and
``warpcell.analysis`` work without loading Warp.
"""

from warpcell.errors import ParameterError, SceneError, StabilityError, StoreError, WarpcellError

__version__ = "0.1.0"
__all__ = ["Simulation", "ModelParameters", "Numerics", "WarpcellError", "ParameterError", "SceneError",
           "StoreError", "StabilityError", "__version__"]

_ENGINE = {"Simulation": "warpcell.simulation", "ModelParameters": "warpcell.parameters", "Numerics": "warpcell.parameters"}


def __getattr__(name):
    if name in _ENGINE:
        import importlib

        return getattr(importlib.import_module(_ENGINE[name]), name)
    raise AttributeError(f"module 'warpcell' has no attribute {name!r}")
