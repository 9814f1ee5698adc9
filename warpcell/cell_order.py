"""Which cell each block of the forces and rate kernels serves: cells in the order of a Z-order (Morton) curve
through their patches, so that the blocks a GPU runs side by side gather and scatter the lattice sums of one
compact region of the lattice.

In the order they were seeded (at random), the ~10³ blocks resident at once touch patches spread over the
whole lattice: at 14 336 cells, 528 resident blocks touch ~74 MB of lattice sums, more than an H100's 50 MB L2;
along the curve they cover one compact region, ~11 MB, whatever the scene's size (``scripts/cell_locality.py``,
a model). Measured on an H100 at 14 336 random cells: L2 hit rate 39-43 % -> 76-83 %, 502 -> 822 steps/s
(docs/BENCHMARKS.md, session 12).
The order changes only which block computes which cell, never what is computed; sums over cells that meet
at a site are reduced in another order, so results change by rounding, as they do between any two runs
of the GPU's (non-deterministic) atomic reductions.
"""

from __future__ import annotations

import math

import numpy as np


def spatial_order(origin: np.ndarray, Lx: int, rows: int) -> np.ndarray:
    """The cells (patch origins (x0, y0, row0) on the stacked lattice of ``rows`` rows, replicas one above
    the other) along a Z-order curve over squares of about one cell spacing, as int32 indices."""
    origin = np.asarray(origin)
    spacing = math.sqrt(Lx * rows / len(origin))
    x = np.floor(origin[:, 0] / spacing).astype(np.uint64)
    y = np.floor((origin[:, 1] + origin[:, 2]) / spacing).astype(np.uint64)
    code = np.zeros(len(origin), dtype=np.uint64)
    for bit in range(32):
        one = np.uint64(1)
        code |= ((x >> np.uint64(bit)) & one) << np.uint64(2 * bit)
        code |= ((y >> np.uint64(bit)) & one) << np.uint64(2 * bit + 1)
    return np.argsort(code, kind="stable").astype(np.int32)
