"""scripts/site_occupancy.py: a seeded, relaxed scene at the paper's density holds, per site, fewer cells above a
threshold than patches cover the site, and more the lower the threshold."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import site_occupancy  # noqa: E402


def test_counts_cells_above_eps():
    phi = np.zeros((3, 2, 2))
    phi[0] = [[1.0, 0.5], [1e-3, 0.0]]
    phi[1] = [[0.2, 1e-2], [0.9, 0.0]]
    phi[2, 1, 1] = 1e-5
    assert site_occupancy.occupancy(phi, 0.1).tolist() == [[2, 1], [1, 0]]
    assert site_occupancy.occupancy(phi, 1e-6).tolist() == [[2, 2], [2, 1]]


def test_paper_density_scene():
    _, cover, held = site_occupancy.measure(23, t_relax=20.0, t_run=0.0, seed=1, device="cpu")
    means = [held[eps, False].mean() for eps in site_occupancy.EPS]
    assert means == sorted(means) and means[-1] < cover  # lower thresholds hold more, never every covering patch
    assert all((held[eps, True] >= held[eps, False]).all() for eps in site_occupancy.EPS)  # the halo only adds
