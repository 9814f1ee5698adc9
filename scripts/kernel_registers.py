"""Registers and spills per thread of every stepping kernel on a Hopper GPU (sm_90), without a GPU:
Warp's NVRTC writes their PTX and the CUDA toolkit's ``ptxas`` assembles it.

    python scripts/kernel_registers.py                   # paper preset: float32, its patch, 128 and 256 lanes
    python scripts/kernel_registers.py --memory-order    # and each loop's global loads, stores, reductions

``--memory-order`` disassembles the kernels (``nvdisasm`` on PATH: the CUDA toolkit, or the ``nvidia-cuda-nvdisasm``
wheel) and prints, per loop of the machine code, its global loads (L), stores (S) and reductions (R) in issue order:
how many loads a warp has in flight before it waits (the latency-bound kernels of session 8's Nsight profile). It
also prints each loop's instructions by kind and, for a loop over patch nodes, the nodes a lane takes per iteration
(its counter's step over the lanes): instructions per node, a static count of what bounds a kernel's issue rate.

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
from warpcell.scene import load_preset  # noqa: E402
from warpcell.stepper import _Kernels  # noqa: E402


def usage(kernel, ptxas: str, where: Path, cubin: Path | None = None) -> tuple[int, int]:
    """(registers, spill-store bytes) of one kernel; its machine code into ``cubin`` if given."""
    path = Path(wp.compile_aot_module(kernel.module, arch=90, module_dir=str(where), use_ptx=True)[0])
    path.write_bytes(path.read_bytes().rstrip(b"\0"))  # NVRTC's PTX ends in a NUL that ptxas reads as text
    for _ in range(2):
        out = subprocess.run([ptxas, "-arch=sm_90", "-v", str(path), "-o", str(cubin or "/dev/null")], capture_output=True, text=True)
        older = re.search(r"current version is '(\S+)'", out.stderr)
        if not older:
            break
        path.write_bytes(re.sub(rb"^\.version \S+", f".version {older[1]}".encode(), path.read_bytes(), count=1, flags=re.M))
    if out.returncode:
        sys.exit(f"ptxas failed on {kernel.key}: {out.stderr.strip().splitlines()[-1]}")
    return int(re.search(r"Used (\d+) registers", out.stderr)[1]), int(re.search(r"(\d+) bytes spill stores", out.stderr)[1])


KINDS = {"float": ("FADD", "FMUL", "FFMA", "FSEL", "FSETP", "FMNMX", "MUFU", "HFMA2", "DADD", "DMUL", "DFMA"),
         "integer": ("IMAD", "IADD3", "VIADD", "ISETP", "LOP3", "SHF", "SEL", "LEA", "IABS", "PRMT", "MOV", "IMNMX")}


def instruction_mix(body: list[str], lanes: int, nodes: int) -> str:
    """A loop's instructions by kind and, for a walk over a patch of ``nodes`` nodes, the nodes a lane takes per
    iteration: the walk's counter is compared with a last start within 9 ``lanes`` of ``nodes`` (a walk two nodes at a
    time stops a block short of them: ``stencil.lone_last``) and stepped by k
    lanes, R = R + k lanes, or into a new register where it holds none ("" where no counter is: not a walk)."""
    mnemonics = [re.sub(r"^@!?U?P\w+\s+", "", o).split()[0].split(".")[0] for o in body]
    counts = {kind: sum(m in names for m in mnemonics) for kind, names in KINDS.items()}
    counts["memory"] = sum(m in ("LDG", "STG", "REDG", "LDS", "STS", "LDL", "STL") for m in mnemonics)
    counters = {m[1] for o in body if (m := re.search(r"ISETP\S*\s+P\d,\s+PT,\s+(R\d+)(?:\.reuse)?,\s+0x([0-9a-f]+)", o))
                and nodes - 9 * lanes <= int(m[2], 16) < nodes}
    adds = [(m[1] == m[2], int(m[3], 16) // lanes) for o in body
            if (m := re.match(r"(?:VIADD|IADD3)\s+(R\d+),\s+(R\d+),\s+0x([0-9a-f]+)", o)) and m[2] in counters
            and int(m[3], 16) % lanes == 0 and int(m[3], 16) > 0]
    k = max(adds, default=None)  # a counter's own step (R = R + k lanes) before the other nodes' indices from it
    per_node = f", {len(body) / k[1]:.0f} per node ({k[1]} a lane per iteration)" if k else ""
    return ", ".join(f"{kind} {n}" for kind, n in counts.items()) + per_node


def memory_order(cubin: Path, lanes: int, nodes: int) -> list[str]:
    """Per loop of the machine code (a branch back to an earlier label), its LDG / STG / RED as L / S / R, and its
    ``instruction_mix``."""
    lines = subprocess.run(["nvdisasm", "-c", str(cubin)], capture_output=True, text=True, check=True).stdout.splitlines()
    labels, code = {}, []
    for line in lines:
        if label := re.match(r"\s*(\.L_x_\d+):", line):
            labels[label[1]] = len(code)
        elif op := re.search(r"/\*[0-9a-f]{4,}\*/\s+(.*?);", line):
            code.append(op[1])
    spans = []
    for end, op in enumerate(code):
        back = re.search(r"BRA\s+(?:\S+\s+)?`\((\.L_x_\d+)\)", op)
        if back and labels.get(back[1], end + 1) <= end:
            spans.append((labels[back[1]], end))
    loops = []
    for start, end in spans:
        body = code[start:end + 1]
        order = "".join(kind for o in body for kind, mnemonic in (("L", "LDG"), ("S", "STG"), ("R", "RED"))
                        if re.search(rf"\b{mnemonic}", o))
        inner = not any(start <= s < e <= end for s, e in spans if (s, e) != (start, end))
        mix = instruction_mix(body, lanes, nodes) if inner else "holds the loops above"  # an outer loop: no per-node count
        if order:
            loops.append(f"{len(body)} instructions ({mix}): {order}")
    return loops


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--patch", type=int, default=load_preset("paper")["cells"]["patch"], help="default: the paper preset's")
    ap.add_argument("--block", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--min-blocks", type=int, nargs="+", default=[0], help="__launch_bounds__ blocks per SM (stepper.CUDA_MIN_BLOCKS)")
    ap.add_argument("--float64", action="store_true")
    ap.add_argument("--deterministic", action="store_true", help="deterministic mode's kernels (fixed-point lattice sums)")
    ap.add_argument("--ordered", action="store_true",
                    help="the kernels that serve cells in space order (warpcell.stepper.ordered_launch)")
    ap.add_argument("--memory-order", action="store_true", help="also each loop's global loads/stores/reductions (nvdisasm)")
    args = ap.parse_args(argv)
    ptxas = shutil.which("ptxas")
    if ptxas is None:
        sys.exit("no ptxas on PATH: install the CUDA toolkit (its compiler, not a driver) to count registers")
    if args.memory_order and shutil.which("nvdisasm") is None:
        sys.exit("no nvdisasm on PATH: install the CUDA toolkit or the nvidia-cuda-nvdisasm wheel (its bin/ on PATH)")
    scalar = wp.float64 if args.float64 else wp.float32
    print(f"{'lanes':>5} {'min blocks':>10}  {'kernel':<13} {'registers':>9}  spill bytes")
    with tempfile.TemporaryDirectory() as tmp:
        for block, min_blocks in itertools.product(args.block, args.min_blocks):
            ks = _Kernels(scalar, Terms(), False, args.deterministic, args.patch, block, min_blocks=min_blocks,
                          ordered=args.ordered)
            named = [("forces", ks.force_and_torque), *((u.value, k) for u, k in ks.rate_update.items())]
            for name, kernel in named:
                where = Path(tmp) / f"{block}-{min_blocks}-{name}"
                cubin = where / "kernel.cubin" if args.memory_order else None
                regs, spills = usage(kernel, ptxas, where, cubin)
                print(f"{block:>5} {min_blocks:>10}  {name:<13} {regs:>9}  {spills}")
                for loop in memory_order(cubin, block, args.patch ** 2) if cubin else []:
                    print(f"{'':>33}loop of {loop}")


if __name__ == "__main__":
    main()
