"""The Warp engine against the independent NumPy reference: same discrete equations, same numbers."""

import numpy as np
import pytest

import warpcell
from warpcell import stepper
from conftest import ACTIVE
from reference import Reference


def _run_both(phi, theta, params, device, dtype, steps):
    sim = warpcell.Simulation.from_fields(phi, theta, params, device=device, dtype=dtype)
    ref = Reference(phi, theta, sim.state.origin.numpy()[:, :2], sim.state.patch, params, nine_point=params.get("stencil") == "9pt")
    origin0 = ref.origin.copy()
    for _ in range(steps):
        ref.step(params["dt"], params.get("integrator", "heun"), params.get("stages", 5))
    sim.step(steps)
    return sim, ref, origin0


def _rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


@pytest.mark.parametrize("dtype,tol", [("float64", 1e-10), ("float32", 1e-4)])
@pytest.mark.parametrize("integrator", ["heun", "euler", "rkl2"])
def test_matches_reference(active_start, device, dtype, tol, integrator):
    phi, theta = active_start
    params = {**ACTIVE, "integrator": integrator}
    sim, ref, origin0 = _run_both(phi, theta, params, device, dtype, steps=30)
    assert np.any(ref.origin != origin0), "the scene should move some patches across nodes"
    np.testing.assert_array_equal(sim.state.origin.numpy()[:, :2], ref.origin)
    assert _rel(sim.cell_fields(), ref.phi) < tol
    assert _rel(sim.theta, ref.theta) < tol
    _, _, extras = ref.rates(ref.phi, ref.theta)
    cells = sim.cell_series()
    for name, ref_name in [("vx", "vx_c"), ("vy", "vy_c"), ("tau", "tau"), ("omega", "omega"), ("area", "area")]:
        assert _rel(cells[name], extras[ref_name]) < 10 * tol, name
    fields = sim.tissue_fields()
    for name in ("pressure", "Qxx", "Qxy", "vx", "vy", "phi_sum"):
        assert _rel(fields[name], extras[name]) < 10 * tol, name
    zeta = params["zeta"]
    np.testing.assert_allclose(fields["sigma_xx"], -extras["pressure"] - zeta * extras["Qxx"], atol=10 * tol)
    np.testing.assert_allclose(fields["sigma_xy"], -zeta * extras["Qxy"], atol=10 * tol)


def test_nine_point_stencil_matches_reference(active_start, device):
    phi, theta = active_start
    params = {**ACTIVE, "stencil": "9pt"}
    sim, ref, _ = _run_both(phi, theta, params, device, "float64", steps=10)
    assert _rel(sim.cell_fields(), ref.phi) < 1e-10


def test_zero_coefficients_compile_out_and_agree(active_start, device):
    """Each term off in turn: the specialised kernels still match the reference with that coefficient 0."""
    phi, theta = active_start
    for off in ("zeta", "K", "J", "kappa", "mu"):
        params = {**ACTIVE, off: 0.0}
        sim, ref, _ = _run_both(phi, theta, params, device, "float64", steps=5)
        assert _rel(sim.cell_fields(), ref.phi) < 1e-10, off
        assert _rel(sim.theta + 1, ref.theta + 1) < 1e-10, off


@pytest.mark.parametrize("integrator", ["heun", "rkl2"])
def test_block_sizes_agree(active_start, device, monkeypatch, integrator):
    """One thread per cell (the CPU layout) or blocks of lanes striding over the patch (CUDA), some kernels at
    widths of their own or not: the same equations, with Heun's two rate kernels and RKL2's three.
    Only on CUDA: Warp's CPU device runs each thread as its own block, so lanes there cannot share a tile."""
    if not device.startswith("cuda"):
        pytest.skip("blocks of several lanes need a CUDA device")
    phi, theta = active_start
    out = []
    own = {"forces": 224, "predict": 160, "correct": 192}  # kernels with widths of their own (stepper.CUDA_LANES)
    for block, lanes in ((1, {}), (128, {}), (256, {}), (128, own)):
        monkeypatch.setattr(stepper, "CUDA_CELL_BLOCK", block)  # the kernels are compiled for the block width
        monkeypatch.setattr(stepper, "CUDA_LANES", lanes)
        sim = warpcell.Simulation.from_fields(phi, theta, {**ACTIVE, "integrator": integrator}, device=device,
                                              dtype="float64")
        assert sim.stepper.block == block
        assert sim.stepper.lanes(sim.stepper.kernels.force_and_torque) == lanes.get("forces", block)
        sim.step(10)
        out.append((sim.cell_fields(), sim.theta))
    for fields, theta in out[1:]:
        assert _rel(out[0][0], fields) < 1e-12 and _rel(out[0][1], theta) < 1e-12


@pytest.mark.parametrize("integrator", ["heun", "euler", "rkl2"])
def test_cell_order_changes_no_result(active_start, device, monkeypatch, integrator):
    """Blocks serving cell b (unordered kernels), the cells along the space-filling curve (``Stepper.reorder``,
    which ``step`` calls) or in a shuffled order: the same cells, only summed in another order at shared sites,
    with every integrator's rate kernels."""
    phi, theta = active_start
    out = []
    for ordered, shuffle in ((False, False), (True, False), (True, True)):
        monkeypatch.setattr(stepper, "ORDERED_LAUNCH", ordered)
        sim = warpcell.Simulation.from_fields(phi, theta, {**ACTIVE, "integrator": integrator}, device=device,
                                              dtype="float64")
        assert sim.stepper.ordered == ordered
        curve = stepper.cell_order.spatial_order(sim.state.origin.numpy(), sim.state.Lx, sim.state.Ly)
        sim.step(1)
        if ordered:  # from the origins at the step's start
            assert np.array_equal(sim.stepper.order.numpy(), curve)
        if shuffle:
            order = np.random.default_rng(3).permutation(sim.state.n_cells)
            sim.stepper.reorder(sim.state, order)  # kept: the next reorder is due at step 1000
        sim.step(9)
        if shuffle:
            assert np.array_equal(sim.stepper.order.numpy(), order)
        out.append((sim.cell_fields(), sim.theta, sim.cell_series()["vx"]))
    for other in out[1:]:
        for a, b in zip(out[0], other):
            assert _rel(a, b) < 1e-12


def test_ordered_launch_above_one_wave():
    """``stepper.ordered_launch``: cells in space order only where they outnumber one wave of blocks."""
    assert not stepper.ordered_launch(896, 132)  # the paper scene on an H100: its lattice fits the L2
    assert stepper.ordered_launch(8 * 132 + 1, 132) and stepper.ordered_launch(14336, 132)
