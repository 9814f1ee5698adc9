"""Every kernel build compiles for a Hopper GPU (sm_90) with no GPU present: Warp's NVRTC compiles the
CUDA source to PTX on the CPU machine, so a kernel that only the CUDA compiler would reject fails CI,
not the first GPU run."""

import importlib.util
import shutil
from pathlib import Path

import pytest
import warp as wp

from warpcell.kernels import checks, patches, rates
from warpcell.kernels.terms import Terms
from warpcell.scene import load_preset
from warpcell.stepper import _Kernels

P = load_preset("paper")["cells"]["patch"]  # the paper preset's patch
BLOCK = 256  # lanes per cell: a width other than the default (warpcell.stepper.CUDA_CELL_BLOCK, 128)


def _builds(scalar, deterministic):
    for terms in (Terms(), Terms(diagnostics=True), Terms(active=False, alignment=False, vorticity=False)):
        ks = _Kernels(scalar, terms, False, deterministic, P, BLOCK, clear=not terms.diagnostics)
        yield from ks.all()
    yield from _Kernels(scalar, Terms(), True, deterministic, P, BLOCK).all()  # the 9-point stencil
    yield patches.build(scalar)
    yield checks.build(scalar)


def _ptx(kernel, tmp_path) -> str:
    paths = wp.compile_aot_module(kernel.module, arch=90, module_dir=str(tmp_path), use_ptx=True)
    return paths[0].read_bytes().decode("latin-1")


@pytest.mark.parametrize("scalar", [wp.float32, wp.float64])
@pytest.mark.parametrize("deterministic", [False, True], ids=["default", "deterministic"])
def test_every_kernel_compiles_for_sm90(scalar, deterministic, tmp_path):
    for kernel in _builds(scalar, deterministic):
        assert ".entry" in _ptx(kernel, tmp_path / kernel.key), kernel.key


def test_float32_lattice_sums_use_one_vector_reduction_per_node(tmp_path):
    """kernels/accumulators.py: on sm_90, float32 tissue sums and velocities are single red.v4 / red.v2
    instructions, in the standalone tissue sums and in the rate kernels that sum the state they write;
    float64 adds per component, and deterministic mode in 64-bit integers."""
    fast = _Kernels(wp.float32, Terms(), False, False, P, BLOCK)
    fills = [u for u in rates.Update if u.fills]
    assert "red.global.add.v4.f32" in _ptx(fast.tissue_sums, tmp_path / "a")
    assert "red.global.add.v2.f32" in _ptx(fast.force_and_torque, tmp_path / "b")
    for u in fills:
        assert "red.global.add.v4.f32" in _ptx(fast.rate_update[u], tmp_path / "r" / u.value), u
    for other in (_Kernels(wp.float64, Terms(), False, False, P, BLOCK), _Kernels(wp.float32, Terms(), False, True, P, BLOCK)):
        where = tmp_path / "c" / str(id(other))
        for kernel in [other.tissue_sums] + [other.rate_update[u] for u in fills]:
            assert "red.global.add.v4" not in _ptx(kernel, where / kernel.key), kernel.key


def test_launch_bounds_reach_the_stepping_kernels(tmp_path):
    """``stepper.CUDA_MIN_BLOCKS``: the stepping kernels carry __launch_bounds__(block, min_blocks) (PTX
    .maxntid / .minnctapersm); 0 leaves them unbounded."""
    bounded = _Kernels(wp.float32, Terms(), False, False, P, BLOCK, min_blocks=7)
    for kernel in (bounded.tissue_sums, bounded.force_and_torque, *bounded.rate_update.values()):
        ptx = _ptx(kernel, tmp_path / "b" / kernel.key)
        assert f".maxntid {BLOCK}" in ptx and ".minnctapersm 7" in ptx, kernel.key
    free = _Kernels(wp.float32, Terms(), False, False, P, BLOCK)
    assert ".minnctapersm" not in _ptx(free.force_and_torque, tmp_path / "f")


@pytest.mark.parametrize("integrator", ["heun", "euler", "rkl2"])
def test_the_kernels_compiled_up_front_are_the_ones_a_run_launches(integrator, monkeypatch):
    """``Stepper.kernels_launched`` lists what ``compile_kernels`` compiles before a CUDA graph is captured
    (where nothing may compile) and before the run: every kernel the relaxation, the steps and an output
    evaluation launch (recorded here on the CPU device), and with Heun no Euler or RKL2 rate kernel."""
    import warpcell

    params = {"R": 5.0, "lambda": 2.0, "gamma": 0.05, "mu": 3.0, "kappa": 0.3, "xi": 1.0, "zeta": 0.08,
              "K": 0.02, "J": 0.05, "dt": 0.05, "integrator": integrator}
    from warpcell import simulation

    sim = warpcell.Simulation.seeded(3, 32, 32, params, seed=1, device="cpu")
    launched, launch, compiled = [], wp.launch, []
    monkeypatch.setattr(wp, "launch", lambda kernel, *a, **kw: launched.append(kernel) or launch(kernel, *a, **kw))
    monkeypatch.setattr(simulation, "compile_kernels", lambda device, kernels: compiled.extend(kernels))
    sim.relax(0.15)  # compiles the relaxation's kernels and the run's, output included
    assert launched and set(launched) <= set(compiled)
    assert set(sim.stepper.kernels_launched()) <= set(compiled)
    launched.clear()
    sim.step(3)
    stepping = set(launched)
    sim.tissue_fields()
    assert stepping <= set(sim.stepper.kernels_launched(output=False))
    assert set(launched) <= set(sim.stepper.kernels_launched())
    if integrator == "heun":
        assert set(sim.stepper.kernels.rate_update) == {rates.Update.PREDICT, rates.Update.CORRECT}


def _inner_loops(ptx: str):
    """The bodies of the PTX's innermost loops (Warp wraps a kernel in a grid-stride loop): the lines from a
    label to a later branch back to it, holding no other loop."""
    lines = ptx.splitlines()
    labels = {line.strip()[:-1]: n for n, line in enumerate(lines) if line.startswith("$L") and line.strip().endswith(":")}
    loops = []
    for n, line in enumerate(lines):
        target = line.split("bra")[-1].strip(" \t;.uni") if "bra" in line else None
        if target in labels and labels[target] < n:
            loops.append((labels[target], n))
    return ["\n".join(lines[a:b + 1]) for a, b in loops if not any(a < c and d < b for c, d in loops)]


def test_patch_loops_address_nodes_without_strided_index_arithmetic(tmp_path):
    """kernels/access.py: inside the node loops of the stepping kernels no access multiplies an index by a
    run-time 64-bit stride (Warp's own indexing does, for every access)."""
    fast = _Kernels(wp.float32, Terms(), False, False, P, BLOCK)
    for kernel in (fast.tissue_sums, fast.force_and_torque, *fast.rate_update.values()):
        loops = _inner_loops(_ptx(kernel, tmp_path / kernel.key))
        assert loops, kernel.key
        for body in loops:
            assert "mul.lo.s64" not in body, kernel.key


def _kernel_registers():
    spec = importlib.util.spec_from_file_location("kernel_registers", Path(__file__).parents[1] / "scripts" / "kernel_registers.py")
    kernel_registers = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(kernel_registers)
    return kernel_registers


@pytest.mark.skipif(shutil.which("ptxas") is None, reason="needs the CUDA toolkit's ptxas (scripts/kernel_registers.py)")
@pytest.mark.parametrize("deterministic", [False, True], ids=["default", "deterministic"])
def test_stepping_kernels_fit_eight_blocks_of_128_lanes_per_sm(tmp_path, deterministic):
    """``stepper.CUDA_CELL_BLOCK`` gives 128 lanes per cell and counts on eight blocks per SM: that holds
    only while no stepping kernel needs more than 65536 / (8 * 128) = 64 registers a thread. Assembled for sm_90
    by ptxas (whose counts equal Nsight Compute's on the H100), float32, the paper preset's patch, without spills; in
    deterministic mode too (its integer reductions by Warp's strided ``atomic_add`` took the corrector to 72)."""
    kernel_registers = _kernel_registers()
    ks = _Kernels(wp.float32, Terms(), False, deterministic, P, 128)
    for kernel in (ks.force_and_torque, *ks.rate_update.values()):
        registers, spills = kernel_registers.usage(kernel, shutil.which("ptxas"), tmp_path / kernel.key)
        assert registers <= 64 and spills == 0, (kernel.key, registers, spills)


def test_instruction_mix_counts_a_patch_walks_nodes_by_its_counter():
    """``kernel_registers.py --memory-order``'s instructions per node: a loop over a 45 x 45 patch whose counter
    (compared with the last start, 2025 - 4 * 128) steps 4 nodes of 128 lanes. Neither a 64-bit pointer's step in
    bytes (0x800 with a carry) nor the next node's index from the counter (+0x80) is the count."""
    mix = _kernel_registers().instruction_mix
    walk = ["LDG.E R15, desc[UR14][R14.64]", "IADD3 R21, R39, 0x80, RZ", "FMUL R12, R15, R15",
            "REDG.E.ADD.F32x4.FTZ.RN.STRONG.GPU desc[UR14][R18.64], R12", "IADD3 R42, P3, R42, 0x800, RZ",
            "ISETP.GE.AND P4, PT, R39, 0x5e9, PT", "IADD3 R39, R39, 0x200, RZ", "@!P4 BRA `(.L_x_38)"]
    assert mix(walk, 128, 45 * 45) == "float 1, integer 4, memory 2, 2 per node (4 a lane per iteration)"
    assert mix(walk, 128, 31 * 31) == "float 1, integer 4, memory 2"  # 1513 is past a 31 x 31 patch


def test_kernels_with_lanes_of_their_own_are_compiled_for_them(tmp_path):
    """``stepper.CUDA_LANES``: a kernel named there is built for its own width (its launch bounds say so),
    the others for the block's."""
    ks = _Kernels(wp.float32, Terms(), False, False, P, BLOCK, min_blocks=4, lanes={"forces": 224, "predict": 160})
    widths = {ks.force_and_torque: 224, ks.rate_update[rates.Update.PREDICT]: 160,
              ks.rate_update[rates.Update.CORRECT]: BLOCK, ks.tissue_sums: BLOCK}
    for kernel, width in widths.items():
        assert ks.lanes[kernel] == width
        assert f".maxntid {width}," in _ptx(kernel, tmp_path / kernel.key), kernel.key
    with pytest.raises(ValueError, match="unknown kernels \\['force'\\]"):
        _Kernels(wp.float32, Terms(), False, False, P, BLOCK, lanes={"force": 224})


@pytest.mark.parametrize("scalar", [wp.float32, wp.float64])
def test_deterministic_kernels_reduce_in_integers_only(scalar, tmp_path):
    """kernels/accumulators.py: in deterministic mode no stepping or output kernel makes a float reduction in
    global memory (the GPU would apply it in any order); the lattice sums are 64-bit integer reductions."""
    kernels = [*_Kernels(scalar, Terms(), False, True, P, BLOCK).all(),
               *_Kernels(scalar, Terms(diagnostics=True), False, True, P, BLOCK, clear=False).all()]
    integer = 0
    for kernel in kernels:
        ptx = _ptx(kernel, tmp_path / kernel.key)
        reductions = [line for line in ptx.splitlines()
                      if ".global.add" in line and ("red." in line or "atom." in line)]
        assert not [line for line in reductions if ".f32" in line or ".f64" in line], kernel.key
        integer += sum(".u64" in line or ".s64" in line for line in reductions)
    assert integer > 0
