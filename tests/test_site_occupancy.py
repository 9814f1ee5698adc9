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


def test_paper_density_scene(capsys):
    site_occupancy.main(["--cells", "23", "--t-relax", "20", "--t-run", "0"])
    lines = capsys.readouterr().out.splitlines()
    cover = float(lines[0].split(": ")[1].split()[0])
    rows = {float(r.split()[0]): r.split() for r in lines[2:]}
    means = [float(rows[eps][1]) for eps in site_occupancy.EPS]
    assert means == sorted(means) and means[-1] < cover  # lower thresholds hold more, never every covering patch
