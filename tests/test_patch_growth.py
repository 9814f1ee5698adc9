"""Patches that grow (``patch_max``): a cell nearing its patch edge widens every patch before the edge check
fires, the run stays within that check's truncation bound of a run on wide patches from the start, and a batch
keeps each replica's coefficients."""

import numpy as np
import pytest

import warpcell
from conftest import ACTIVE
from test_physics import PASSIVE, disc
from warpcell.errors import ParameterError, StabilityError
from warpcell.simulation import GROW_AT

# A disc of radius 4 grows towards R = 8 (lambda = 4): its tail reaches the edge of a 21 x 21 patch within 50 steps.
SMALL_DISC = disc(64, (32, 32), 4)[None]


def test_patches_grow_before_the_edge_check_fires_and_stay_within_its_bound(device):
    fixed = warpcell.Simulation.from_fields(SMALL_DISC, [0.0], {**PASSIVE, "patch": 21}, device=device)
    with pytest.raises(StabilityError, match="patch edge.*patch_max"):
        fixed.step(500)
    sim = warpcell.Simulation.from_fields(SMALL_DISC, [0.0], {**PASSIVE, "patch": 21, "patch_max": 41},
                                          device=device)
    sides = []
    for _ in range(50):
        sim.step(10)
        sides.append(sim.patch)
    assert sides[0] == 21 and sides[-1] > 21
    # ceil(lambda) = 4 nodes a side a growth, but never past patch_max
    assert all(d == 8 or side == 41 for d, side in zip(np.diff(sides), sides[1:]) if d)
    assert sim.stepper.health(sim.state)[0, 3] < GROW_AT * sim.numerics.edge_max
    wide = warpcell.Simulation.from_fields(SMALL_DISC, [0.0], {**PASSIVE, "patch": 41}, device=device)
    wide.step(500)
    # the edge is cut at about GROW_AT edge_max before each growth: the grown run stays that close to the wide one
    assert np.max(np.abs(sim.cell_fields() - wide.cell_fields())) < GROW_AT * sim.numerics.edge_max
    np.testing.assert_allclose(sim.cell_series()["area"], wide.cell_series()["area"], rtol=1e-3)


def test_a_check_read_one_interval_late_grows_the_patches_once(device):
    """On a GPU each check is read while the next interval runs (``checks_in_flight``): the patches grow one
    interval later, and the check in flight, of the old patches, does not grow them again."""
    sides = {}
    for late in (0, 1):
        sim = warpcell.Simulation.from_fields(SMALL_DISC, [0.0], {**PASSIVE, "patch": 21, "patch_max": 41},
                                              device=device)
        sim.checks_in_flight = late
        sides[late] = []
        for _ in range(12):
            sim.step(20)  # two checks a call: one is read while the other's interval runs
            sides[late].append(sim.patch)
    first = [s.index(29) for s in sides.values()]
    assert set(np.diff(sides[1])) <= {0, 8} and first[1] >= first[0]
    assert sides[1][-1] == sides[0][-1] == 37


def test_the_relaxation_grows_them_too(device):
    sim = warpcell.Simulation.from_fields(SMALL_DISC, [0.0], {**PASSIVE, "patch": 21, "patch_max": 41},
                                          device=device)
    sim.relax(100.0)
    assert sim.patch > 21 and sim.step_count == 0
    sim.step(10)  # on the grown patches, with the active stepper built for them
    assert sim.step_count == 10


def test_patches_at_patch_max_stop_at_the_edge_as_before(device):
    sim = warpcell.Simulation.from_fields(SMALL_DISC, [0.0], {**PASSIVE, "patch": 21, "patch_max": 29},
                                          device=device)
    with pytest.raises(StabilityError, match="patch edge.*grow up to patch_max = 29.*raise 'patch_max'"):
        sim.step(1000)
    assert sim.patch == 29


@pytest.mark.parametrize("patch_max,match", [(40, "patch_max = 40.*odd"), (3, "patch_max = 3"),
                                             (19, "patch_max = 19.*between the patch \\(21\\)"),
                                             (65, "patch_max = 65.*shorter side \\(64\\)")])
def test_impossible_patch_max_is_refused(patch_max, match):
    with pytest.raises(ParameterError, match=match):
        warpcell.Simulation.from_fields(SMALL_DISC, [0.0], {**PASSIVE, "patch": 21, "patch_max": patch_max})


def test_a_batch_grows_every_patch_and_keeps_each_replicas_coefficients(device):
    replicas = [(1, 5, 0.03, 0.02, 0.05, 0.05), (2, 6, -0.02, 0.01, 0.03, 0.08)]
    batch = warpcell.Simulation.batch([
        warpcell.Simulation.seeded(n, 40, 36, {**ACTIVE, "zeta": z, "K": K, "J": J, "gamma": g, "patch": 19,
                                               "patch_max": 23}, seed=seed, random_angles=True, device=device)
        for seed, n, z, K, J, g in replicas])
    coefficients, zeta = batch.stepper.coefficients.numpy(), batch.stepper.replica_zeta.numpy()
    batch.relax(2.0)
    batch.step(150)
    assert batch.patch == 23
    np.testing.assert_array_equal(batch.stepper.coefficients.numpy(), coefficients)
    np.testing.assert_array_equal(batch.stepper.replica_zeta.numpy(), zeta)
    for (_, n, *_), replica in zip(replicas, batch.unbatch()):
        assert replica.patch == 23 and replica.n_cells == n
