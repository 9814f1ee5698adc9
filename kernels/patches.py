"""Moving patches: circular-mean centre of mass and whole-node shifts after each full step (MODEL.md §3)."""

import functools

import warp as wp

from .stencil import cell_and_lane, patch_node, wrap, wrap_once


@functools.cache
def build(scalar):
    @wp.kernel(module="unique")
    def centre_sums(
        phi: wp.array3d(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        Lx: int,
        Ly: int,
        block: int,
        sums: wp.array2d(dtype=scalar),
    ):
        """Per cell: sum phi cos/sin(2 pi x / Lx) and cos/sin(2 pi y / Ly), for the periodic mean (one block per cell)."""
        i, lane = cell_and_lane(wp.tid(), block)
        P = phi.shape[1]
        two_pi = scalar(6.283185307179586)
        scx = scalar(0.0)
        ssx = scalar(0.0)
        scy = scalar(0.0)
        ssy = scalar(0.0)
        for j in range(lane, P * P, block):
            r, c = patch_node(j, P)
            p = phi[i, r, c]
            ax = two_pi * scalar(wrap_once(origin[i, 0] + c, Lx)) / scalar(Lx)
            ay = two_pi * scalar(wrap_once(origin[i, 1] + r, Ly)) / scalar(Ly)
            scx += p * wp.cos(ax)
            ssx += p * wp.sin(ax)
            scy += p * wp.cos(ay)
            ssy += p * wp.sin(ay)
        t0 = wp.tile_sum(wp.tile(scx))
        t1 = wp.tile_sum(wp.tile(ssx))
        t2 = wp.tile_sum(wp.tile(scy))
        t3 = wp.tile_sum(wp.tile(ssy))
        if lane == 0:
            sums[i, 0] = t0[0]
            sums[i, 1] = t1[0]
            sums[i, 2] = t2[0]
            sums[i, 3] = t3[0]

    @wp.kernel(module="unique")
    def recentre(
        sums: wp.array2d(dtype=scalar),
        Lx: int,
        Ly: int,
        half: int,
        origin: wp.array2d(dtype=wp.int32),
        shift: wp.array2d(dtype=wp.int32),
        centre: wp.array2d(dtype=scalar),
    ):
        """New centre, nearest node, patch origin and the whole-node shift that takes the patch there."""
        i = wp.tid()
        two_pi = scalar(6.283185307179586)
        cx = wp.atan2(sums[i, 1], sums[i, 0]) * scalar(Lx) / two_pi
        cy = wp.atan2(sums[i, 3], sums[i, 2]) * scalar(Ly) / two_pi
        if cx < scalar(0.0):
            cx = cx + scalar(Lx)
        if cy < scalar(0.0):
            cy = cy + scalar(Ly)
        centre[i, 0] = cx
        centre[i, 1] = cy
        ox = wrap(int(wp.floor(cx + scalar(0.5))) - half, Lx)
        oy = wrap(int(wp.floor(cy + scalar(0.5))) - half, Ly)
        dx = wrap(ox - origin[i, 0], Lx)
        dy = wrap(oy - origin[i, 1], Ly)
        if dx > Lx // 2:
            dx = dx - Lx
        if dy > Ly // 2:
            dy = dy - Ly
        shift[i, 0] = dx
        shift[i, 1] = dy
        origin[i, 0] = ox
        origin[i, 1] = oy

    @wp.kernel(module="unique")
    def shift_patches(
        src: wp.array3d(dtype=scalar),
        shift: wp.array2d(dtype=wp.int32),
        nloop: int,
        dst: wp.array3d(dtype=scalar),
    ):
        """dst[r, c] = src[r + dy, c + dx]; nodes entering the patch start at 0."""
        i, r, t = wp.tid()
        P = src.shape[1]
        rs = r + shift[i, 1]
        for k in range(nloop):
            c = t * nloop + k
            cs = c + shift[i, 0]
            v = scalar(0.0)
            if rs >= 0 and rs < P and cs >= 0 and cs < P:
                v = src[i, rs, cs]
            dst[i, r, c] = v

    return centre_sums, recentre, shift_patches
