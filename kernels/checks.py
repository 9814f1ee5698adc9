"""Per-cell health diagnostics for the runtime stability checks (MODEL.md §6)."""

import functools

import warp as wp

from .terms import module_options


@functools.cache
def build(scalar):
    @wp.kernel(module="unique", module_options=module_options())
    def cell_health(
        phi: wp.array3d(dtype=scalar),
        theta: wp.array(dtype=scalar),
        out: wp.array2d(dtype=scalar),
    ):
        """Per cell: [non-finite count, min phi, max phi, max |phi| on the patch edge, sum phi^2]."""
        i = wp.tid()
        P = phi.shape[1]
        bad = scalar(0.0)
        lo = scalar(1.0e30)
        hi = scalar(-1.0e30)
        edge = scalar(0.0)
        a = scalar(0.0)
        if not wp.isfinite(theta[i]):
            bad = bad + scalar(1.0)
        for r in range(P):
            for c in range(P):
                p = phi[i, r, c]
                if not wp.isfinite(p):
                    bad = bad + scalar(1.0)
                else:
                    lo = wp.min(lo, p)
                    hi = wp.max(hi, p)
                    a += p * p
                    if r == 0 or c == 0 or r == P - 1 or c == P - 1:
                        edge = wp.max(edge, wp.abs(p))
        out[i, 0] = bad
        out[i, 1] = lo
        out[i, 2] = hi
        out[i, 3] = edge
        out[i, 4] = a

    return cell_health
