"""One Heun step of the paper scene (N cells at the paper's density), launched kernel by kernel between
cuProfilerStart and cuProfilerStop, for Nsight Compute:

    ncu --profile-from-start off --section SpeedOfLight --section Occupancy --section LaunchStats \
        python scripts/profile_step.py --cells 896

Without ncu it prints each kernel's GPU time (as ``bench.py --profile``).
"""

from __future__ import annotations

import argparse
import ctypes

import warp as wp

wp.config.log_level = 30

import warpcell  # noqa: E402
import warpcell.stepper  # noqa: E402
from bench import ORDERS, PAPER, kernel_profile, paper_side, use_order  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=896)
    ap.add_argument("--block", type=int, default=None)
    ap.add_argument("--order", choices=list(ORDERS), default="auto", help="as bench.py --order")
    args = ap.parse_args(argv)
    L = paper_side(args.cells)
    use_order(args.order)
    if args.block:
        warpcell.stepper.CUDA_CELL_BLOCK = args.block  # the kernels are compiled for the block width
    sim = warpcell.Simulation.seeded(args.cells, L, L, PAPER, seed=1, device="cuda")
    sim.relax(1.0)
    sim.step(sim.numerics.check_every)
    kernel_profile(sim, steps=2)  # warm: every kernel of a step loaded
    cuda = ctypes.CDLL("libcuda.so.1")
    wp.synchronize_device(sim.device)
    cuda.cuProfilerStart()
    sim.stepper._launch_step(sim.state)
    wp.synchronize_device(sim.device)
    cuda.cuProfilerStop()


if __name__ == "__main__":
    main()
