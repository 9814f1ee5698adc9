"""scripts/gather_probe.py: tissue sums gathered per site from tile cell lists equal the engine's per-node scatter,
and forces, torques and Heun's predictor (phi*, omega, the new areas) computed site by site equal the engine's, for
patches across the lattice's periodic edge, a lattice that is no whole number of tiles wide, and replicas stacked
along y; a list too short and tiles that would straddle two replicas are refused."""

import sys
from pathlib import Path

import numpy as np
import pytest

import warpcell

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import gather_probe  # noqa: E402

PARAMS = {"R": 5.0, "lambda": 2.0, "gamma": 0.05, "mu": 3.0, "kappa": 0.3, "xi": 1.0, "zeta": 0.08, "K": 0.02,
          "J": 0.05, "dt": 0.1, "integrator": "heun", "precision": "float32"}


def _seeded(seed, device, n=12, L=(60, 38)):
    """A tissue on a lattice that CUDA's tiles (32 x 2) fit: Lx >= P + 32 (P = 23), Ly even, Lx not a multiple
    of 32."""
    sim = warpcell.Simulation.seeded(n, *L, PARAMS, seed=seed, random_angles=True, device=device)
    sim.relax(2.0)
    return sim


def _check(sim):
    """Sums with CUDA's tiles (a gather needs no block: the CPU runs them) and the device's; forces and torques with
    the device's (on the CPU a tile is one site: a CPU launch has no block to reduce over)."""
    for tile in (gather_probe.TILES["cuda"], None):
        scattered, gathered, g = gather_probe.scatter_and_gather(sim, tile=tile)
        assert g.overflow() == 0
        assert np.abs(scattered).max() > 0.5  # a real tissue, not zeros
        np.testing.assert_allclose(gathered, scattered, rtol=0, atol=2e-6 * np.abs(scattered).max())
    _, force, torque = gather_probe.engine_forces(sim)
    site_force, site_torque = gather_probe.site_forces(sim, g)
    assert np.abs(force).max() > 1e-3 and np.abs(torque).max() > 1e-4  # cells pushed and turned
    np.testing.assert_allclose(site_force, force, rtol=0, atol=1e-5 * np.abs(force).max())
    np.testing.assert_allclose(site_torque, torque, rtol=0, atol=1e-5 * np.abs(torque).max())
    _, phi_star, omega, area, area_in, force_in = gather_probe.engine_predictor(sim)
    _, site_phi, site_omega, site_area = gather_probe.site_predictor(sim, g, area_in, force_in)
    assert np.abs(phi_star - sim.state.phi.numpy()).max() > 1e-4 and np.abs(omega).max() > 1e-4  # it moved, spun
    for site, engine in ((site_phi, phi_star), (site_omega, omega), (site_area, area)):
        np.testing.assert_allclose(site, engine, rtol=0, atol=1e-5 * np.abs(engine).max())
    return g


def test_gather_equals_scatter_across_the_periodic_edge(device):
    sim = _seeded(5, device)
    state = sim.state
    origin = state.origin.numpy()
    assert ((origin[:, 0] + state.patch > state.Lx) | (origin[:, 1] + state.patch > state.Ly)).any(), "no patch wraps"
    g = _check(sim)
    assert g.count.numpy().sum() >= state.n_cells  # every cell is listed at least once


def test_gather_equals_scatter_for_stacked_replicas(device):
    batch = warpcell.Simulation.batch([_seeded(5, device), _seeded(6, device)])
    assert batch.stepper.rows == 2 * batch.state.Ly
    _check(batch)
    with pytest.raises(ValueError, match="Ly a multiple of 4"):  # 38 rows: a tile of 4 would span both replicas
        gather_probe.scatter_and_gather(batch, tile=(32, 4))


def test_a_list_too_short_is_reported(device):
    """With lists one cell shorter than the fullest tile needs, the probe says so instead of summing a partial list."""
    sim = _seeded(5, device)
    most = int(gather_probe.scatter_and_gather(sim)[2].count.numpy().max())
    assert gather_probe.scatter_and_gather(sim, capacity=most - 1)[2].overflow() == 1
    assert gather_probe.main(["--device", device, "--cells", "56", "--repeats", "1", "--capacity", "8",
                              "--tiles", "32x2"]) == 1
