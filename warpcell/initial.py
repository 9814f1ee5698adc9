"""Initial conditions (MODEL.md §7): random or triangular placement of sharp discs, reproducible from a seed."""

from __future__ import annotations

import math

import numpy as np

from warpcell.errors import ParameterError


def random_centres(N: int, Lx: int, Ly: int, seed: int, max_tries: int = 10000) -> np.ndarray:
    """Centres drawn uniformly; a candidate closer than sqrt(0.9) r_s (periodic) to an earlier one is rejected,
    r_s = floor(sqrt(Lx Ly / (N pi))), as in the code behind the paper."""
    r_s = math.floor(math.sqrt(Lx * Ly / (N * math.pi)))
    if r_s < 1:
        raise ParameterError(f"{N} cells do not fit on a {Lx}x{Ly} lattice (spacing r_s = 0); use fewer cells or a larger lattice")
    rng = np.random.default_rng(seed)
    box = np.array([Lx, Ly], dtype=float)
    min_d2 = 0.9 * r_s * r_s
    centres = np.empty((N, 2))
    placed = 0
    for _ in range(max_tries * N):
        c = rng.random(2) * box
        if placed:
            d = np.abs(centres[:placed] - c)
            d = np.minimum(d, box - d)
            if np.min(np.sum(d * d, axis=1)) < min_d2:
                continue
        centres[placed] = c
        placed += 1
        if placed == N:
            return centres
    raise ParameterError(f"could not place {N} cells on a {Lx}x{Ly} lattice with spacing {r_s}; use fewer cells or a larger lattice")


def triangular_centres(N: int, Lx: int, Ly: int) -> np.ndarray:
    """N centres on a triangular lattice of rows x columns = N that fills the box (rows offset by half a column)."""
    best = None
    for rows in range(1, N + 1):
        if N % rows:
            continue
        cols = N // rows
        a, b = Lx / cols, Ly / rows  # spacing along x, row spacing
        mismatch = abs(math.log(b / (a * math.sqrt(3) / 2)))
        if best is None or mismatch < best[0]:
            best = (mismatch, rows, cols)
    _, rows, cols = best
    a, b = Lx / cols, Ly / rows
    j, k = np.meshgrid(np.arange(cols), np.arange(rows))
    x = (j + 0.5 + 0.5 * (k % 2)) * a
    y = (k + 0.5) * b
    return np.stack([x.ravel() % Lx, y.ravel()], axis=1)


def disc_patches(centres: np.ndarray, radius: float, P: int, Lx: int, Ly: int) -> tuple[np.ndarray, np.ndarray]:
    """Sharp discs (phi = 1 within ``radius`` of the centre, periodic; 0 outside) on P x P patches centred
    on the nearest node: (phi (N, P, P), origin (N, 2) = (x0, y0))."""
    half = P // 2
    node = np.floor(centres + 0.5).astype(np.int64)
    origin = np.stack([(node[:, 0] - half) % Lx, (node[:, 1] - half) % Ly], axis=1).astype(np.int32)
    offs = np.arange(P)
    x = (origin[:, 0, None] + offs[None, :]) - centres[:, 0, None]  # (N, P) along columns
    y = (origin[:, 1, None] + offs[None, :]) - centres[:, 1, None]  # (N, P) along rows
    x = (x + Lx / 2) % Lx - Lx / 2
    y = (y + Ly / 2) % Ly - Ly / 2
    phi = (y[:, :, None] ** 2 + x[:, None, :] ** 2 <= radius * radius).astype(np.float64)
    return phi, origin


def initial_radius(R: float) -> float:
    """Radius of the starting discs: max(R/2, 4) (MODEL.md §7)."""
    return max(R / 2.0, 4.0)
