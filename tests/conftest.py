"""Shared fixtures: the Warp device under test (``WARPCELL_TEST_DEVICE``, default ``cpu``) and small scenes."""

import os

import numpy as np
import pytest
import warp as wp

wp.config.log_level = 30  # warnings only: no init banner or module-load lines


@pytest.fixture(scope="session")
def device():
    return os.environ.get("WARPCELL_TEST_DEVICE", "cpu")


# A small scene with overlapping, moving, active, rotating cells: every term of the model is on.
ACTIVE = {"R": 5.0, "lambda": 2.0, "gamma": 0.05, "mu": 3.0, "kappa": 0.3, "xi": 1.0,
          "zeta": 0.08, "K": 0.02, "J": 0.05, "dt": 0.1, "integrator": "heun"}


@pytest.fixture(scope="session")
def active_start():
    """Relaxed full-lattice fields of 6 cells on 40 x 36 (float64), with random angles: (phi, theta)."""
    import warpcell

    sim = warpcell.Simulation.seeded(6, 40, 36, ACTIVE, seed=3, random_angles=True, device="cpu", dtype="float64")
    sim.relax(5.0)
    return sim.cell_fields(), sim.theta
