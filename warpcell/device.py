"""The device and float type, chosen once per simulation and passed everywhere."""

from __future__ import annotations

import numpy as np
import warp as wp

from warpcell.errors import ParameterError

_DTYPES = {"float32": (wp.float32, np.float32), "float64": (wp.float64, np.float64)}


def resolve_device(name: str | None = None):
    """``None``/``"auto"`` picks the first CUDA device if there is one, else the CPU."""
    wp.init()
    if name in (None, "auto"):
        return wp.get_device("cuda:0" if wp.is_cuda_available() else "cpu")
    try:
        return wp.get_device(name)
    except (ValueError, RuntimeError, KeyError) as exc:
        available = ", ".join(str(d) for d in wp.get_devices())
        raise ParameterError(f"device {name!r} is not available ({exc}); available: {available}, or 'auto'") from None


def resolve_dtype(precision: str):
    """Warp scalar type and numpy dtype for ``"float32"`` or ``"float64"``."""
    try:
        return _DTYPES[precision]
    except KeyError:
        raise ParameterError(f"precision {precision!r} is not allowed: use 'float32' or 'float64'") from None
