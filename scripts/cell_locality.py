"""The lattice a GPU's resident blocks touch at once, with cells served as seeded, in bands (``warpcell.cell_order``)
or along a Z-order curve (a trial order, ``bench.py --order curve``): for each run of ``resident``
consecutive blocks, the distinct lattice sites under their patches, in MB of the lattice fields a Heun evaluation
reads and writes per site, against the card's L2; and how many of those blocks' patches cover a touched site on
average (the blocks that add into one site at the same time).

    python scripts/cell_locality.py --cells 896 14336 114688 --resident 528 1056

A model, not a measurement: it assumes the blocks run in launch order, ``resident`` at a time (128 lanes:
8 blocks per SM, 1 056 on 132 SMs; 256 lanes: 528), and counts only the lattice sums, not the patches.
"""

from __future__ import annotations

import argparse

import numpy as np

from bench import PAPER, RANDOM_MAX, paper_side, z_order  # the scenes bench.py runs, its patch, and its trial order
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="*", default=[896, 14336, 114688])
    ap.add_argument("--resident", type=int, nargs="*", default=[528, 1056])
    ap.add_argument("--patch", type=int, default=PAPER["patch"], help="default: the paper preset's")
    args = ap.parse_args(argv)
    for n in args.cells:
        L = paper_side(n)
        random = n <= RANDOM_MAX
        centres = initial.random_centres(n, L, L, seed=1) if random else initial.triangular_centres(n, L, L)
        origin = np.concatenate([(np.floor(centres).astype(np.int64) - args.patch // 2) % L,
                                 np.zeros((n, 1), np.int64)], axis=1)
        lattice = L * L * SITE_BYTES / 1e6
        for resident in args.resident:
            if resident > n:
                continue
            for name, order in (("seeded", np.arange(n)), ("bands", cell_order.spatial_order(origin, L, L)),
                                ("Z-order", z_order(origin, L, L))):
                ws, cover = working_sets(origin, order, L, args.patch, resident)
                print(f"N={n:>7} L={L:>5} ({'random' if random else 'triangular'}) resident={resident:>5} "
                      f"{name:8s}: {ws.mean():7.1f} MB touched at once (max {ws.max():6.1f}) of {lattice:7.1f} MB, "
                      f"{cover.mean():5.2f} patches per touched site")


if __name__ == "__main__":
    main()
