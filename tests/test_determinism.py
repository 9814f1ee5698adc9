"""Reruns are bit-identical in deterministic mode (numerics.deterministic), and that mode computes the
same discrete equations as the default one. On the CPU both modes are deterministic; on CUDA only the
deterministic one is (float atomics on the lattice are applied in any order)."""

import numpy as np

import warpcell
from conftest import ACTIVE


def _run(phi, theta, device, deterministic, dtype="float32", steps=20):
    sim = warpcell.Simulation.from_fields(phi, theta, {**ACTIVE, "deterministic": deterministic}, device=device, dtype=dtype)
    sim.step(steps)
    return sim.cell_fields(), sim.theta, sim.tissue_fields()["pressure"]


def test_deterministic_reruns_are_bit_identical(active_start, device):
    phi, theta = active_start
    a, b = _run(phi, theta, device, True), _run(phi, theta, device, True)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


def test_deterministic_mode_matches_default(active_start, device):
    phi, theta = active_start
    det, default = _run(phi, theta, device, True, "float64"), _run(phi, theta, device, False, "float64")
    for x, y in zip(det, default):
        assert np.max(np.abs(x - y)) <= 1e-10 * max(1.0, np.max(np.abs(y)))
