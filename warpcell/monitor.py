"""Runtime stability checks (MODEL.md §6): stop a blow-up with a message that names cell, step and cause."""

from __future__ import annotations

import numpy as np

from warpcell.errors import StabilityError
from warpcell.parameters import ModelParameters, Numerics


def diagnose_health(health: np.ndarray, model: ModelParameters, numerics: Numerics, step: int, time: float) -> None:
    """Raise ``StabilityError`` for the first unhealthy cell in ``health`` (rows from ``Stepper.health``)."""
    bad, lo, hi, edge, area = (health[:, k] for k in range(5))
    # The Laplacian (diffusivity 2 gamma lambda) plus the double well's curvature: measured limits of a lone
    # cell lie 2-4 % above this (docs/ACCURACY.md); tissues at small gamma lambda go unstable sooner.
    g, lam = model.gamma, model.lambda_
    limit = 1.0 / (8.0 * g * lam + 4.0 * g / lam) if g > 0 else float("inf")
    dt_hint = (
        f"likely cause: dt = {numerics.dt:g} too large for gamma = {g:g}, lambda = {lam:g} "
        f"(explicit limit ~ 1/(8 gamma lambda + 4 gamma/lambda) = {limit:.3g}) or stiff area/repulsion terms (mu = {model.mu:g}, "
        f"kappa = {model.kappa:g}); reduce dt"
    )
    where = f"step {step} (t = {time:g})"
    A0 = model.A0

    def fail(cell: int, what: str, cause: str):
        raise StabilityError(f"blow-up at {where}: cell {cell} {what}; {cause}", cell=int(cell), step=step)

    if np.any(bad > 0):
        fail(np.argmax(bad > 0), "has non-finite values (NaN or inf)", dt_hint)
    out_of_range = (lo < numerics.phi_min) | (hi > numerics.phi_max)
    if np.any(out_of_range):
        i = int(np.argmax(out_of_range))
        fail(i, f"has phi in [{lo[i]:.3g}, {hi[i]:.3g}], outside [{numerics.phi_min:g}, {numerics.phi_max:g}]", dt_hint)
    if np.any(area > numerics.area_max * A0):
        i = int(np.argmax(area))
        fail(i, f"has area sum(phi^2) = {area[i]:.4g} > {numerics.area_max:g} A0", dt_hint)
    if np.any(area < numerics.area_min * A0):
        i = int(np.argmin(area))
        fail(
            i,
            f"dissolved: area sum(phi^2) = {area[i]:.4g} < {numerics.area_min:g} A0",
            f"likely cause: the area constraint mu = {model.mu:g} is too weak to hold a cell (MODEL.md §7) or dt is too large",
        )
    if np.any(edge > numerics.edge_max):
        i = int(np.argmax(edge))
        fail(
            i,
            f"reaches its patch edge (max |phi| there = {edge[i]:.3g} > edge_max = {numerics.edge_max:g})",
            "likely cause: the patch is too small for this cell; raise 'patch' (odd) or check for a blow-up",
        )
