"""Which cell each block of the forces and rate kernels serves: cells in bands one cell spacing high, walked
left to right and back (boustrophedon), so that the blocks a GPU runs side by side gather and scatter the
lattice sums of one compact strip of the lattice.

In the order they were seeded (at random), the ~10³ blocks resident at once touch patches spread over the
whole lattice: at 14 336 cells, 528 resident blocks touch ~74 MB of lattice sums, more than an H100's 50 MB L2;
in space order they cover one compact region, ~11 MB, whatever the scene's size (``scripts/cell_locality.py``,
a model). Measured on an H100 at 14 336 random cells, along a Z-order curve: L2 hit rate 39-43 % -> 76-83 %,
502 -> 822 steps/s (docs/BENCHMARKS.md, session 12). Bands beat that curve on an H200 (session 14, two rounds
each): +2.5 % at 14 336 cells and +1.3 % at 114 688 with 256 lanes, +3.8 % at 14 336 with 128 (one round).
The order changes only which block computes which cell, never what is computed; sums over cells that meet
at a site are reduced in another order, so results change by rounding, as they do between any two runs
of the GPU's (non-deterministic) float atomic reductions; deterministic mode's fixed-point sums do not change.
"""

from __future__ import annotations

import math

import numpy as np


def spatial_order(origin: np.ndarray, Lx: int, rows: int) -> np.ndarray:
    """The cells (patch origins (x0, y0, row0) on the stacked lattice of ``rows`` rows, replicas one above
    the other) in bands about one cell spacing high, each walked the other way from the last, as int32
    indices."""
    origin = np.asarray(origin)
    spacing = math.sqrt(Lx * rows / len(origin))
    band = np.floor((origin[:, 1] + origin[:, 2]) / spacing).astype(np.int64)
    x = np.where(band % 2 == 0, origin[:, 0], -origin[:, 0])
    return np.lexsort((x, band)).astype(np.int32)
