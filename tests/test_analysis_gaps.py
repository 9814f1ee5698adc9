"""Empty fraction, periodic gap areas and cell-area histograms on planted gaps."""

import numpy as np
import pytest

from warpcell.analysis import cell_area_distribution, empty_fraction, gap_areas


def planted_tissue(ly=50, lx=70):
    phi = np.full((ly, lx), 0.2)  # exactly at the threshold: not empty (Σφ < 0.2 is)
    phi[np.ix_([ly - 3, ly - 2, ly - 1, 0, 1, 2], [lx - 2, lx - 1, 0, 1, 2])] = 0.1  # corner
    y, x = np.mgrid[0:ly, 0:lx]
    phi[(x - 35) ** 2 + (y - 25) ** 2 < 16] = 0.0  # disc of 45 nodes
    phi[12:14, :] = 0.05                          # a band closing on itself across x
    return phi


def test_planted_gaps_have_their_areas_across_the_edges():
    phi = planted_tissue()
    disc = int(np.count_nonzero((np.arange(-4, 5)[:, None] ** 2 + np.arange(-4, 5) ** 2) < 16))
    assert sorted(gap_areas(phi)) == sorted([6 * 5, disc, 2 * 70])
    assert empty_fraction(phi) == pytest.approx((30 + disc + 140) / (50 * 70))


def test_no_gaps_in_a_full_tissue_and_threshold_is_strict():
    phi = np.full((20, 20), 0.2)
    assert empty_fraction(phi) == 0.0 and gap_areas(phi).size == 0
    assert empty_fraction(phi, threshold=0.21) == 1.0
    assert gap_areas(phi, threshold=0.21).tolist() == [400]


def test_cell_area_distribution_is_in_units_of_target_area():
    R = 8.0
    areas = np.pi * R**2 * np.array([0.5, 0.5, 1.0, 1.5])
    centres, density = cell_area_distribution(areas, R, bins=2, range=(0.0, 2.0))
    assert np.allclose(centres, [0.5, 1.5])
    assert np.allclose(density, [0.5, 0.5])
