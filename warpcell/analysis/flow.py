"""Flow observables of the tissue velocity v = Σ φ_i v_i (MODEL.md §8, paper Fig. 6).

Derivatives are central differences on the periodic lattice; ω = ∂x v_y - ∂y v_x.
"""

import numpy as np
import scipy.fft

from .lattice import ddx, ddy, region_areas


def v_rms(vx, vy):
    """Root-mean-square speed sqrt(<vx² + vy²>) over the lattice."""
    return float(np.sqrt(np.mean(np.square(vx) + np.square(vy))))


def vorticity(vx, vy):
    """ω = ∂x v_y - ∂y v_x (positive for counter-clockwise rotation, x right and y up)."""
    return ddx(vy) - ddy(vx)


def divergence(vx, vy):
    """∇·v = ∂x v_x + ∂y v_y; the paper reports its mean absolute value."""
    return ddx(vx) + ddy(vy)


def radial_correlation(f):
    """Periodic autocorrelation of ``f`` (mean removed), averaged over rings of unit width.

    Returns (r, C) for r = 0, 1, ... up to half the shorter side, normalised by C(0).
    """
    f = np.asarray(f, float) - np.mean(f)
    ly, lx = f.shape
    power = np.abs(scipy.fft.rfft2(f)) ** 2
    corr = scipy.fft.irfft2(power, s=f.shape)
    dy = np.minimum(np.arange(ly), ly - np.arange(ly))
    dx = np.minimum(np.arange(lx), lx - np.arange(lx))
    ring = np.rint(np.hypot(dy[:, None], dx[None, :])).astype(int).ravel()
    n_r = min(lx, ly) // 2 + 1
    keep = ring < n_r
    total = np.bincount(ring[keep], weights=corr.ravel()[keep], minlength=n_r)
    count = np.bincount(ring[keep], minlength=n_r)
    c = total / count
    return np.arange(n_r, dtype=float), c / c[0]


def vorticity_correlation(vx, vy):
    """Vorticity autocorrelation C_ω(r), radially averaged and normalised by C_ω(0)."""
    return radial_correlation(vorticity(vx, vy))


def vorticity_length(r, c):
    """Position of the first local minimum of C_ω(r) (the paper's vorticity length); NaN if none."""
    c = np.asarray(c)
    interior = np.flatnonzero((c[1:-1] <= c[:-2]) & (c[1:-1] < c[2:]))
    return float(r[interior[0] + 1]) if interior.size else float("nan")


def okubo_weiss(vx, vy):
    """Okubo–Weiss field W = -det ∇v (paper eqn 12): W < 0 where rotation beats strain.

    For a rigid rotation at rate Ω, W = -Ω²; for a pure strain W > 0; for a simple shear W = 0.
    (For incompressible flow W is a quarter of the usual s² - ω².)
    """
    return -(ddx(vx) * ddy(vy) - ddy(vx) * ddx(vy))


def vortex_areas(W):
    """Areas (nodes) of the vortices: connected W < 0 regions, joined across the periodic edges."""
    return region_areas(np.asarray(W) < 0)
