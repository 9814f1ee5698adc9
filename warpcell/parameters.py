"""Frozen descriptions of a run: the model's coefficients and the numerical method.

Config names follow MODEL.md §1 (``lambda`` is spelt ``lambda_`` in Python).  Every value is
checked when the object is built, so an impossible parameter fails before anything runs.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, replace
from typing import Any, Mapping

from warpcell.errors import ParameterError
from warpcell.kernels.terms import Terms


def _check(name: str, value: Any, ok: bool, allowed: str) -> None:
    if not ok:
        raise ParameterError(f"parameter {name} = {value!r} is not allowed: it must be {allowed}")


def _side_or_zero(value: Any) -> bool:
    """A patch side (an odd integer >= 5) or 0, its 'none'."""
    return isinstance(value, int) and (value == 0 or (value >= 5 and value % 2 == 1))


def _real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"parameter {name} = {value!r} is not allowed: it must be a finite number")
    return float(value)


@dataclass(frozen=True)
class ModelParameters:
    """The coefficients of the free energy and the dynamics (MODEL.md §1-2)."""

    R: float = 8.0
    lambda_: float = 4.0
    gamma: float = 0.05
    mu: float = 3.0
    kappa: float = 0.2
    xi: float = 1.0
    zeta: float = 0.0
    K: float = 2e-5
    J: float = 4e-3

    def __post_init__(self):
        for name in ("R", "lambda_", "gamma", "mu", "kappa", "xi", "zeta", "K", "J"):
            object.__setattr__(self, name, _real(name.rstrip("_"), getattr(self, name)))
        _check("R", self.R, self.R > 0, "> 0 (the target cell radius)")
        _check("lambda", self.lambda_, self.lambda_ > 0, "> 0 (the interface width)")
        _check("xi", self.xi, self.xi > 0, "> 0 (the substrate friction)")
        for name in ("gamma", "mu", "kappa", "K"):
            _check(name, getattr(self, name), getattr(self, name) >= 0, ">= 0")

    @property
    def A0(self) -> float:
        """Target area pi R^2."""
        return math.pi * self.R**2

    def terms(self, diagnostics: bool = False) -> Terms:
        """The terms whose coefficients are non-zero: only these are compiled in."""
        return Terms(
            cahn_hilliard=self.gamma != 0,
            area=self.mu != 0,
            repulsion=self.kappa != 0,
            active=self.zeta != 0,
            alignment=self.K != 0,
            vorticity=self.J != 0,
            diagnostics=diagnostics,
        )

    def passive(self) -> "ModelParameters":
        """The same cells without activity or director dynamics (the relaxation of MODEL.md §7)."""
        return replace(self, zeta=0.0, K=0.0, J=0.0)


INTEGRATORS = ("heun", "euler", "rkl2")
STENCILS = ("5pt", "9pt")
PRECISIONS = ("float32", "float64")


@dataclass(frozen=True)
class Numerics:
    """How the model is discretised and integrated (MODEL.md §3, §5) and how blow-ups are caught (§6)."""

    dt: float = 0.1
    integrator: str = "heun"
    stages: int = 5  # stages of the Runge-Kutta-Legendre (rkl2) super-time-step
    stencil: str = "5pt"
    precision: str = "float32"
    patch: int = 0  # patch side P (odd); 0 = sized from R and lambda
    patch_max: int = 0  # patches grow up to this side when a cell nears its edge (odd); 0 = they never grow
    check_every: int = 10  # steps between stability checks
    area_min: float = 0.1  # a cell with sum phi^2 below this fraction of A0 has dissolved
    area_max: float = 2.0  # ... above this fraction it has blown up
    phi_min: float = -0.5
    phi_max: float = 1.5
    edge_max: float = 0.01  # largest |phi| allowed on the patch edge
    deterministic: bool = False  # fixed-point lattice sums: bit-exact reruns and restarts on CUDA too, at a cost

    def __post_init__(self):
        _check("dt", self.dt, _real("dt", self.dt) > 0, "> 0")
        _check("integrator", self.integrator, self.integrator in INTEGRATORS, f"one of {INTEGRATORS}")
        _check("stages", self.stages, isinstance(self.stages, int) and self.stages >= 2, "an integer >= 2")
        _check("stencil", self.stencil, self.stencil in STENCILS, f"one of {STENCILS}")
        _check("precision", self.precision, self.precision in PRECISIONS, f"one of {PRECISIONS}")
        _check("patch", self.patch, _side_or_zero(self.patch), "0 (automatic) or an odd integer >= 5")
        _check("patch_max", self.patch_max, _side_or_zero(self.patch_max), "0 (patches never grow) or an odd integer >= 5")
        _check("check_every", self.check_every, isinstance(self.check_every, int) and self.check_every >= 1, "an integer >= 1")
        _check("area_min", self.area_min, 0 < _real("area_min", self.area_min) < 1, "in (0, 1)")
        _check("area_max", self.area_max, _real("area_max", self.area_max) > 1, "> 1")
        _check("phi_min", self.phi_min, _real("phi_min", self.phi_min) < 0, "< 0")
        _check("phi_max", self.phi_max, _real("phi_max", self.phi_max) > 1, "> 1")
        _check("edge_max", self.edge_max, 0 < _real("edge_max", self.edge_max) < 1, "in (0, 1)")
        _check("deterministic", self.deterministic, isinstance(self.deterministic, bool), "true or false")

    def patch_size(self, model: ModelParameters) -> int:
        """The patch side: given, or 2 ceil(R + 3 lambda) + 1, so a round cell's tail at the edge is ~e^-6."""
        if self.patch:
            return self.patch
        return 2 * math.ceil(model.R + 3.0 * model.lambda_) + 1


_MODEL_KEYS = {"R": "R", "lambda": "lambda_", "gamma": "gamma", "mu": "mu", "kappa": "kappa", "xi": "xi", "zeta": "zeta", "K": "K", "J": "J"}
_NUMERIC_KEYS = {f: f for f in Numerics.__dataclass_fields__}


def from_mapping(params: Mapping[str, Any]) -> tuple[ModelParameters, Numerics]:
    """Split a flat mapping of config names (MODEL.md §1 plus ``dt``, ``integrator``, ...) into the two records."""
    model, numerics = {}, {}
    for key, value in params.items():
        if key in _MODEL_KEYS:
            model[_MODEL_KEYS[key]] = value
        elif key in _NUMERIC_KEYS:
            numerics[key] = value
        else:
            known = list(_MODEL_KEYS) + list(_NUMERIC_KEYS)
            near = difflib.get_close_matches(key, known, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else f"; known: {', '.join(known)}"
            raise ParameterError(f"unknown parameter {key!r}{hint}")
    return ModelParameters(**model), Numerics(**numerics)
