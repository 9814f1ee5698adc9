"""Finite-difference stencils on a cell's patch, with phi taken as 0 outside the patch (MODEL.md §3)."""

import functools

import warp as wp


@wp.func
def wrap_once(x: int, n: int) -> int:
    """Periodic index for 0 <= x < 2n (patch origin in [0, n) plus a patch offset < n)."""
    if x >= n:
        return x - n
    return x


@wp.func
def wrap(x: int, n: int) -> int:
    """Periodic index for any x (``%`` is C-style in Warp)."""
    r = x % n
    if r < 0:
        r = r + n
    return r


@wp.func
def cell_and_lane(tid: int, block: int):
    """Block-per-cell launches (``dim = N * block``): the cell this thread serves and its lane in the block."""
    i = tid // block
    return i, tid - i * block


@wp.func
def lattice_site(origin: wp.array2d(dtype=wp.int32), i: int, r: int, c: int, Lx: int, Ly: int):
    """Row and column on the (stacked) lattice of node (r, c) of cell i's patch: origin (x0, y0, row0)."""
    return origin[i, 2] + wrap_once(origin[i, 1] + r, Ly), wrap_once(origin[i, 0] + c, Lx)


@wp.func
def patch_node(j: int, P: int):
    """Row and column of the j-th node of a P x P patch (row-major): lanes stride over j."""
    r = j // P
    return r, j - r * P


@functools.cache
def build(scalar, nine_point: bool):
    """Patch accessors and stencils for one scalar type; 5-point (default) or 9-point isotropic."""
    vec2 = wp.types.vector(length=2, dtype=scalar)

    @wp.func
    def value(phi: wp.array3d(dtype=scalar), i: int, r: int, c: int) -> scalar:
        P = phi.shape[1]
        if r < 0 or r >= P or c < 0 or c >= P:
            return scalar(0.0)
        return phi[i, r, c]

    @wp.func
    def laplacian(phi: wp.array3d(dtype=scalar), i: int, r: int, c: int) -> scalar:
        centre = value(phi, i, r, c)
        cross = value(phi, i, r, c + 1) + value(phi, i, r, c - 1) + value(phi, i, r + 1, c) + value(phi, i, r - 1, c)
        if wp.static(nine_point):
            diag = (
                value(phi, i, r + 1, c + 1)
                + value(phi, i, r + 1, c - 1)
                + value(phi, i, r - 1, c + 1)
                + value(phi, i, r - 1, c - 1)
            )
            return (scalar(4.0) * cross + diag - scalar(20.0) * centre) / scalar(6.0)
        else:
            return cross - scalar(4.0) * centre

    @wp.func
    def gradient(phi: wp.array3d(dtype=scalar), i: int, r: int, c: int) -> vec2:
        gx = (value(phi, i, r, c + 1) - value(phi, i, r, c - 1)) * scalar(0.5)
        gy = (value(phi, i, r + 1, c) - value(phi, i, r - 1, c)) * scalar(0.5)
        if wp.static(nine_point):
            gx = (
                scalar(4.0) * (value(phi, i, r, c + 1) - value(phi, i, r, c - 1))
                + value(phi, i, r + 1, c + 1)
                - value(phi, i, r + 1, c - 1)
                + value(phi, i, r - 1, c + 1)
                - value(phi, i, r - 1, c - 1)
            ) / scalar(12.0)
            gy = (
                scalar(4.0) * (value(phi, i, r + 1, c) - value(phi, i, r - 1, c))
                + value(phi, i, r + 1, c + 1)
                - value(phi, i, r - 1, c + 1)
                + value(phi, i, r + 1, c - 1)
                - value(phi, i, r - 1, c - 1)
            ) / scalar(12.0)
        return vec2(gx, gy)

    return value, laplacian, gradient, vec2
