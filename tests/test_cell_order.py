"""The launch order of cells (``warpcell.cell_order``): a permutation that keeps neighbours in space together."""

import numpy as np

from warpcell import cell_order, initial


def _steps(origin, order, L):
    """Distances (periodic) between the patch origins of consecutive cells in ``order``."""
    d = np.abs(np.diff(origin[order, :2].astype(float), axis=0))
    return np.hypot(*np.minimum(d, L - d).T)


def test_spatial_order_is_a_permutation_that_walks_between_neighbours():
    L, N = 400, 896
    centres = initial.random_centres(N, L, L, seed=1)
    origin = np.concatenate([np.floor(centres).astype(np.int32), np.zeros((N, 1), np.int32)], axis=1)
    order = cell_order.spatial_order(origin, L, L)
    assert order.dtype == np.int32 and np.array_equal(np.sort(order), np.arange(N))
    spacing = np.sqrt(L * L / N)
    assert np.median(_steps(origin, order, L)) < 1.5 * spacing  # along the curve: the next cell is a neighbour
    assert np.median(_steps(origin, np.arange(N), L)) > 10 * spacing  # as drawn: anywhere on the lattice

