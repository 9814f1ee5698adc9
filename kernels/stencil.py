"""Walking a cell's patch, and finite-difference stencils on it with phi taken as 0 outside the patch
(MODEL.md §3).

Patch kernels see flat arrays: node (r, c) of cell i is element i P^2 + r P + c of a patch buffer,
lattice site (y, x) element y Lx + x of a lattice field. One flat index per node serves every buffer
the node touches, so a kernel spends its instructions on the model, not on 3-d address arithmetic.
A lane walks its nodes j = lane, lane + block, ... keeping (r, c) by additions (``next_node``), and a
stencil's neighbours are read branch-free (a neighbour off the patch is read where it lies in memory, in the
next row or cell or in the buffer's guard, and masked to 0), so the lanes of a warp never split between edge
and interior code.

The patch kernels' builds are specialised on P and the block width (``walk``): both reach these
functions as compile-time constants, so the compiler folds the divisions, strides, stencil offsets and
edge masks, and knows a lane's trip count.
"""

import functools

import warp as wp

from . import access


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
def ordered_cell_and_lane(order: wp.array(dtype=wp.int32), tid: int, block: int):
    """As ``cell_and_lane``, but block b serves cell order[b] (``warpcell.cell_order``: neighbours in space run
    side by side)."""
    b = tid // block
    return order[b], tid - b * block


@wp.func
def patch_node(j: int, P: int):
    """Row and column of the j-th node of a P x P patch (row-major)."""
    r = j // P
    return r, j - r * P


@wp.func
def next_node(r: int, c: int, dr: int, dc: int, P: int):
    """(r, c) advanced by a stride whose (row, column) is (dr, dc) = patch_node(stride, P), dc < P."""
    c = c + dc
    r = r + dr
    if c >= P:
        c = c - P
        r = r + 1
    return r, c


@wp.func
def lone_last(lane: int, nodes: int, block: int) -> int:
    """The node a lane's walk two nodes at a time (j, j + block for j = lane, lane + 2 block, ... below
    nodes - block) leaves over: its last, where it has an odd number of them; else -1."""
    count = (nodes - lane + block - 1) // block  # its nodes: lane, lane + block, ... below nodes (0 for lane >= nodes)
    if count % 2 == 1:
        return lane + (count - 1) * block
    return -1


def walk(P: int, block: int):
    """The constants of a P x P patch walked by ``block`` lanes: its node count and the (row, column) of
    a lane's stride, as ``patch_node(block, P)`` would compute them."""
    return P * P, *divmod(block, P)


@wp.func
def lattice_index(x0: int, y0: int, row0: int, r: int, c: int, Lx: int, Ly: int) -> int:
    """Flat index on the (stacked) lattice of node (r, c) of a patch with origin (x0, y0) in rows from row0."""
    return (row0 + wrap_once(y0 + r, Ly)) * Lx + wrap_once(x0 + c, Lx)


@wp.func
def patch_wraps(x0: int, y0: int, P: int, Lx: int, Ly: int) -> bool:
    """Whether the patch with origin (x0, y0) crosses the lattice's periodic edge. Only such a patch needs
    ``lattice_index``'s wrap; node (r, c) of any other lies at ``lattice_corner + r Lx + c``. The same for every lane
    of a block, so a walk can take the cheaper path without its lanes parting (scatter walks, where the wrap was a
    third of the instructions: docs/BENCHMARKS.md, session 19)."""
    return x0 + P > Lx or y0 + P > Ly


@wp.func
def lattice_corner(x0: int, y0: int, row0: int, Lx: int) -> int:
    """Flat lattice index of node (0, 0) of a patch with origin (x0, y0) in rows from row0."""
    return (row0 + y0) * Lx + x0


@functools.cache
def build(scalar, nine_point: bool):
    """The neighbourhood of a node and the stencils on it, 5-point (default) or 9-point isotropic."""
    load = access.build(scalar).load
    vec2 = wp.types.vector(length=2, dtype=scalar)
    width = 9 if nine_point else 5
    hood = wp.types.vector(length=width, dtype=scalar)  # centre, e, w, n, s (then ne, nw, se, sw); n = row + 1

    @wp.func
    def masked(phi: wp.array(dtype=scalar), k: int, offset: int, inside: bool) -> scalar:
        """phi[k + offset] where that node lies on the patch, else 0. Read either way, at an immediate offset from
        node k's address: a select of the index instead would give each neighbour an address of its own (43 more
        instructions per node and Heun step, session 19). So the patch buffers have P + 1 unused elements before
        and after (``warpcell.state.patch_buffer``) for the first and last cells' edge nodes."""
        return wp.where(inside, load(phi, k + offset), scalar(0.0))

    @wp.func
    def neighbourhood(phi: wp.array(dtype=scalar), k: int, r: int, c: int, P: int) -> hood:
        """The stencil's values around node k = (r, c) of a patch."""
        e = c < P - 1
        w = c > 0
        n = r < P - 1
        s = r > 0
        h = hood()
        h[0] = load(phi, k)
        h[1] = masked(phi, k, 1, e)
        h[2] = masked(phi, k, -1, w)
        h[3] = masked(phi, k, P, n)
        h[4] = masked(phi, k, -P, s)
        if wp.static(nine_point):
            h[5] = masked(phi, k, P + 1, n and e)
            h[6] = masked(phi, k, P - 1, n and w)
            h[7] = masked(phi, k, 1 - P, s and e)
            h[8] = masked(phi, k, -1 - P, s and w)
        return h

    @wp.func
    def laplacian(h: hood) -> scalar:
        cross = h[1] + h[2] + h[3] + h[4]
        if wp.static(nine_point):
            diag = h[5] + h[6] + h[7] + h[8]
            return (scalar(4.0) * cross + diag - scalar(20.0) * h[0]) / scalar(6.0)
        else:
            return cross - scalar(4.0) * h[0]

    @wp.func
    def gradient(h: hood) -> vec2:
        if wp.static(nine_point):
            gx = (scalar(4.0) * (h[1] - h[2]) + h[5] - h[6] + h[7] - h[8]) / scalar(12.0)
            gy = (scalar(4.0) * (h[3] - h[4]) + h[5] - h[7] + h[6] - h[8]) / scalar(12.0)
            return vec2(gx, gy)
        else:
            return vec2((h[1] - h[2]) * scalar(0.5), (h[3] - h[4]) * scalar(0.5))

    return neighbourhood, laplacian, gradient
