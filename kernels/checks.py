"""Per-cell health diagnostics for the runtime stability checks (MODEL.md §6).

One block per cell, like the other patch kernels (``kernels/tissue.py``): a check runs every few steps
and must not cost more than a step's kernels (one thread walking a whole patch did, on the GPU)."""

import functools

import warp as wp

from .stencil import cell_and_lane, next_node, patch_node
from .terms import module_options


@functools.cache
def build(scalar):
    vec2 = wp.types.vector(length=2, dtype=scalar)

    @wp.kernel(module="unique", module_options=module_options())
    def cell_health(
        phi: wp.array(dtype=scalar),
        theta: wp.array(dtype=scalar),
        P: int,
        block: int,
        out: wp.array2d(dtype=scalar),
    ):
        """Per cell: [non-finite count, min phi, max phi, max |phi| on the patch edge, sum phi^2]."""
        i, lane = cell_and_lane(wp.tid(), block)
        bad = scalar(0.0)
        lo = scalar(1.0e30)
        hi = scalar(-1.0e30)
        edge = scalar(0.0)
        a = scalar(0.0)
        r, c = patch_node(lane, P)
        dr, dc = patch_node(block, P)
        for j in range(lane, P * P, block):
            p = phi[i * P * P + j]
            if not wp.isfinite(p):
                bad = bad + scalar(1.0)
            else:
                lo = wp.min(lo, p)
                hi = wp.max(hi, p)
                a += p * p
                if r == 0 or c == 0 or r == P - 1 or c == P - 1:
                    edge = wp.max(edge, wp.abs(p))
            r, c = next_node(r, c, dr, dc, P)
        sums = wp.tile_sum(wp.tile(vec2(bad, a), preserve_type=True))[0]
        low = wp.tile_min(wp.tile(lo))[0]
        high = wp.tile_max(wp.tile(hi))[0]
        rim = wp.tile_max(wp.tile(edge))[0]
        if lane == 0:
            if not wp.isfinite(theta[i]):
                sums[0] = sums[0] + scalar(1.0)
            out[i, 0] = sums[0]
            out[i, 1] = low
            out[i, 2] = high
            out[i, 3] = rim
            out[i, 4] = sums[1]

    return cell_health
