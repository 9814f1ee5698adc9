"""Runtime stability checks (MODEL.md §6): stop a blow-up with a message that names cell, step and cause."""

from __future__ import annotations

import numpy as np

from warpcell.errors import StabilityError
from warpcell.parameters import ModelParameters, Numerics


def _explicit_limit(model: ModelParameters) -> float:
    # The Laplacian (diffusivity 2 gamma lambda) plus the double well's curvature: measured limits of a lone
    # cell lie 2-4 % above this (docs/ACCURACY.md); tissues at small gamma lambda go unstable sooner.
    g, lam = model.gamma, model.lambda_
    return 1.0 / (8.0 * g * lam + 4.0 * g / lam) if g > 0 else float("inf")


def _dt_hint(model: ModelParameters, numerics: Numerics) -> str:
    return (
        f"likely cause: dt = {numerics.dt:g} too large for gamma = {model.gamma:g}, lambda = {model.lambda_:g} "
        f"(explicit limit ~ 1/(8 gamma lambda + 4 gamma/lambda) = {_explicit_limit(model):.3g}) or stiff area/repulsion terms (mu = {model.mu:g}, "
        f"kappa = {model.kappa:g}); reduce dt"
    )


def _overshoot_hint(model: ModelParameters, numerics: Numerics) -> str:
    # A finite phi above the bound at a dt far below the limit: weak tension lets a compressed cell fill past
    # phi = 1 to meet the area term, the same at any dt (scripts/relaxation_phi_peak.py, docs/FIGURES.md).
    return (
        f"likely cause: maybe not dt (= {numerics.dt:g}, under half the explicit limit "
        f"{_explicit_limit(model):.3g}): at gamma = {model.gamma:g} against mu = {model.mu:g} a compressed cell's phi "
        "can rise past 1 to meet the area term at any dt; if half the dt stops at the same time, raise "
        "numerics.phi_max (e.g. 2.5), else reduce dt" + _active_clause(model)
    )


def _active_clause(model: ModelParameters) -> str:
    # At weak tension the active flow, not the diffusion, sets the step's limit (docs/ACCURACY.md §1); there is no
    # formula for it yet, so the hint quotes the measured case.
    if model.zeta == 0:
        return ""
    return (f" (with activity, zeta = {model.zeta:g}, the flow can set a far lower limit at weak tension: Heun's is "
            "0.44-0.48 at gamma = 0.01, |zeta| = 0.08, docs/ACCURACY.md §1)")


def _edge_hint(numerics: Numerics) -> str:
    resume = "a stopped run goes on with 'warpcell resume STORE --patch P'"
    if numerics.patch_max:
        return (f"likely cause: the patches, which grow up to patch_max = {numerics.patch_max}, are too small for "
                f"this cell; raise 'patch_max' (odd; {resume}) or check for a blow-up")
    return (f"likely cause: the patch is too small for this cell; raise 'patch' (odd; {resume}), let the patches "
            "grow with 'patch_max', or check for a blow-up")


def diagnose_health(health: np.ndarray, models: list[ModelParameters], sizes: list[int], numerics: Numerics,
                    step: int, time: float) -> None:
    """Raise ``StabilityError`` for the first unhealthy cell in ``health`` (rows from ``Stepper.health``).
    ``models[b]`` holds the ``sizes[b]`` cells of replica b (one entry for a lone run): a message about a
    cell of a batch names its replica and quotes that replica's coefficients."""
    bad, lo, hi, edge, area = (health[:, k] for k in range(5))
    where = f"step {step} (t = {time:g})"
    starts = np.cumsum([0] + list(sizes))

    def replica(cell: int) -> int:
        return int(np.searchsorted(starts, cell, side="right") - 1)

    def fail(cell: int, what: str, cause=None):
        b = replica(cell)
        who = f"cell {cell}" if len(models) == 1 else f"replica {b}, cell {cell - starts[b]}"
        cause = cause or _dt_hint(models[b], numerics)
        raise StabilityError(f"blow-up at {where}: {who} {what}; {cause}", cell=int(cell), step=step)

    A0 = np.repeat([m.A0 for m in models], sizes)

    if np.any(bad > 0):
        fail(np.argmax(bad > 0), "has non-finite values (NaN or inf)")
    out_of_range = (lo < numerics.phi_min) | (hi > numerics.phi_max)
    if np.any(out_of_range):
        i = int(np.argmax(out_of_range))
        m = models[replica(i)]
        overshoot = lo[i] >= numerics.phi_min and numerics.dt < 0.5 * _explicit_limit(m)
        fail(i, f"has phi in [{lo[i]:.3g}, {hi[i]:.3g}], outside [{numerics.phi_min:g}, {numerics.phi_max:g}]",
             _overshoot_hint(m, numerics) if overshoot else None)
    if np.any(area > numerics.area_max * A0):
        i = int(np.argmax(area / A0))
        fail(i, f"has area sum(phi^2) = {area[i]:.4g} > {numerics.area_max:g} A0")
    if np.any(area < numerics.area_min * A0):
        i = int(np.argmin(area / A0))
        fail(
            i,
            f"dissolved: area sum(phi^2) = {area[i]:.4g} < {numerics.area_min:g} A0",
            f"likely cause: the area constraint mu = {models[replica(i)].mu:g} is too weak to hold a cell (MODEL.md §7) or dt is too large",
        )
    if np.any(edge > numerics.edge_max):
        i = int(np.argmax(edge))
        fail(
            i,
            f"reaches its patch edge (max |phi| there = {edge[i]:.3g} > edge_max = {numerics.edge_max:g})",
            _edge_hint(numerics),
        )
