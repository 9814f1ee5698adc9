"""Registers and spills per thread of the stepping kernels on a Hopper GPU (sm_90), without a GPU:
Warp's NVRTC writes their PTX and the CUDA toolkit's ``ptxas`` assembles it.

    python scripts/kernel_registers.py            # paper preset: float32, P = 45, 128 and 256 lanes

Registers decide how many blocks an SM holds (docs/BENCHMARKS.md, session 9: these counts equal Nsight Compute's
on the H100), so a kernel change's register cost can be checked before a GPU call. A ptxas older than Warp's NVRTC
rejects the PTX's ``.version``; it is lowered to the one that ptxas names, which is harmless while the kernels use
no newer PTX feature (ptxas would then fail, loudly).
"""

from __future__ import annotations

import argparse
import itertools
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import warp as wp

wp.config.quiet = True

from warpcell.kernels import rates  # noqa: E402
from warpcell.kernels.terms import Terms  # noqa: E402
from warpcell.stepper import _Kernels  # noqa: E402


def usage(kernel, ptxas: str, where: Path) -> tuple[int, int]:
    """(registers, spill-store bytes) of one kernel."""
    path = Path(wp.compile_aot_module(kernel.module, arch=90, module_dir=str(where), use_ptx=True)[0])
    path.write_bytes(path.read_bytes().rstrip(b"\0"))  # NVRTC's PTX ends in a NUL that ptxas reads as text
    for _ in range(2):
        out = subprocess.run([ptxas, "-arch=sm_90", "-v", str(path), "-o", "/dev/null"], capture_output=True, text=True)
        older = re.search(r"current version is '(\S+)'", out.stderr)
        if not older:
            break
        path.write_bytes(re.sub(rb"^\.version \S+", f".version {older[1]}".encode(), path.read_bytes(), count=1, flags=re.M))
    if out.returncode:
        sys.exit(f"ptxas failed on {kernel.key}: {out.stderr.strip().splitlines()[-1]}")
    return int(re.search(r"Used (\d+) registers", out.stderr)[1]), int(re.search(r"(\d+) bytes spill stores", out.stderr)[1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--patch", type=int, default=45)
    ap.add_argument("--block", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--min-blocks", type=int, nargs="+", default=[0], help="__launch_bounds__ blocks per SM (stepper.CUDA_MIN_BLOCKS)")
    ap.add_argument("--float64", action="store_true")
    args = ap.parse_args(argv)
    ptxas = shutil.which("ptxas")
    if ptxas is None:
        sys.exit("no ptxas on PATH: install the CUDA toolkit (its compiler, not a driver) to count registers")
    scalar = wp.float64 if args.float64 else wp.float32
    print(f"{'lanes':>5} {'min blocks':>10}  {'kernel':<10} {'registers':>9}  spill bytes")
    with tempfile.TemporaryDirectory() as tmp:
        for block, min_blocks in itertools.product(args.block, args.min_blocks):
            ks = _Kernels(scalar, Terms(), False, False, args.patch, block, min_blocks=min_blocks)
            named = [("forces", ks.force_and_torque), ("predictor", ks.rate_update[rates.Update.PREDICT]),
                     ("corrector", ks.rate_update[rates.Update.CORRECT])]
            for name, kernel in named:
                regs, spills = usage(kernel, ptxas, Path(tmp) / f"{block}-{min_blocks}-{name}")
                print(f"{block:>5} {min_blocks:>10}  {name:<10} {regs:>9}  {spills}")


if __name__ == "__main__":
    main()
