"""Throughput of the stepper: steps/s, evaluations/s and patch-node evaluations/s for N cells at the
paper's density (896 cells on 400 x 400), with the achieved bandwidth beside the card's copy bandwidth, counted
by the floor's bytes and by those the kernels' data flow needs at the least.

    python scripts/bench.py --device cuda --cells 896 14336 100352 --csv out/bench.csv
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import time

import numpy as np
import warp as wp

wp.config.log_level = 30  # warnings only: no init banner or module-load lines

import warpcell  # noqa: E402
import warpcell.cell_order  # noqa: E402
import warpcell.stepper  # noqa: E402
from warpcell.device import resolve_device  # noqa: E402
from warpcell.kernels.rates import Update  # noqa: E402
from warpcell.scene import load_preset  # noqa: E402

DEFAULT_BLOCK = warpcell.stepper.CUDA_CELL_BLOCK
RANDOM_MAX = 60000  # larger scenes start from the triangular lattice
SPATIAL_ORDER = warpcell.cell_order.spatial_order


def z_order(origin: np.ndarray, Lx: int, rows: int) -> np.ndarray:
    """A trial order, the default before session 14: a Z-order (Morton) curve over squares of about one cell
    spacing (arguments as ``cell_order.spatial_order``; ``scripts/cell_locality.py`` models it)."""
    origin = np.asarray(origin)
    spacing = np.sqrt(Lx * rows / len(origin))
    x = np.floor(origin[:, 0] / spacing).astype(np.uint64)
    y = np.floor((origin[:, 1] + origin[:, 2]) / spacing).astype(np.uint64)
    code = np.zeros(len(origin), dtype=np.uint64)
    for bit in range(32):
        one = np.uint64(1)
        code |= ((x >> np.uint64(bit)) & one) << np.uint64(2 * bit)
        code |= ((y >> np.uint64(bit)) & one) << np.uint64(2 * bit + 1)
    return np.argsort(code, kind="stable").astype(np.int32)


def seeded_order(origin, Lx, rows):
    """The cells as seeded, through the order array."""
    return np.arange(len(origin), dtype=np.int32)


# --order: warpcell.stepper.ORDERED_LAUNCH, and the order the ordered kernels get: bands (cell_order's), the seeded
# one ("indirect": what the indirection alone costs) or the Z-order curve
ORDERS = {"auto": (None, SPATIAL_ORDER), "seeded": (False, SPATIAL_ORDER), "bands": (True, SPATIAL_ORDER),
          "indirect": (True, seeded_order), "curve": (True, z_order)}
# the paper preset's model, dt and patch, read from warpcell/scenes/paper.toml (in the rows of session 2
# its mu was 3 and its patch the automatic 41; mu does not change the cost, the patch does: P^2)
_PRESET = load_preset("paper")
PAPER = {**_PRESET["model"], "dt": _PRESET["numerics"]["dt"], "patch": _PRESET["cells"]["patch"]}


def paper_side(n_cells: int) -> int:
    """The side L of the square lattice that holds n_cells at the paper scene's density (896 cells on 400²)."""
    return int(round(400 * math.sqrt(n_cells / 896)))


def copy_bandwidth(device, nbytes=1 << 30) -> float:
    """Device-to-device copy bandwidth in bytes/s (read + write), the roofline's ceiling."""
    n = nbytes // 4
    a = wp.full(n, 1.0, dtype=wp.float32, device=device)
    b = wp.empty(n, dtype=wp.float32, device=device)
    wp.copy(b, a)
    wp.synchronize_device(device)
    reps = 20 if device.is_cuda else 2
    t = time.perf_counter()
    for _ in range(reps):
        wp.copy(b, a)
    wp.synchronize_device(device)
    return 2 * nbytes * reps / (time.perf_counter() - t)


def min_bytes_per_step(N, P, L, itemsize, evaluations) -> float:
    """Fewest bytes a step can move: per evaluation, read phi and write its rate on every patch node
    (N P^2 each), and write then read once each tissue field it needs (sum phi^2, Qxx, Qxy, P, vx, vy)."""
    return evaluations * itemsize * (2 * N * P * P + 2 * 6 * L * L)


def patch_passes(update: Update) -> int:
    """Passes over the patch buffers that an evaluation ending in ``update`` needs at the least. Its input is read
    twice, by the force kernel and by the rate kernel: the rate waits for every cell's force, because theta's rate
    needs omega_i, a sum over the tissue velocity. The update reads Heun's y0, or RKL2's y0, Y_{j-2} and k1, and it
    writes the new state and RKL2's k1 (docs/BENCHMARKS.md, "Where things stand")."""
    reads = 2 + (update is Update.CORRECT) + 3 * update.recurs
    return reads + update.fills + update.stores_rate


def dataflow_bytes_per_step(N, P, L, itemsize, integrator, stages) -> float:
    """``min_bytes_per_step`` with the patch buffers passed as often as the data flow needs (``patch_passes``):
    the ceiling for kernels of this design, beside the floor's."""
    updates = warpcell.stepper.step_updates(integrator, stages)
    passes = sum(patch_passes(u) for u in updates)
    return itemsize * (passes * N * P * P + len(updates) * 2 * 6 * L * L)


def kernel_profile(sim, steps: int = 5) -> None:
    """GPU time per kernel over a few steps launched one by one (no graph), largest first."""
    wp.synchronize_device(sim.device)
    with wp.ScopedTimer("profile", cuda_filter=wp.TIMING_KERNEL, report_func=lambda *a: None, print=False) as timer:
        for _ in range(steps):
            sim.stepper._launch_step(sim.state)
        wp.synchronize_device(sim.device)
    totals = {}
    for r in timer.timing_results:
        name = r.name.split("build__locals__")[-1].split("build_updates__locals__")[-1]
        n, t = totals.get(name, (0, 0.0))
        totals[name] = (n + 1, t + r.elapsed)
    whole = sum(t for _, t in totals.values())
    print(f"  per step: {len(timer.timing_results) / steps:.0f} launches, {whole / steps * 1e3:.1f} us of kernel time")
    for name, (n, t) in sorted(totals.items(), key=lambda kv: -kv[1][1]):
        print(f"    {name:40s} {n // steps:3d}/step {t / steps * 1e3:9.1f} us/step")


def use_order(order: str) -> None:
    """Kernels built ordered or not (``ORDERS``), and the order the ordered ones get."""
    warpcell.stepper.ORDERED_LAUNCH, spatial_order = ORDERS[order]
    warpcell.cell_order.spatial_order = spatial_order


def bench(n_cells: int, device: str, steps: int, precision: str, integrator: str, block: int | None = None,
          deterministic: bool = False, profile: bool = False, max_seconds: float = 10.0, patch: int | None = None,
          sync_every: int = 10, min_blocks: int = 0, lanes: dict[str, int] | None = None, order: str = "auto"):
    L = paper_side(n_cells)
    params = {**PAPER, "precision": precision, "integrator": integrator, "deterministic": deterministic}
    if patch is not None:
        params["patch"] = patch
    init = "random" if n_cells <= RANDOM_MAX else "triangular"  # random placement is O(N^2)
    warpcell.stepper.CUDA_CELL_BLOCK = block or DEFAULT_BLOCK  # the kernels are compiled for the block width
    warpcell.stepper.CUDA_MIN_BLOCKS = min_blocks  # and their launch bounds
    warpcell.stepper.CUDA_LANES = lanes or {}  # and single kernels' own widths
    use_order(order)  # and for serving cells in space order or as seeded
    sim = warpcell.Simulation.seeded(n_cells, L, L, params, init=init, seed=1, device=device)
    sim.relax(1.0)  # compiles the passive kernels and smooths the sharp discs
    sim.step(sim.numerics.check_every)  # compiles the active kernels, records the CUDA graph
    wp.synchronize_device(sim.device)
    t = time.perf_counter()
    done, elapsed = 0, 0.0
    while done < steps and (done < 10 or elapsed < max_seconds):  # large scenes: fewer steps, at least 10
        n = min(sync_every, steps - done) if done >= 10 else 10
        sim.step(n)  # its health checks are pipelined within these n steps, as in a run
        done += n
        wp.synchronize_device(sim.device)
        elapsed = time.perf_counter() - t
    steps = done
    if profile and sim.device.is_cuda:
        kernel_profile(sim)
    P = sim.state.patch
    evals = len(warpcell.stepper.step_updates(integrator, sim.numerics.stages))
    sps = steps / elapsed
    itemsize = 4 if precision == "float32" else 8
    nbytes = min_bytes_per_step(n_cells, P, L, itemsize, evals)
    flow = dataflow_bytes_per_step(n_cells, P, L, itemsize, integrator, sim.numerics.stages)
    return dict(cells=n_cells, L=L, P=P, init=init, device=str(sim.device), precision=precision, integrator=integrator,
                block=sim.stepper.block, lanes=format_lanes(lanes if sim.device.is_cuda else None),
                min_blocks=min_blocks, deterministic=deterministic, ordered=sim.stepper.ordered,
                steps=steps, seconds=elapsed, steps_per_s=sps, evals_per_s=sps * evals,
                node_evals_per_s=sps * evals * n_cells * P * P, min_GB_per_step=nbytes / 1e9,
                achieved_GBps=nbytes * sps / 1e9, dataflow_GB_per_step=flow / 1e9, dataflow_GBps=flow * sps / 1e9,
                time_units_per_s=sps * sim.numerics.dt)


def parse_lanes(text: str) -> dict[str, int]:
    """'forces=224,predict=160' -> {'forces': 224, 'predict': 160}; '-' -> {} (every kernel at --block's width)."""
    if text == "-":
        return {}
    try:
        return {name: int(width) for name, width in (item.split("=") for item in text.split(","))}
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected kernel=lanes[,kernel=lanes...], e.g. forces=224,predict=160")


def format_lanes(lanes: dict[str, int] | None) -> str:
    return ",".join(f"{k}={v}" for k, v in (lanes or {}).items()) or "-"


def bench_replicas(n_replicas: int, device: str, steps: int, precision: str, integrator: str):
    """Replica-steps/s of the 896-cell paper scene: n_replicas batched in the same launches vs one alone."""
    steps = max(10, steps // 4)  # a batch of 100 paper scenes is slow per step
    params = {**PAPER, "precision": precision, "integrator": integrator}
    rates = {}
    for label, count in (("alone", 1), ("batched", n_replicas)):
        sims = [warpcell.Simulation.seeded(896, 400, 400, params, seed=1 + r, device=device) for r in range(count)]
        sim = sims[0] if count == 1 else warpcell.Simulation.batch(sims)
        sim.relax(1.0)
        sim.step(sim.numerics.check_every)
        wp.synchronize_device(sim.device)
        t = time.perf_counter()
        sim.step(steps)
        wp.synchronize_device(sim.device)
        rates[label] = count * steps / (time.perf_counter() - t)
    return dict(replicas=n_replicas, alone_replica_steps_per_s=rates["alone"],
                batched_replica_steps_per_s=rates["batched"], speedup=rates["batched"] / rates["alone"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="auto")
    ap.add_argument("--cells", type=int, nargs="*", default=[896])
    ap.add_argument("--steps", type=int, default=200, help="steps per scene (in tens; fewer if --max-seconds pass first)")
    ap.add_argument("--max-seconds", type=float, default=10.0, help="stop timing a scene after this long (at least 10 steps)")
    ap.add_argument("--precision", default="float32")
    ap.add_argument("--integrator", default="heun")
    ap.add_argument("--csv", default=None)
    ap.add_argument("--replicas", type=int, default=0,
                    help="also compare this many batched paper-scene replicas with one run alone")
    ap.add_argument("--deterministic", choices=["off", "on", "both"], default="off",
                    help="numerics.deterministic: fixed-point lattice sums (bit-identical reruns on CUDA)")
    ap.add_argument("--profile", action="store_true", help="also print GPU time per kernel")
    ap.add_argument("--patch", type=int, default=None, help="patch side (default: the paper preset's; 0: automatic)")
    ap.add_argument("--sync-every", type=int, default=10,
                    help="steps between host syncs of the timing loop (10: the rows in docs/BENCHMARKS.md; a run "
                         "syncs only at its callbacks, so e.g. 250 measures a run's pipelined rate)")
    ap.add_argument("--min-blocks", type=int, nargs="+", default=[0],
                    help="blocks per SM the stepping kernels are compiled to fit (CUDA __launch_bounds__; 0: none)")
    ap.add_argument("--block", type=int, nargs="+", default=[None],
                    help="threads per cell (default: 1 on CPU, warpcell.stepper.CUDA_CELL_BLOCK on CUDA)")
    ap.add_argument("--order", choices=list(ORDERS), nargs="+", default=["auto"],
                    help="blocks serve cells as seeded, in bands (warpcell/cell_order.py), as seeded through "
                         "the ordered kernels (indirect), along a Z-order curve (a trial), or as "
                         "warpcell.stepper.ordered_launch picks by scene size (auto)")
    ap.add_argument("--lanes", type=parse_lanes, nargs="+", default=[{}],
                    help="kernels at widths of their own (warpcell.stepper.CUDA_LANES), one set per run: "
                         "'forces=224,predict=160'; '-' for none")
    args = ap.parse_args(argv)
    dev = resolve_device(args.device)
    bw = copy_bandwidth(dev)
    print(f"warp {wp.__version__}, device {dev} ({dev.name}), copy bandwidth {bw / 1e9:.0f} GB/s", flush=True)
    rows = []
    modes = args.block
    determinism = {"off": [False], "on": [True], "both": [False, True]}[args.deterministic]
    for n in args.cells:
        for mode, det, mb, lanes, order in itertools.product(modes, determinism, args.min_blocks, args.lanes, args.order):
            r = bench(n, args.device, args.steps, args.precision, args.integrator, mode, det, args.profile, args.max_seconds,
                      args.patch, args.sync_every, mb, lanes, order)
            r["roofline_fraction"] = r["achieved_GBps"] * 1e9 / bw
            r["dataflow_fraction"] = r["dataflow_GBps"] * 1e9 / bw
            rows.append(r)
            print(f"N={r['cells']:>8} L={r['L']:>6} P={r['P']} block={r['block']} lanes={r['lanes']} ordered={int(r['ordered'])} min-blocks={r['min_blocks']} det={int(r['deterministic'])} steps/s={r['steps_per_s']:10.1f} "
                  f"node-evals/s={r['node_evals_per_s']:.3e} GB/s={r['achieved_GBps']:8.1f} "
                  f"({100 * r['roofline_fraction']:.1f}% of copy; {100 * r['dataflow_fraction']:.1f}% by the data flow's bytes) time-units/s={r['time_units_per_s']:.1f}", flush=True)
    if args.replicas:
        r = bench_replicas(args.replicas, args.device, args.steps, args.precision, args.integrator)
        print(f"replicas={r['replicas']} alone {r['alone_replica_steps_per_s']:.1f} replica-steps/s, batched "
              f"{r['batched_replica_steps_per_s']:.1f} replica-steps/s: {r['speedup']:.2f}x", flush=True)
    if args.csv and rows:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return rows


if __name__ == "__main__":
    main()
