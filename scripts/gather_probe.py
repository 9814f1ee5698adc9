"""Would tissue sums gathered per site beat sums reduced per patch node? One state, the sums two ways, timed.

Issue 7's ≥ 50 % of the roofline needs about half of the L2's work per patch node (docs/BENCHMARKS.md, "The L2
ceiling"), and much of that work is the lattice: each site lies under ≈ 11-13 patches, and every patch node of a
step reduces into its site (``red.global.add.v4``) and reads it back. The alternative data flow this measures
(option (b) of the issue's note) turns the reduction around:

- *scatter* (today): ``kernels/tissue.py``'s ``tissue_sums``, one block per cell, each node adding its (phi^2,
  phi^4, phi Q) into its site; the lattice must be zeroed first (``clear_tissue``).
- *gather*: the lattice in tiles of ``TILE_X`` x ``TILE_Y`` sites; each tile keeps the list of the cells whose
  patch covers any of its sites (``list_cells`` appends, ``sort_lists`` orders each list so the sums do not depend
  on the order of the appends); one thread per site then sums its tile's cells' nodes that lie on it and stores the
  site once (``gather_sums``). No atomics on the lattice, nothing to clear, and the same result on every run.

It checks the gather against the scatter (the same sums up to float rounding) and prints each kernel's GPU time:

    python scripts/gather_probe.py --device cuda --cells 14336 [--patch 49] [--repeats 20]

A gather thread walks every cell of its tile's list, also those whose patch misses its site, so it pays for the
list's size (printed, with the cells over each site) as well as for its nodes.
"""

from __future__ import annotations

import argparse
import functools
import math
import statistics
import sys
import time

import numpy as np
import warp as wp

wp.config.log_level = 30

import warpcell  # noqa: E402

TILE_X = 32  # sites of a tile along x: one warp reads a row of each listed patch, coalesced
TILE_Y = 4
CAPACITY = 64  # cells a tile may list (default): at the paper's density and P = 49 a 32 x 4 tile lists ~22, at most ~30

vec2 = wp.vec2f
vec4 = wp.vec4f


@wp.func
def tile_span(start: int, P: int, L: int, offset: int, T: int, part: int):
    """The tiles (of T sites, counted from the stacked lattice's row 0 for y) that the part-th (0 or 1) of the at most
    two runs of 0..L a patch row from ``start`` covers holds, as a range [first, last + 1); the second run stops
    before the first's tiles, so a tile shared by both (a lattice of fewer than two tiles) is listed once."""
    first = (offset + start) // T
    last = (offset + wp.min(start + P, L) - 1) // T
    if part == 1:
        last = wp.min((offset + start + P - L - 1) // T, first - 1)
        first = offset // T
        if start + P <= L:
            last = first - 1  # no second run: the patch does not wrap
    return first, last + 1


@wp.kernel
def list_cells(origin: wp.array2d(dtype=wp.int32), theta: wp.array(dtype=wp.float32), P: int, Lx: int, Ly: int,
               tiles_x: int, count: wp.array(dtype=wp.int32), cells: wp.array2d(dtype=wp.int32),
               director: wp.array(dtype=vec2)):
    """Cell j appends itself to every tile its patch touches, and stores its (cos, sin) 2 theta for the gather."""
    j = wp.tid()
    x0 = origin[j, 0]
    y0 = origin[j, 1]
    row0 = origin[j, 2]
    director[j] = vec2(wp.cos(2.0 * theta[j]), wp.sin(2.0 * theta[j]))
    for part_y in range(2):
        ty0, ty1 = tile_span(y0, P, Ly, row0, TILE_Y, part_y)
        for ty in range(ty0, ty1):
            for part_x in range(2):
                tx0, tx1 = tile_span(x0, P, Lx, 0, TILE_X, part_x)
                for tx in range(tx0, tx1):
                    t = ty * tiles_x + tx
                    slot = wp.atomic_add(count, t, 1)
                    if slot < cells.shape[1]:
                        cells[t, slot] = j


@wp.kernel
def sort_lists(count: wp.array(dtype=wp.int32), cells: wp.array2d(dtype=wp.int32)):
    """Each tile's list in increasing cell order (insertion sort, ~24 entries): the appends' order varies."""
    t = wp.tid()
    n = wp.min(count[t], cells.shape[1])
    for a in range(1, n):
        v = cells[t, a]
        b = a - 1
        while b >= 0 and cells[t, b] > v:
            cells[t, b + 1] = cells[t, b]
            b -= 1
        cells[t, b + 1] = v


@functools.cache
def build_gather(P: int):
    """The gather for patch side P (a compile-time constant, as in the engine's patch kernels)."""

    @wp.kernel
    def gather_sums(phi: wp.array(dtype=wp.float32), origin: wp.array2d(dtype=wp.int32),
                    director: wp.array(dtype=vec2), count: wp.array(dtype=wp.int32),
                    cells: wp.array2d(dtype=wp.int32), Lx: int, Ly: int, rows: int, tiles_x: int,
                    sums: wp.array(dtype=vec4)):
        """(sum phi^2, sum phi^4, Qxx, Qxy) at one site from its tile's cells, stored once."""
        tid = wp.tid()
        t = tid // (TILE_X * TILE_Y)
        local = tid - t * (TILE_X * TILE_Y)
        X = (t % tiles_x) * TILE_X + local % TILE_X
        Y = (t // tiles_x) * TILE_Y + local // TILE_X
        if X < Lx and Y < rows:
            acc = vec4()
            for m in range(wp.min(count[t], cells.shape[1])):
                j = cells[t, m]
                dx = X - origin[j, 0]
                if dx < 0:
                    dx += Lx
                rel = Y - origin[j, 2]  # the site's row on cell j's replica: outside 0..Ly on another one
                dy = rel - origin[j, 1]
                if dy < 0:
                    dy += Ly
                if dx < P and dy < P and rel >= 0 and rel < Ly:
                    p = phi[j * (P * P) + dy * P + dx]
                    p2 = p * p
                    q = director[j]
                    acc += vec4(p2, p2 * p2, p * q[0], p * q[1])
            sums[Y * Lx + X] = acc

    return gather_sums


class Gather:
    """The tiles' lists and the gather for one lattice, cell count and patch side."""

    def __init__(self, N: int, P: int, Lx: int, Ly: int, rows: int, device, capacity: int = CAPACITY):
        self.N, self.P, self.Lx, self.Ly, self.rows, self.device = N, P, Lx, Ly, rows, device
        self.tiles_x, tiles_y = -(-Lx // TILE_X), -(-rows // TILE_Y)
        self.tiles = self.tiles_x * tiles_y
        self.count = wp.zeros(self.tiles, dtype=wp.int32, device=device)
        self.capacity = capacity
        self.cells = wp.zeros((self.tiles, capacity), dtype=wp.int32, device=device)
        self.director = wp.zeros(N, dtype=vec2, device=device)
        self.kernel = build_gather(P)

    def list(self, origin, theta) -> None:
        self.count.zero_()
        wp.launch(list_cells, self.N, [origin, theta, self.P, self.Lx, self.Ly, self.tiles_x],
                  [self.count, self.cells, self.director], device=self.device)
        wp.launch(sort_lists, self.tiles, [], [self.count, self.cells], device=self.device)

    def overflow(self) -> int:
        """The most cells any tile had to drop (0: every list is whole)."""
        return max(0, int(self.count.numpy().max()) - self.capacity)

    def sums(self, phi_flat, origin, out) -> None:
        wp.launch(self.kernel, self.tiles * TILE_X * TILE_Y,
                  [phi_flat, origin, self.director, self.count, self.cells, self.Lx, self.Ly, self.rows, self.tiles_x],
                  [out], device=self.device, block_dim=TILE_X * TILE_Y)


def scatter_and_gather(sim, capacity: int = CAPACITY):
    """The tissue sums of ``sim``'s state by the engine's scatter and by the gather: (scatter, gather, Gather)."""
    stepper, state = sim.stepper, sim.state
    stepper.prime(state)
    scattered = stepper.ws.tissue.sums.numpy().reshape(-1, 4)
    g = Gather(state.n_cells, state.patch, stepper.Lx, stepper.Ly, stepper.rows, stepper.device, capacity)
    g.list(state.origin, state.theta)
    out = wp.zeros(stepper.rows * stepper.Lx, dtype=vec4, device=stepper.device)
    g.sums(stepper.flat(state.phi), state.origin, out)
    return scattered, out.numpy(), g


def kernel_times(launch, device, repeats: int) -> dict[str, float]:
    """Median GPU time per kernel name (µs) of ``launch()`` over ``repeats`` runs; on the CPU the wall time of the
    whole of it (Warp times no CPU kernel)."""
    launch()  # warm: modules loaded
    wp.synchronize_device(device)
    if wp.get_device(device).is_cpu:
        walls = []
        for _ in range(repeats):
            start = time.perf_counter()
            launch()
            walls.append((time.perf_counter() - start) * 1e6)
        return {"(all, wall time)": statistics.median(walls)}
    per_name: dict[str, list[float]] = {}
    for _ in range(repeats):
        with wp.ScopedTimer("probe", cuda_filter=wp.TIMING_KERNEL | wp.TIMING_MEMSET, report_func=lambda *a: None,
                            print=False) as timer:
            launch()
            wp.synchronize_device(device)
        run: dict[str, float] = {}
        for r in timer.timing_results:
            name = r.name.split("__locals__")[-1].replace("_cuda_kernel_forward", "")
            run[name] = run.get(name, 0.0) + r.elapsed * 1e3
        for name, t in run.items():
            per_name.setdefault(name, []).append(t)
    return {name: statistics.median(ts) for name, ts in per_name.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--cells", type=int, default=14336, help="at the paper's density: L = 400 sqrt(N / 896)")
    ap.add_argument("--patch", type=int, default=None, help="patch side (default: the paper preset's)")
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--capacity", type=int, default=CAPACITY, help="cells a tile's list holds")
    args = ap.parse_args(argv)
    sys.path.insert(0, __file__.rsplit("/", 1)[0])
    from bench import PAPER  # noqa: E402

    L = int(round(400 * math.sqrt(args.cells / 896)))
    params = {**PAPER, **({"patch": args.patch} if args.patch else {})}
    sim = warpcell.Simulation.seeded(args.cells, L, L, params, seed=1, device=args.device)
    sim.relax(1.0)
    scattered, gathered, g = scatter_and_gather(sim, args.capacity)
    if g.overflow():
        print(f"error: a tile has {g.overflow()} cells more than its list holds ({args.capacity}): raise --capacity",
              file=sys.stderr)
        return 1
    err = float(np.abs(gathered - scattered).max() / np.abs(scattered).max())
    stepper, state = sim.stepper, sim.state
    P, N = state.patch, state.n_cells
    print(f"{N} cells on {L}^2, P = {P}, {sim.device}; gather vs scatter: max |difference| / max |sum| = {err:.1e}")
    counts = g.count.numpy()
    print(f"cells listed per tile ({TILE_X} x {TILE_Y}): mean {counts.mean():.1f}, max {counts.max()}; "
          f"patches over a site: {N * P * P / (L * L):.1f}")
    ws = stepper.ws
    out = wp.zeros(stepper.rows * stepper.Lx, dtype=vec4, device=sim.device)

    def scatter():
        wp.launch(stepper.kernels.clear_tissue, stepper.rows * stepper.Lx, [], ws.tissue.arrays(), device=sim.device)
        stepper.launch_tissue_sums(stepper.kernels, state.phi, state.theta, state.origin)

    def gather():
        g.list(state.origin, state.theta)
        g.sums(stepper.flat(state.phi), state.origin, out)

    print(f"{'kernel':32s} {'us':>9s}")
    for label, launch in (("scatter", scatter), ("gather", gather)):
        times = kernel_times(launch, sim.device, args.repeats)
        for name, t in times.items():
            print(f"  {name:30s} {t:9.1f}")
        print(f"{label + ' total':32s} {sum(times.values()):9.1f}")
    return 0 if err < 1e-5 else 1


if __name__ == "__main__":
    sys.exit(main())
