"""The lattice a GPU's resident blocks touch at once, with cells served as seeded, in bands (``warpcell.cell_order``)
or along a Z-order curve (a trial order, ``bench.py --order curve``): for each run of ``resident``
consecutive blocks, the distinct lattice sites under their patches, in MB of the lattice fields a Heun evaluation
reads and writes per site, against the card's L2; and how many of those blocks' patches cover a touched site on
average (the blocks that add into one site at the same time). A model, not a measurement: it assumes the blocks
run in launch order, ``resident`` at a time (128 lanes: 8 blocks per SM, 1 056 on 132 SMs; 256 lanes: 528), and
counts only the lattice sums, not the patches.

    python scripts/cell_locality.py --cells 896 14336 114688 --resident 528 1056
    python scripts/cell_locality.py --cells 14336 --group 2 4 8

``--group`` models a design not built (option (d), docs/BENCHMARKS.md): one block serving ``g`` consecutive cells,
their patches' lattice sums staged in a shared-memory tile over the group's bounding box, so that the block gathers
and reduces each site once for all its patches. It prints how many lattice accesses per patch node that leaves
(the distinct sites under the group's patches over its g P² nodes), the tile's size, and the bytes per patch node
a Heun step requests from the L2, against the engine's, by ``l2_ceiling.requested_bytes`` (a model that fits
session 12's counters; grouping scales only its lattice term).
"""

from __future__ import annotations

import argparse

import numpy as np

from bench import PAPER, RANDOM_MAX, paper_side, z_order  # the scenes bench.py runs, its patch, and its trial order
from l2_ceiling import requested_bytes
from warpcell import cell_order, initial

SITE_BYTES = 3 * 16 + 3 * 4 + 3 * 8  # three sets of float4 sums, sum phi and float2 velocity (float32)


def working_sets(origin: np.ndarray, order: np.ndarray, L: int, P: int, resident: int):
    """For each run of ``resident`` consecutive blocks: MB of lattice fields under their patches, and the
    mean number of their patches over a site they touch."""
    offs = np.arange(P)
    sizes, cover = [], []
    for start in range(0, len(order) - resident + 1, resident):
        cells = order[start:start + resident]
        rows = (origin[cells, 1, None] + offs) % L  # (cells, P)
        cols = (origin[cells, 0, None] + offs) % L
        sites = (rows[:, :, None] * L + cols[:, None, :]).ravel()
        n_sites = np.unique(sites).size
        sizes.append(n_sites * SITE_BYTES / 1e6)
        cover.append(sites.size / n_sites)
    return np.array(sizes), np.array(cover)


def group_footprints(origin: np.ndarray, order: np.ndarray, L: int, P: int, g: int):
    """For each run of ``g`` consecutive cells: the distinct lattice sites under their patches, and the sites of
    the bounding box of those patches (the tile a block would stage), on the periodic lattice."""
    union, box = [], []
    for start in range(0, len(order) - g + 1, g):
        o = origin[order[start:start + g], :2].astype(np.int64)
        d = (o - o[0] + L // 2) % L - L // 2  # offsets from the first patch, nearest image
        lo = d.min(axis=0)
        width, height = d.max(axis=0) - lo + P
        covered = np.zeros((height, width), bool)
        for dx, dy in d - lo:
            covered[dy:dy + P, dx:dx + P] = True
        union.append(covered.sum())
        box.append(width * height)
    return np.array(union), np.array(box)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="*", default=[896, 14336, 114688])
    ap.add_argument("--resident", type=int, nargs="*", default=[528, 1056])
    ap.add_argument("--patch", type=int, default=PAPER["patch"], help="default: the paper preset's")
    ap.add_argument("--group", type=int, nargs="*", default=[],
                    help="cells per block of option (d): lattice accesses per node and tile sizes (no working sets)")
    args = ap.parse_args(argv)
    for n in args.cells:
        L = paper_side(n)
        random = n <= RANDOM_MAX
        centres = initial.random_centres(n, L, L, seed=1) if random else initial.triangular_centres(n, L, L)
        origin = np.concatenate([(np.floor(centres).astype(np.int64) - args.patch // 2) % L,
                                 np.zeros((n, 1), np.int64)], axis=1)
        lattice = L * L * SITE_BYTES / 1e6
        orders = (("bands", cell_order.spatial_order(origin, L, L)), ("Z-order", z_order(origin, L, L)))
        nodes = n * args.patch ** 2
        engine = sum(requested_bytes(n, args.patch, L)) / nodes
        for g in args.group:
            for name, order in orders:
                union, box = group_footprints(origin, order, L, args.patch, g)
                p50, p90 = np.percentile(box, [50, 90])
                u = union.mean() / (g * args.patch ** 2)
                grouped = sum(requested_bytes(n, args.patch, L, u)) / nodes
                print(f"N={n:>7} L={L:>5} g={g:>2} {name:8s}: {u:4.2f} lattice accesses per node; tile of {p50:6.0f} "
                      f"sites (median), {p90:6.0f} (90 %), {box.max():6.0f} (max), {p90 * 16 / 1024:5.1f} KB of float4 "
                      f"sums at 90 %; L2 bytes per node a Heun step {grouped:5.1f} (engine {engine:5.1f}): "
                      f"{engine / grouped:4.2f} x less")
        if args.group:
            continue
        for resident in args.resident:
            if resident > n:
                continue
            for name, order in (("seeded", np.arange(n)), *orders):
                ws, cover = working_sets(origin, order, L, args.patch, resident)
                print(f"N={n:>7} L={L:>5} ({'random' if random else 'triangular'}) resident={resident:>5} "
                      f"{name:8s}: {ws.mean():7.1f} MB touched at once (max {ws.max():6.1f}) of {lattice:7.1f} MB, "
                      f"{cover.mean():5.2f} patches per touched site")


if __name__ == "__main__":
    main()
