"""Vorticity, divergence, Okubo–Weiss, vortex areas and the vorticity length on planted flows."""

import numpy as np
import pytest
from scipy import ndimage
from scipy.special import jn_zeros

from warpcell.analysis import (divergence, okubo_weiss, radial_correlation, v_rms, vortex_areas,
                               vorticity, vorticity_correlation, vorticity_length)


def grid(ly, lx):
    y, x = np.mgrid[0:ly, 0:lx].astype(float)
    return x, y


def rankine(L=128, a=10.0, omega=0.01):
    x, y = grid(L, L)
    dx, dy = x - L // 2, y - L // 2
    r2 = dx**2 + dy**2
    factor = np.where(r2 < a**2, omega, omega * a**2 / np.maximum(r2, 1e-300))
    return -factor * dy, factor * dx, np.sqrt(r2)


def test_rankine_vortex_core_rotates_and_outside_strains():
    a, omega = 10.0, 0.01
    vx, vy, r = rankine(a=a, omega=omega)
    core, outer = r < a - 1.5, (r > a + 2) & (r < 40)
    w, W = vorticity(vx, vy), okubo_weiss(vx, vy)
    # A linear field: central differences are exact in the core (counter-clockwise: ω > 0).
    assert np.allclose(w[core], 2 * omega, rtol=1e-12)
    assert np.allclose(W[core], -omega**2, rtol=1e-12)
    # Outside: irrotational, W = Γ²/r⁴ > 0 up to the O(1/r²) truncation of central differences.
    assert np.all(W[outer] > 0)
    gamma = omega * a**2
    assert np.allclose(W[outer], gamma**2 / r[outer] ** 4, rtol=12 / (a + 2) ** 2)
    assert np.max(np.abs(w[outer])) < 0.01 * 2 * omega
    biggest = vortex_areas(W).max()
    assert np.count_nonzero(r < a - 1) <= biggest <= np.count_nonzero(r < a + 1)


def test_simple_shear_has_zero_okubo_weiss_and_its_vorticity():
    L, A = 64, 0.3
    k = 2 * np.pi / L
    x, y = grid(L, L)
    vx, vy = A * np.sin(k * y), np.zeros((L, L))
    assert np.all(okubo_weiss(vx, vy) == 0.0)
    assert np.all(divergence(vx, vy) == 0.0)
    expected = -A * k * np.cos(k * y)
    assert np.allclose(vorticity(vx, vy), expected, rtol=0, atol=A * k * k**2 / 6)


def test_divergence_and_v_rms_of_a_compressive_wave():
    L, A, B = 64, 0.2, -0.05
    k = 4 * np.pi / L
    x, y = grid(L, 2 * L)
    vx, vy = A * np.sin(k * x), np.full(x.shape, B)
    assert np.allclose(divergence(vx, vy), A * np.sin(k) * np.cos(k * x), atol=1e-15)
    assert np.allclose(divergence(vx, vy), A * k * np.cos(k * x), atol=A * k * k**2 / 6)
    assert v_rms(vx, vy) == pytest.approx(np.sqrt(A**2 / 2 + B**2), rel=1e-12)


def test_vortex_lattice_areas_are_merged_across_the_edges():
    # Cellular flow ψ = cos kx' + cos ky': v = (-k sin ky', k sin kx'), W = -k⁴ cos kx' cos ky',
    # a checkerboard of W < 0 squares of side π/k that touch only at corners. x' = x + ½ and
    # y' = y + ¼ keep nodes off the zero lines, so each square holds exactly (π/k)² nodes.
    # With k = 2π·2/64: 8 squares of 256 nodes, most cut by the box edges.
    L, m = 64, 2
    k = 2 * np.pi * m / L
    x, y = grid(L, L)
    vx, vy = -k * np.sin(k * (y + 0.25)), k * np.sin(k * (x + 0.5))
    W = okubo_weiss(vx, vy)
    areas = vortex_areas(W)
    assert areas.tolist() == [(L // (2 * m)) ** 2] * (2 * m * m)
    assert ndimage.label(W < 0)[1] > areas.size  # unmerged, the edge squares count twice


def test_vorticity_length_of_a_planted_cosine_is_the_first_minimum_of_J0():
    # ω ∝ cos(2πx/ℓ): the 1-D correlation along x has its minimum at ℓ/2, but the radial
    # average of cos(kr cos φ) is J0(kr), whose first minimum is at j_{1,1}/k = 0.610 ℓ.
    L, ell = 128, 32.0
    k = 2 * np.pi / ell
    x, y = grid(L, L)
    vx, vy = np.zeros((L, L)), np.sin(k * x) / k
    r, c = vorticity_correlation(vx, vy)
    assert c[0] == 1.0 and r[1] == 1.0
    assert abs(vorticity_length(r, c) - jn_zeros(1, 1)[0] / k) <= 1.0


def test_vorticity_length_of_gaussian_filtered_stream_function():
    # Stream function ψ = white noise filtered by a Gaussian of width σ: C_ψ ∝ exp(-r²/4σ²),
    # C_ω = ∇⁴C_ψ ∝ (u² - 8u + 8) e^{-u/2} with u = r²/2σ², first minimum at u = 6 - √12.
    sigma, L = 5.0, 256
    rng = np.random.default_rng(7)
    psi = ndimage.gaussian_filter(rng.normal(size=(L, L)), sigma, mode="wrap")
    vx = 0.5 * (np.roll(psi, -1, 0) - np.roll(psi, 1, 0))
    vy = -0.5 * (np.roll(psi, -1, 1) - np.roll(psi, 1, 1))
    r, c = vorticity_correlation(vx, vy)
    expected = sigma * np.sqrt(2 * (6 - np.sqrt(12)))
    assert abs(vorticity_length(r, c) - expected) <= 1.0
    assert c[int(expected)] < 0


def test_radial_correlation_of_white_noise_vanishes_beyond_zero():
    rng = np.random.default_rng(4)
    r, c = radial_correlation(rng.normal(size=(100, 120)))
    assert r.size == 51 and c[0] == 1.0
    assert np.max(np.abs(c[1:])) < 5 / np.sqrt(100 * 120 / 8)  # ~5σ of a ring of ≥ 8 nodes


def test_vorticity_length_is_nan_without_a_minimum():
    r = np.arange(10.0)
    assert np.isnan(vorticity_length(r, np.exp(-r)))
