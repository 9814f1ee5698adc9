"""Batched replicas: stepped together in the same launches, each equals the same replica run alone."""

import numpy as np
import pytest

import warpcell
from conftest import ACTIVE
from warpcell import stepper
from warpcell.errors import ParameterError

PARAMS = {**ACTIVE, "R": 5.0, "zeta": 0.03}


def _seeded(seed, device, n=5):
    return warpcell.Simulation.seeded(n, 40, 36, PARAMS, seed=seed, random_angles=True, device=device, dtype="float64")


def _seeded_with(seed, device, n, zeta, K, J, gamma):
    params = {**PARAMS, "zeta": zeta, "K": K, "J": J, "gamma": gamma}
    return warpcell.Simulation.seeded(n, 40, 36, params, seed=seed, random_angles=True, device=device, dtype="float64")


# Replicas with their own seeds, cell counts and zeta, K, J, gamma (same zero pattern).
REPLICAS = [(1, 5, 0.03, 0.02, 0.05, 0.05), (2, 6, -0.02, 0.01, 0.03, 0.08), (3, 4, 0.05, 0.03, 0.01, 0.03)]


def test_replica_in_batch_equals_replica_alone(device):
    sizes = [r[1] for r in REPLICAS]
    batch = warpcell.Simulation.batch([_seeded_with(r[0], device, r[1], *r[2:]) for r in REPLICAS])
    batch.relax(2.0)
    batch.step(30)
    fields = batch.tissue_fields()["phi_sum"].reshape(3, 36, 40)
    cells = batch.cell_series()
    start = 0
    stress = batch.tissue_fields()["sigma_xy"].reshape(3, 36, 40)
    for b, (seed, n, zeta, K, J, gamma) in enumerate(REPLICAS):
        alone = _seeded_with(seed, device, n, zeta, K, J, gamma)
        alone.relax(2.0)
        alone.step(30)
        part = slice(start, start + n)
        if device == "cpu":  # same sums in the same order: bit for bit
            np.testing.assert_array_equal(batch.cell_fields()[part], alone.cell_fields())
            np.testing.assert_array_equal(batch.theta[part], alone.theta)
            np.testing.assert_array_equal(fields[b], alone.tissue_fields()["phi_sum"])
            np.testing.assert_array_equal(cells["vx"][part], alone.cell_series()["vx"])
            np.testing.assert_array_equal(stress[b], alone.tissue_fields()["sigma_xy"])  # per-replica zeta
        else:
            np.testing.assert_allclose(batch.cell_fields()[part], alone.cell_fields(), atol=1e-10)
            np.testing.assert_allclose(batch.theta[part], alone.theta, atol=1e-10)
        start += n
    for b, replica in enumerate(batch.unbatch()):
        assert replica.n_cells == sizes[b] and replica.step_count == batch.step_count


def test_batch_in_space_order_equals_batch_as_seeded(device, monkeypatch):
    """A batch's blocks along the space-filling curve of the stacked replicas (what 100 paper scenes get on a
    GPU: their 89 600 cells outnumber one wave) change no replica's result beyond summation order."""
    out = []
    for ordered in (False, True):
        monkeypatch.setattr(stepper, "ORDERED_LAUNCH", ordered)
        batch = warpcell.Simulation.batch([_seeded_with(r[0], device, r[1], *r[2:]) for r in REPLICAS])
        assert batch.stepper.ordered == ordered
        batch.relax(2.0)
        batch.step(30)
        if ordered:
            order = batch.stepper.order.numpy()
            assert sorted(order) == list(range(batch.n_cells)) and not np.array_equal(order, np.arange(batch.n_cells))
        out.append((batch.cell_fields(), batch.theta, batch.tissue_fields()["sigma_xy"]))
    for a, b in zip(*out):
        assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()


@pytest.mark.parametrize("other", [{"kappa": 0.1}, {"zeta": 0.0}, {"mu": 2.0}, {"gamma": 0.0}])
def test_batch_rejects_mismatched_replicas(device, other):
    """kappa or mu differs, or zeta or gamma is zero in one replica only (other kernels): refused."""
    a = _seeded(1, device)
    b = warpcell.Simulation.seeded(5, 40, 36, {**PARAMS, **other}, seed=2, device=device, dtype="float64")
    with pytest.raises(ParameterError, match="share"):
        warpcell.Simulation.batch([a, b])


def test_batched_runs_write_the_same_stores_as_runs_alone(tmp_path):
    """start_batch + run_to_end: each replica's store equals the same scene run alone (CPU: bit for bit),
    and a replica's store resumes alone."""
    from test_driver import assert_same_run, small_scene
    from warpcell import driver
    from warpcell.ensemble import start_batch

    scenes = [small_scene(seed=s) for s in (1, 2, 3)]
    stores = [str(tmp_path / f"b{s}.zarr") for s in (1, 2, 3)]
    batch = start_batch(scenes, stores)
    from test_trajectory import array_lengths

    assert set().union(*map(array_lengths, stores)) == {11}  # room for t = 0, 2, ..., 20
    assert driver.run_to_end(batch, scenes[0])
    for scene, store in zip(scenes, stores):
        alone = str(tmp_path / f"alone{scene['run']['seed']}.zarr")
        sim = driver.start(scene, alone)
        assert driver.run_to_end(sim, scene)
        assert_same_run(alone, store)
    sim, _ = driver.resume(stores[0])  # a finished replica store is an ordinary run store
    assert sim.step_count == 200


def test_blow_up_in_a_batch_names_its_replica_and_quotes_its_gamma(device):
    """Replica 1's gamma makes dt = 0.1 unstable (limit 1/(8 gamma lambda + 4 gamma/lambda) ~ 0.04), replica 0's not."""
    from warpcell.errors import StabilityError

    batch = warpcell.Simulation.batch([_seeded_with(1, device, 5, 0.03, 0.02, 0.05, 0.05),
                                       _seeded_with(2, device, 5, 0.03, 0.02, 0.05, 1.5)])
    with pytest.raises(StabilityError) as err:
        batch.step(100)
    msg = str(err.value)
    assert "replica 1, cell" in msg and "gamma = 1.5" in msg and err.value.cell >= 5
