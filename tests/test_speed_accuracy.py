"""scripts/speed_accuracy.py compares runs as patches (no full-lattice fields at 896 cells): its windowed difference
must equal the comparison of the full-lattice fields, and resizing a patch must not move or change the cell."""

import sys
from pathlib import Path

import numpy as np

import warpcell
from warpcell.parameters import from_mapping

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import speed_accuracy as sa  # noqa: E402

L = 48
PARAMS = {**sa.SMALL, "dt": 0.1, "patch": 25, "R": 6.0}


def relaxed(steps, dt):
    sim = warpcell.Simulation.seeded(6, L, L, {**PARAMS, "dt": dt}, seed=3, random_angles=True, device="cpu",
                                     dtype="float64")
    sim.step(steps)
    return sim


def patches(sim):
    c = sim.checkpoint_arrays()
    return c["phi"].astype(np.float64), c["origin"]


def test_windowed_difference_equals_full_lattice_difference():
    a, b = relaxed(150, 0.1), relaxed(1, 0.1)  # the same cells, some recentred since: their origins differ
    pa, pb = patches(a), patches(b)
    assert np.any(pa[1] != pb[1])
    worst, d2, r2 = sa.difference(pa, pb, L)
    fa, fb = a.cell_fields(), b.cell_fields()
    assert worst == np.max(np.abs(fa - fb))
    assert np.isclose(d2, np.linalg.norm(fa - fb), rtol=1e-12)
    assert np.isclose(r2, np.linalg.norm(fb), rtol=1e-12)


def test_resized_patches_hold_the_same_cells():
    sim = relaxed(20, 0.1)
    phi, origin = patches(sim)
    model, numerics = from_mapping({**PARAMS, "precision": "float64"})
    for P in (21, 31):
        grown, moved = sa.resized(phi, origin, P, L)
        assert grown.shape == (6, P, P) and np.all((moved[:, :2] >= 0) & (moved[:, :2] < L))
        back = warpcell.Simulation.from_patches(grown, moved, sim.theta, model, numerics, L, L, device="cpu")
        if P > phi.shape[1]:  # padding loses nothing
            np.testing.assert_array_equal(back.cell_fields(), sim.cell_fields())
        else:  # cropping loses only the tails beyond the smaller patch
            assert np.max(np.abs(back.cell_fields() - sim.cell_fields())) < 0.05


def test_a_timed_run_restarted_in_place_equals_a_fresh_run():
    """``run`` times a simulation put back at the start after a throw-away run (on a GPU it records the CUDA graphs
    that way): its result must be the fresh run's, bit for bit."""
    start_sim = relaxed(20, 0.1)
    c = start_sim.checkpoint_arrays()
    start = (c["phi"].astype(np.float64), c["origin"], c["theta"].astype(np.float64))
    sc = {"params": {k: PARAMS[k] for k in sa.MODEL_KEYS}, "L": L}
    for integrator in ("heun", "rkl2-5"):
        (phi, origin), theta, _ = sa.run(sc, start, 2.0, 0.1, integrator, patch=25, repeats=2)
        model, numerics = from_mapping({**sc["params"], "dt": 0.1, "patch": 25, "precision": "float64",
                                        "integrator": integrator.split("-")[0], "stages": 5})
        fresh = warpcell.Simulation.from_patches(*start, model, numerics, L, L, device="cpu")
        fresh.step(20)
        f = fresh.checkpoint_arrays()
        np.testing.assert_array_equal(phi, f["phi"])
        np.testing.assert_array_equal(origin, f["origin"])
        np.testing.assert_array_equal(theta, f["theta"])
