"""scripts/sparse_truncation.py: the truncation a per-site sparse layout would make, and its error against the
untruncated engine, which must vanish at eps = 0 and grow with eps."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import site_occupancy  # noqa: E402
import sparse_truncation  # noqa: E402
import speed_accuracy  # noqa: E402


def test_truncate_keeps_values_above_eps_and_their_halo():
    phi = np.zeros((1, 5, 5))
    phi[0, 2, 2], phi[0, 0, 4], phi[0, 4, 0] = 0.5, -0.02, 1e-4
    bare = sparse_truncation.truncate(phi, 1e-2, halo=False)
    assert np.array_equal(bare, np.where(np.abs(phi) > 1e-2, phi, 0))  # |phi|: a negative tail is held too
    phi[0, 1, 2] = phi[0, 3, 1] = 1e-3  # beside the centre, and diagonal to it
    halo = sparse_truncation.truncate(phi, 1e-2, halo=True)
    assert halo[0, 1, 2] == 1e-3 and halo[0, 3, 1] == 0 and halo[0, 4, 0] == 0
    assert halo[0, 2, 2] == 0.5 and halo[0, 0, 4] == -0.02


def test_halo_occupancy_counts_a_neighbours_cell():
    phi = np.zeros((2, 3, 3))
    phi[0, 1, 1], phi[1, 0, 0] = 1.0, 1.0
    assert site_occupancy.occupancy(phi, 0.5).sum() == 2
    halo = site_occupancy.occupancy(phi, 0.5, halo=True)
    assert halo[0, 1] == 2 and halo[1, 1] == 1 and halo[2, 2] == 0  # (0, 1) neighbours both cells
    assert halo[0, 2] == 1  # (0, 0)'s periodic neighbour
    assert halo.sum() == 10


def test_error_vanishes_at_zero_and_grows_with_eps():
    sc = speed_accuracy.scene("small")
    start = speed_accuracy.start_state(sc, "cpu")
    full = sparse_truncation.run(sc, start, 2.0, 0.2, None, False, "cpu")
    err = {eps: speed_accuracy.errors(*sparse_truncation.run(sc, start, 2.0, 0.2, eps, True, "cpu")[:2],
                                      full[:2], sc["L"])[0] for eps in (0.0, 1e-4, 1e-2)}
    assert err[0.0] == 0.0  # truncating nothing changes nothing: the lattice sums summed afresh are the same
    assert 0 < err[1e-4] < err[1e-2]
