"""Every kernel build compiles for a Hopper GPU (sm_90) with no GPU present: Warp's NVRTC compiles the
CUDA source to PTX on the CPU machine, so a kernel that only the CUDA compiler would reject fails CI,
not the first GPU run."""

import pytest
import warp as wp

from warpcell.kernels import checks, patches, rates
from warpcell.kernels.terms import Terms
from warpcell.stepper import CUDA_CELL_BLOCK, _Kernels

P = 45  # the paper preset's patch


def _builds(scalar, records):
    for terms in (Terms(), Terms(diagnostics=True), Terms(active=False, alignment=False, vorticity=False)):
        ks = _Kernels(scalar, terms, False, records, P, CUDA_CELL_BLOCK, clear=not terms.diagnostics)
        yield from ks.all()
    yield from _Kernels(scalar, Terms(), True, records, P, CUDA_CELL_BLOCK).all()  # the 9-point stencil
    yield from patches.build(scalar)
    yield rates.build_stage_update(scalar)
    yield checks.build(scalar)


def _ptx(kernel, tmp_path) -> str:
    paths = wp.compile_aot_module(kernel.module, arch=90, module_dir=str(tmp_path), use_ptx=True)
    return paths[0].read_bytes().decode("latin-1")


@pytest.mark.parametrize("scalar", [wp.float32, wp.float64])
@pytest.mark.parametrize("records", [0, 8], ids=["default", "deterministic"])
def test_every_kernel_compiles_for_sm90(scalar, records, tmp_path):
    for kernel in _builds(scalar, records):
        assert ".entry" in _ptx(kernel, tmp_path / kernel.key), kernel.key


def test_float32_lattice_sums_use_one_vector_reduction_per_node(tmp_path):
    """kernels/scatter.py: on sm_90, float32 tissue sums and velocities are single red.v4 / red.v2
    instructions, in the standalone tissue sums and in the rate kernels that sum the state they write;
    float64 and deterministic mode keep per-component atomics."""
    fast = _Kernels(wp.float32, Terms(), False, 0, P, CUDA_CELL_BLOCK)
    fills = [u for u in rates.Update if u.fills]
    assert "red.global.add.v4.f32" in _ptx(fast.tissue_sums, tmp_path / "a")
    assert "red.global.add.v2.f32" in _ptx(fast.force_and_torque, tmp_path / "b")
    for u in fills:
        assert "red.global.add.v4.f32" in _ptx(fast.rate_update[u], tmp_path / "r" / u.value), u
    assert "red.global.add" not in _ptx(fast.rate_update[rates.Update.RATE], tmp_path / "r" / "rate")
    for other in (_Kernels(wp.float64, Terms(), False, 0, P, CUDA_CELL_BLOCK), _Kernels(wp.float32, Terms(), False, 8, P, CUDA_CELL_BLOCK)):
        where = tmp_path / "c" / str(id(other))
        for kernel in [other.tissue_sums] + [other.rate_update[u] for u in fills]:
            assert "red.global.add.v4" not in _ptx(kernel, where / kernel.key), kernel.key


def test_launch_bounds_reach_the_stepping_kernels(tmp_path):
    """``stepper.CUDA_MIN_BLOCKS``: the stepping kernels carry __launch_bounds__(block, min_blocks) (PTX
    .maxntid / .minnctapersm); 0 leaves them unbounded."""
    bounded = _Kernels(wp.float32, Terms(), False, 0, P, CUDA_CELL_BLOCK, min_blocks=7)
    for kernel in (bounded.tissue_sums, bounded.force_and_torque, *bounded.rate_update.values()):
        ptx = _ptx(kernel, tmp_path / "b" / kernel.key)
        assert f".maxntid {CUDA_CELL_BLOCK}" in ptx and ".minnctapersm 7" in ptx, kernel.key
    free = _Kernels(wp.float32, Terms(), False, 0, P, CUDA_CELL_BLOCK)
    assert ".minnctapersm" not in _ptx(free.force_and_torque, tmp_path / "f")
