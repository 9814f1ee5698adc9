"""Deterministic mode (numerics.deterministic: fixed-point lattice sums, ``kernels/accumulators.py``): reruns are
bit-identical, whichever block serves which cell, and the mode computes the same discrete equations as the
default one, as accurately. On the CPU both modes rerun identically; on CUDA only the deterministic one does
(float atomics on the lattice are applied in any order)."""

import numpy as np
import pytest
import warp as wp

import warpcell
from conftest import ACTIVE
from warpcell import stepper
from warpcell.kernels import accumulators


def _run(phi, theta, device, deterministic, dtype="float32", steps=20, order=None):
    sim = warpcell.Simulation.from_fields(phi, theta, {**ACTIVE, "deterministic": deterministic}, device=device, dtype=dtype)
    if order is not None:
        sim.stepper.reorder(sim.state, order)
    sim.step(steps)
    return sim.cell_fields(), sim.theta, sim.tissue_fields()["pressure"]


def _max_error(a, b):
    return max(np.max(np.abs(x - y)) / max(1.0, np.max(np.abs(y))) for x, y in zip(a, b))


def test_deterministic_reruns_are_bit_identical(active_start, device):
    phi, theta = active_start
    a, b = _run(phi, theta, device, True), _run(phi, theta, device, True)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("deterministic", [True, False], ids=["deterministic", "default"])
def test_only_fixed_point_sums_ignore_the_order_blocks_serve_cells(active_start, device, deterministic, monkeypatch):
    """Blocks serving the cells in reverse order (as the GPU may run them, and as ``Stepper.reorder`` arranges) add
    each site's nodes in another order: the fixed-point sums come out the same, the float ones (the control) not."""
    monkeypatch.setattr(stepper, "ORDERED_LAUNCH", True)
    phi, theta = active_start
    n = len(theta)
    forward = _run(phi, theta, device, deterministic, order=np.arange(n))
    backward = _run(phi, theta, device, deterministic, order=np.arange(n)[::-1])
    assert all(np.array_equal(x, y) for x, y in zip(forward, backward)) == deterministic


def test_deterministic_mode_matches_default(active_start, device):
    phi, theta = active_start
    det, default = _run(phi, theta, device, True, "float64"), _run(phi, theta, device, False, "float64")
    assert _max_error(det, default) <= 1e-10


def test_fixed_point_sums_cost_float32_no_accuracy(active_start, device):
    """Against float64, a float32 run with fixed-point sums errs no more than one with float sums: the grid
    (2^-32) is finer than float32's rounding of the sums."""
    phi, theta = active_start
    exact = _run(phi, theta, device, False, "float64")
    det, default = _run(phi, theta, device, True), _run(phi, theta, device, False)
    assert _max_error(det, exact) <= 1.5 * _max_error(default, exact)
    assert _max_error(det, exact) > 0  # float32 after all


@pytest.mark.parametrize("scalar", [wp.float32, wp.float64])
def test_fixed_point_reduction_is_exact_and_order_free(scalar, device):
    """Contributions rounded to the grid add up exactly, in any order; a read gives their sum to the grid's
    resolution, on the device and through ``accumulators.decode``."""
    acc = accumulators.build(scalar, True)
    vec4 = wp.types.vector(length=4, dtype=scalar)

    @wp.kernel(module="unique")
    def scatter(values: wp.array(dtype=vec4), order: wp.array(dtype=wp.int32), sums: wp.array(dtype=acc.sums)):
        k = order[wp.tid()]
        acc.add4(sums, k % 3, values[k])

    @wp.kernel(module="unique")
    def load(sums: wp.array(dtype=acc.sums), read: wp.array(dtype=vec4)):
        read[wp.tid()] = acc.load4(sums, wp.tid())

    rng = np.random.default_rng(5)
    values = rng.normal(size=(300, 4)) * np.array([1.0, 1e-3, 50.0, 1e-6])
    target = np.stack([values[k::3].sum(axis=0) for k in range(3)])
    results = []
    for order in (np.arange(300), rng.permutation(300)):
        sums = wp.zeros(3, dtype=acc.sums, device=device)
        read = wp.zeros(3, dtype=vec4, device=device)
        wp.launch(scatter, 300, [wp.array(values, dtype=vec4, device=device),
                                 wp.array(order, dtype=wp.int32, device=device), sums], device=device)
        wp.launch(load, 3, [sums, read], device=device)
        results.append((sums.numpy(), read.numpy()))
    assert np.array_equal(results[0][0], results[1][0])
    resolution = 2.0 ** -accumulators.FRACTION_BITS[scalar]
    assert results[0][0].dtype == np.int64
    # each of the 100 contributions to a site is off by at most half the grid, and its input by a rounding
    eps = np.finfo(wp.dtype_to_numpy(scalar)).eps
    bound = 100 * (resolution / 2 + eps * np.abs(values).max(axis=0)) + eps * np.abs(target)
    assert np.all(np.abs(results[0][1] - target) <= bound)
    assert np.array_equal(accumulators.decode(results[0][0], scalar), results[0][1])
