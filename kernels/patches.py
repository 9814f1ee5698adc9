"""Moving patches: circular-mean centre of mass and whole-node shifts after each full step (MODEL.md §3).

Every integrator sums the centre of mass and shifts the patch inside its last rate kernel
(``kernels/rates.py``), with the functions of ``build_centre``; the output path's centre (``centre_sums``)
uses the same ones, so both find a cell's centre by the same arithmetic. ``centre_sums`` takes P and the
block at run time (one build serves every patch side): it runs once per output, not in every evaluation
like the kernels built for one P (``stencil.walk``).
"""

import functools

import numpy as np
import warp as wp

from . import access
from .stencil import cell_and_lane, next_node, patch_node, wrap, wrap_once
from .terms import module_options


def trig_table(n: int, scalar, device):
    """(cos, sin) of 2 pi k / n for k < n, computed in float64 and rounded once to the scalar type; paired, so
    a node finds both at one address."""
    a = 2 * np.pi * np.arange(n) / n
    return wp.array(np.stack([np.cos(a), np.sin(a)], axis=1), dtype=wp.types.vector(length=2, dtype=scalar), device=device)


@functools.cache
def build_centre(scalar):
    """centre_terms: a node's contribution to the periodic-mean sums; recentre_cell: origin from the sums;
    shifted: a node of the moved patch."""
    memory = access.build(scalar)
    load, load2 = memory.load, memory.load2
    vec4 = wp.types.vector(length=4, dtype=scalar)
    vec2 = wp.types.vector(length=2, dtype=scalar)
    two_pi = wp.constant(scalar(6.283185307179586))

    @wp.func
    def centre_terms(p: scalar, x: int, y: int, trig_x: wp.array(dtype=vec2), trig_y: wp.array(dtype=vec2)) -> vec4:
        """p cos/sin(2 pi x / Lx) and p cos/sin(2 pi y / Ly) at patch node (x, y) (x < 2 Lx, y < 2 Ly), from
        tables of the lattice's angles (``trig_table``), so a node reads two entries, not four sin/cos."""
        cx = load2(trig_x, wrap_once(x, trig_x.shape[0]))
        cy = load2(trig_y, wrap_once(y, trig_y.shape[0]))
        return vec4(p * cx[0], p * cx[1], p * cy[0], p * cy[1])

    @wp.func
    def recentre_cell(scx: scalar, ssx: scalar, scy: scalar, ssy: scalar, x0: int, y0: int, Lx: int, Ly: int, half: int):
        """From the sums and the old origin (x0, y0): the new centre (cx, cy), its patch origin (ox, oy) and
        the whole-node shift (dx, dy) that takes the patch there. Pure, so every lane of a block may call it."""
        cx = wp.atan2(ssx, scx) * scalar(Lx) / two_pi
        cy = wp.atan2(ssy, scy) * scalar(Ly) / two_pi
        if cx < scalar(0.0):
            cx = cx + scalar(Lx)
        if cy < scalar(0.0):
            cy = cy + scalar(Ly)
        ox = wrap(int(wp.floor(cx + scalar(0.5))) - half, Lx)
        oy = wrap(int(wp.floor(cy + scalar(0.5))) - half, Ly)
        dx = wrap(ox - x0, Lx)
        dy = wrap(oy - y0, Ly)
        if dx > Lx // 2:
            dx = dx - Lx
        if dy > Ly // 2:
            dy = dy - Ly
        return cx, cy, ox, oy, dx, dy

    @wp.func
    def shifted(src: wp.array(dtype=scalar), base: int, r: int, c: int, dx: int, dy: int, P: int) -> scalar:
        """Node (r, c) of the patch at ``base`` moved by (dx, dy): src[r + dy, c + dx], 0 where that lies off it."""
        rs = r + dy
        cs = c + dx
        if rs >= 0 and rs < P and cs >= 0 and cs < P:
            return load(src, base + rs * P + cs)
        return scalar(0.0)

    return centre_terms, recentre_cell, shifted


@functools.cache
def build(scalar):
    """centre_sums: the output path's centre-of-mass sums of every cell."""
    centre_terms, _, _ = build_centre(scalar)
    vec4 = wp.types.vector(length=4, dtype=scalar)
    vec2 = wp.types.vector(length=2, dtype=scalar)

    @wp.kernel(module="unique", module_options=module_options())
    def centre_sums(
        phi: wp.array(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        P: int,
        trig_x: wp.array(dtype=vec2),
        trig_y: wp.array(dtype=vec2),
        block: int,
        sums: wp.array2d(dtype=scalar),
    ):
        """Per cell: sum phi cos/sin(2 pi x / Lx) and cos/sin(2 pi y / Ly), for the periodic mean (one block per cell)."""
        i, lane = cell_and_lane(wp.tid(), block)
        x0 = origin[i, 0]
        y0 = origin[i, 1]
        r, c = patch_node(lane, P)
        dr, dc = patch_node(block, P)
        base = i * P * P
        s = vec4()
        for j in range(lane, P * P, block):
            s += centre_terms(phi[base + j], x0 + c, y0 + r, trig_x, trig_y)
            r, c = next_node(r, c, dr, dc, P)
        t = wp.tile_sum(wp.tile(s, preserve_type=True))[0]
        if lane == 0:
            for k in range(4):
                sums[i, k] = t[k]

    return centre_sums
