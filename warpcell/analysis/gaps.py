"""Gaps in the monolayer and cell-size statistics (MODEL.md §8, paper Fig. 7).

A node is empty where Σφ < 0.2; gaps are its connected empty regions on the periodic lattice.
"""

import numpy as np

from .lattice import region_areas


def empty_fraction(phi_total, threshold=0.2):
    """Fraction of the lattice where Σφ < ``threshold``."""
    return float(np.mean(np.asarray(phi_total) < threshold))


def gap_areas(phi_total, threshold=0.2):
    """Areas (nodes) of the connected empty regions Σφ < ``threshold``, periodic."""
    return region_areas(np.asarray(phi_total) < threshold)


def cell_area_distribution(areas, R, bins=30, range=None):
    """Histogram of cell areas A_i in units of the target area πR².

    Returns (centres, density): bin centres of A_i/(πR²) and the probability density.
    """
    scaled = np.asarray(areas, float).ravel() / (np.pi * R**2)
    density, edges = np.histogram(scaled, bins=bins, range=range, density=True)
    return 0.5 * (edges[1:] + edges[:-1]), density
