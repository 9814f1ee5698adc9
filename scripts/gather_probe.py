"""Would a data flow that works site by site beat the engine's per-cell one? One state, both ways, checked and timed.

Issue 7's ≥ 50 % of the roofline needs about half of the L2's work per patch node (docs/BENCHMARKS.md, "The L2
ceiling"), and much of that work is the lattice: each site lies under ≈ 11-13 patches, and every patch node of an
evaluation reads its site's tissue sums and reduces into it (``red.global.add.v4``). Option (b) of the issue's note
turns this around. The lattice is cut into tiles; each tile lists the cells whose patch covers any of its sites
(``list_cells`` appends, ``sort_lists`` orders each list, so sums come out the same on every run), and each entry
gets a record of where the tile lies on that cell's patch (``entry_records``); one thread per site then walks its
tile's records. Per-cell integrals are written per entry into shared memory (Warp puts a block barrier after each
such store) and summed over the tile once. Three kernels of that data flow, each beside the engine's kernel for the same work:

- *tissue sums*: the engine's ``tissue_sums`` (``kernels/tissue.py``: one block per cell, each node adding into its
  site, on a zeroed lattice) against ``gather_sums`` (each site sums its cells' nodes and stores once: no atomics,
  nothing to clear);
- *forces and alignment torques*: the engine's ``force_and_torque`` without the tissue velocity (as at J = 0; it
  reads the sums from the lattice) against ``site_forces``, which needs no lattice array at all: each site first
  sums its cells' nodes, then adds each cell's terms, reduced over the tile into the cell's force;
- *an evaluation ending in Heun's predictor*: the engine's forces (with the tissue velocity's scatter) and rate
  kernel (phi*, omega, the new areas, and the scatter of phi*'s sums for the next evaluation) against
  ``site_forces`` then ``site_predict``, which gathers each site's sum phi^2 and tissue velocity v = sum phi_j F_j /
  xi from its cells and scatters nothing: the next evaluation gathers its own sums.

It checks the site-by-site results against the engine's (float rounding apart) and prints each kernel's GPU time,
the time of one read of the patches at the copy bandwidth, and the list lengths: a site's thread walks every cell of
its tile's list, also those whose patch misses the site.

    python scripts/gather_probe.py --device cuda --cells 14336 [--patch 49] [--repeats 20]
    python scripts/gather_probe.py --instructions --tiles 32x2     # their machine code's loops, no GPU needed
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import math
import statistics
import sys
import time
import types

import numpy as np
import warp as wp

wp.config.log_level = 30

import warpcell  # noqa: E402
from warpcell.kernels import access, forces, free_energy, stencil  # noqa: E402
from warpcell.kernels.rates import Update  # noqa: E402
from warpcell.kernels.terms import Terms  # noqa: E402
from warpcell.state import patch_buffer  # noqa: E402

TILES = {"cuda": (32, 2), "cpu": (1, 1)}  # sites of a tile (x, y): on CUDA one warp reads a row of each listed patch,
# coalesced; a Warp CPU launch runs its threads one by one, with no block to reduce over, so there a tile is a site
CAPACITY = 48  # cells a tile may list (default): at the paper's density and P = 49 a 32 x 2 tile lists 22.4, at most 35
# at 14 336 cells; the shared-memory partials are CAPACITY x sites (37 KB of vec3 for 32 x 2)

vec2 = wp.vec2f
vec3 = wp.vec3f
vec4 = wp.vec4f
vec4i = wp.types.vector(length=4, dtype=wp.int32)


@wp.func_native("return a.data[k];")
def load_record(a: wp.array(dtype=vec4i), k: int) -> vec4i: ...


@wp.func_native("return a.data[k];")
def load_info(a: wp.array(dtype=vec4), k: int) -> vec4: ...


@functools.cache
def build(P: int, tile_x: int, tile_y: int, capacity: int):
    """The probe's kernels for patch side P, tiles of tile_x x tile_y sites and lists of ``capacity`` cells (compile-
    time constants, as in the engine's patch kernels: the shared-memory partials are capacity x sites)."""
    sites = tile_x * tile_y
    derivative, _ = free_energy.build(wp.float32, Terms())  # every term on, as in the paper's scene
    neighbourhood, laplacian, gradient = stencil.build(wp.float32, False)  # the engine's 5-point stencil
    memory = access.build(wp.float32)
    load, store = memory.load, memory.store  # contiguous flat patch buffers, as the engine indexes them

    @wp.func
    def tile_span(start: int, L: int, offset: int, T: int, part: int):
        """The tiles (of T sites, counted from the stacked lattice's row 0 for y) that hold the part-th (0 or 1) of
        the at most two runs of 0..L a patch row from ``start`` covers, as a range [first, last + 1); the second run
        stops before the first's tiles, so a tile holding both (a lattice of fewer than two tiles) is listed once."""
        first = (offset + start) // T
        last = (offset + wp.min(start + P, L) - 1) // T
        if part == 1:
            last = wp.min((offset + start + P - L - 1) // T, first - 1)
            first = offset // T
            if start + P <= L:
                last = first - 1  # no second run: the patch does not wrap
        return first, last + 1

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def list_cells(origin: wp.array2d(dtype=wp.int32), theta: wp.array(dtype=wp.float32),
                   coefficients: wp.array2d(dtype=wp.float32), Lx: int, Ly: int, tiles_x: int,
                   count: wp.array(dtype=wp.int32), cells: wp.array2d(dtype=wp.int32), cell_info: wp.array(dtype=vec4)):
        """Cell j appends itself to every tile its patch touches, and stores (cos 2 theta, sin 2 theta, zeta, 0),
        which the walks read in one load."""
        j = wp.tid()
        x0 = origin[j, 0]
        y0 = origin[j, 1]
        row0 = origin[j, 2]
        cell_info[j] = vec4(wp.cos(2.0 * theta[j]), wp.sin(2.0 * theta[j]), coefficients[j, 0], 0.0)
        for part_y in range(2):
            ty0, ty1 = tile_span(y0, Ly, row0, tile_y, part_y)
            for ty in range(ty0, ty1):
                for part_x in range(2):
                    tx0, tx1 = tile_span(x0, Lx, 0, tile_x, part_x)
                    for tx in range(tx0, tx1):
                        t = ty * tiles_x + tx
                        slot = wp.atomic_add(count, t, 1)
                        if slot < capacity:
                            cells[t, slot] = j

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def sort_lists(count: wp.array(dtype=wp.int32), cells: wp.array2d(dtype=wp.int32)):
        """Each tile's list in increasing cell order (insertion sort, ~22 entries): the appends' order varies."""
        t = wp.tid()
        n = wp.min(count[t], capacity)
        for a in range(1, n):
            v = cells[t, a]
            b = a - 1
            while b >= 0 and cells[t, b] > v:
                cells[t, b + 1] = cells[t, b]
                b -= 1
            cells[t, b + 1] = v

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def entry_records(origin: wp.array2d(dtype=wp.int32), count: wp.array(dtype=wp.int32),
                      cells: wp.array2d(dtype=wp.int32), Lx: int, Ly: int, tiles_x: int,
                      records: wp.array(dtype=vec4i)):
        """Per tile and list entry, once per list: (cell j, flat index of the node of j under the tile's first site,
        that node's column and row (either may be off the patch: negative or >= P)). A site (lx, ly) of the tile
        then finds its node with one add and two unsigned compares (``covers``). The patch's wrap is folded in
        here: a tile left of (below) the patch's origin by a whole tile sees it through the periodic edge, and no
        tile sees both runs of one patch (``Gather`` asks Lx >= P + tile_x, Ly >= P + tile_y)."""
        t = wp.tid()
        X = (t % tiles_x) * tile_x
        Y = (t // tiles_x) * tile_y
        for m in range(wp.min(count[t], capacity)):
            j = cells[t, m]
            dx = X - origin[j, 0]
            if dx <= -tile_x:
                dx += Lx
            dy = Y - origin[j, 2] - origin[j, 1]
            if dy <= -tile_y:
                dy += Ly
            records[t * capacity + m] = vec4i(j, j * (P * P) + dy * P + dx, dx, dy)

    @wp.func
    def site_of(tid: int, tiles_x: int):
        """Thread tid's tile, its site (lx, ly) in the tile, and the site (X, Y) on the stacked lattice."""
        t = tid // sites
        local = tid - t * sites
        ly = local // tile_x
        lx = local - ly * tile_x
        return t, lx, ly, (t % tiles_x) * tile_x + lx, (t // tiles_x) * tile_y + ly

    @wp.func
    def covers(rec: vec4i, lx: int, ly: int) -> bool:
        """Whether the record's patch has a node under site (lx, ly) of the tile."""
        return wp.uint32(rec[2] + lx) < wp.uint32(P) and wp.uint32(rec[3] + ly) < wp.uint32(P)

    @wp.func
    def site_sums(phi: wp.array(dtype=wp.float32), records: wp.array(dtype=vec4i), cell_info: wp.array(dtype=vec4),
                  first: int, n: int, lx: int, ly: int) -> vec4:
        """(sum phi^2, sum phi^4, Qxx, Qxy) at site (lx, ly) of a tile from its list's records[first:first + n]."""
        acc = vec4()
        for m in range(n):
            rec = load_record(records, first + m)
            if covers(rec, lx, ly):
                p = load(phi, rec[1] + ly * P + lx)
                q = load_info(cell_info, rec[0])
                p2 = p * p
                acc += vec4(p2, p2 * p2, p * q[0], p * q[1])
        return acc

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def gather_sums(phi: wp.array(dtype=wp.float32), records: wp.array(dtype=vec4i), cell_info: wp.array(dtype=vec4),
                    count: wp.array(dtype=wp.int32), Lx: int, rows: int, tiles_x: int, sums: wp.array(dtype=vec4)):
        """The tissue sums of one site, stored once."""
        t, lx, ly, X, Y = site_of(wp.tid(), tiles_x)
        if X < Lx and Y < rows:
            sums[Y * Lx + X] = site_sums(phi, records, cell_info, t * capacity, wp.min(count[t], capacity), lx, ly)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def site_forces(phi: wp.array(dtype=wp.float32), records: wp.array(dtype=vec4i), cell_info: wp.array(dtype=vec4),
                    count: wp.array(dtype=wp.int32), Lx: int, rows: int, tiles_x: int, rep_coef: float,
                    force: wp.array(dtype=vec3)):
        """The engine's force and alignment torque (``kernels/forces.py``: P grad phi_j + zeta Q . grad phi_j and
        phi_j Q_j ^ Q), site by site: the site's tissue sums from its tile's cells, then each listed cell's terms at
        the site into a shared-memory row per entry, summed over the tile's sites at the end and added into
        force[j] = (Fx, Fy, lambda tau). No lattice array, and one reduction over the tile for all entries."""
        t, lx, ly, X, Y = site_of(wp.tid(), tiles_x)
        local = ly * tile_x + lx
        on = X < Lx and Y < rows  # a site past the lattice's edge still takes part in the tile's reduction
        first = t * capacity
        n = wp.min(count[t], capacity)
        q = vec4()
        if on:
            q = site_sums(phi, records, cell_info, first, n, lx, ly)
        pv = rep_coef * (q[0] * q[0] - q[1])
        partial = wp.tile_zeros(shape=(capacity, sites), dtype=vec3, storage="shared")
        for m in range(n):
            rec = load_record(records, first + m)
            f = vec3()
            if on and covers(rec, lx, ly):
                k = rec[1] + ly * P + lx
                hood = neighbourhood(phi, k, rec[3] + ly, rec[2] + lx, P)
                g = gradient(hood)
                info = load_info(cell_info, rec[0])
                zeta = info[2]
                f = vec3(pv * g[0] + zeta * (q[2] * g[0] + q[3] * g[1]), pv * g[1] + zeta * (q[3] * g[0] - q[2] * g[1]),
                         hood[0] * (info[0] * q[3] - info[1] * q[2]))
            partial[m, local] = f  # by every thread: Warp follows a shared tile's store with a block barrier
        total = wp.tile_sum(partial, axis=1)
        for m in range(local, n, sites):
            wp.atomic_add(force, load_record(records, first + m)[0], total[m])

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def site_predict(phi: wp.array(dtype=wp.float32), records: wp.array(dtype=vec4i), count: wp.array(dtype=wp.int32),
                     coefficients: wp.array2d(dtype=wp.float32), area: wp.array(dtype=wp.float32),
                     force: wp.array2d(dtype=wp.float32), Lx: int, rows: int, tiles_x: int, area_coef: float,
                     inv_A0: float, rep_coef: float, inv_xi: float, h: float, out_phi: wp.array(dtype=wp.float32),
                     omega_area: wp.array(dtype=vec2)):
        """Heun's predictor as the engine's rate kernel makes it (``kernels/rates.py``, ``Update.PREDICT``: phi* =
        phi + h (-dF/dphi - u . grad phi) at every node, omega_i = sum v ^ grad phi_i, and the new area), site by
        site: the site's sum phi^2 and tissue velocity v = sum phi_j F_j / xi from its tile's cells, then each cell's
        node; omega and the new area summed over the tile as in ``site_forces``, into omega_area[j] (zeroed). No
        lattice array: the next evaluation's sums come from its own walk, so nothing is scattered here."""
        t, lx, ly, X, Y = site_of(wp.tid(), tiles_x)
        local = ly * tile_x + lx
        on = X < Lx and Y < rows
        first = t * capacity
        n = wp.min(count[t], capacity)
        s2 = float(0.0)
        v = vec2()
        if on:
            for m in range(n):
                rec = load_record(records, first + m)
                if covers(rec, lx, ly):
                    p = load(phi, rec[1] + ly * P + lx)
                    s2 += p * p
                    v += p * inv_xi * vec2(force[rec[0], 0], force[rec[0], 1])
        partial = wp.tile_zeros(shape=(capacity, sites), dtype=vec2, storage="shared")
        for m in range(n):
            rec = load_record(records, first + m)
            res = vec2()
            if on and covers(rec, lx, ly):
                j = rec[0]
                k = rec[1] + ly * P + lx
                hood = neighbourhood(phi, k, rec[3] + ly, rec[2] + lx, P)
                g = gradient(hood)
                area_term = area_coef * (1.0 - area[j] * inv_A0)
                d = -derivative(hood[0], laplacian(hood), s2, coefficients[j, 3], coefficients[j, 4], area_term,
                                rep_coef)
                d = d - inv_xi * (force[j, 0] * g[0] + force[j, 1] * g[1])
                new = hood[0] + h * d
                store(out_phi, k, new)
                res = vec2(v[0] * g[1] - v[1] * g[0], new * new)
            partial[m, local] = res  # by every thread (the store's block barrier)
        total = wp.tile_sum(partial, axis=1)
        for m in range(local, n, sites):
            wp.atomic_add(omega_area, load_record(records, first + m)[0], total[m])

    return types.SimpleNamespace(list_cells=list_cells, sort_lists=sort_lists, entry_records=entry_records,
                                 gather_sums=gather_sums, site_forces=site_forces, site_predict=site_predict)


class Gather:
    """The tiles' lists and the site-by-site kernels for one lattice, cell count and patch side."""

    def __init__(self, N: int, P: int, Lx: int, Ly: int, rows: int, device, capacity: int = CAPACITY, tile=None):
        """``tile``: (x, y) sites of a tile, default the device's (``TILES``)."""
        self.N, self.P, self.Lx, self.Ly, self.rows, self.device = N, P, Lx, Ly, rows, device
        self.tile = tuple(tile or TILES["cpu" if device.is_cpu else "cuda"])
        tx, ty = self.tile
        if Lx < P + tx or Ly < P + ty or Ly % ty:
            raise ValueError(f"tiles of {tx} x {ty} sites need Lx >= P + {tx}, Ly >= P + {ty} and Ly a multiple of "
                             f"{ty} (lattice {Lx} x {Ly}, P = {P}): choose a smaller tile")
        self.tiles_x = -(-Lx // tx)
        self.tiles = self.tiles_x * (rows // ty)
        self.count = wp.zeros(self.tiles, dtype=wp.int32, device=device)
        self.capacity = capacity
        self.cells = wp.zeros((self.tiles, capacity), dtype=wp.int32, device=device)
        self.records = wp.zeros(self.tiles * capacity, dtype=vec4i, device=device)
        self.cell_info = wp.zeros(N, dtype=vec4, device=device)
        self.force = wp.zeros(N, dtype=vec3, device=device)
        self.omega_area = wp.zeros(N, dtype=vec2, device=device)
        self.k = build(P, tx, ty, capacity)

    def list(self, origin, theta, coefficients) -> None:
        """The tiles' lists and their records for the state's origins and angles (once per step in a data flow of
        this kind: origins move only at a step's end; the angles' records once per evaluation)."""
        self.count.zero_()
        wp.launch(self.k.list_cells, self.N, [origin, theta, coefficients, self.Lx, self.Ly, self.tiles_x],
                  [self.count, self.cells, self.cell_info], device=self.device)
        wp.launch(self.k.sort_lists, self.tiles, [], [self.count, self.cells], device=self.device)
        wp.launch(self.k.entry_records, self.tiles, [origin, self.count, self.cells, self.Lx, self.Ly, self.tiles_x],
                  [self.records], device=self.device)

    def overflow(self) -> int:
        """The most cells any tile had to drop (0: every list is whole)."""
        return max(0, int(self.count.numpy().max()) - self.capacity)

    def _launch(self, kernel, inputs, outputs) -> None:
        sites = self.tile[0] * self.tile[1]
        wp.launch(kernel, self.tiles * sites, inputs, outputs, device=self.device, block_dim=sites)

    def sums(self, phi_flat, out) -> None:
        self._launch(self.k.gather_sums, [phi_flat, self.records, self.cell_info, self.count, self.Lx, self.rows,
                                          self.tiles_x], [out])

    def forces(self, phi_flat, rep_coef) -> None:
        self.force.zero_()
        self._launch(self.k.site_forces, [phi_flat, self.records, self.cell_info, self.count, self.Lx, self.rows,
                                          self.tiles_x, rep_coef], [self.force])

    def predict(self, phi_flat, coefficients, area, force, model, h, out_flat) -> None:
        """Heun's predictor from ``force`` (N, 2) and the areas ``area`` into out_flat and ``omega_area``."""
        self.omega_area.zero_()
        self._launch(self.k.site_predict,
                     [phi_flat, self.records, self.count, coefficients, area, force, self.Lx, self.rows, self.tiles_x,
                      float(4 * model.mu / model.A0), float(1 / model.A0), float(2 * model.kappa / model.lambda_),
                      float(1 / model.xi), float(h)],
                     [out_flat, self.omega_area])


def host(a: wp.array) -> np.ndarray:
    """A copy of ``a`` on the host: on the CPU device ``numpy()`` is a view, which later launches would change."""
    return a.numpy().copy()


def scatter_and_gather(sim, capacity: int = CAPACITY, tile=None):
    """The tissue sums of ``sim``'s state by the engine's scatter and by the gather: (scatter, gather, Gather)."""
    stepper, state = sim.stepper, sim.state
    stepper.prime(state)
    scattered = host(stepper.ws.tissue.sums).reshape(-1, 4)
    g = Gather(state.n_cells, state.patch, stepper.Lx, stepper.Ly, stepper.rows, stepper.device, capacity, tile)
    g.list(state.origin, state.theta, stepper.coefficients)
    out = wp.zeros(stepper.rows * stepper.Lx, dtype=vec4, device=stepper.device)
    g.sums(stepper.flat(state.phi), out)
    return scattered, host(out), g


def engine_forces(sim):
    """The engine's force kernel without the tissue velocity (J = 0: what the site-by-site forces compute), launched
    on ``sim``'s state and its primed tissue sums: (launch, force (N, 2), torque (N,)); ``launch()`` reruns it."""
    stepper, state, m = sim.stepper, sim.state, sim.model
    stepper.prime(state)
    terms = dataclasses.replace(stepper.kernels.terms, vorticity=False)
    kernel = forces.build(wp.float32, terms, False, state.patch, stepper.block, ordered=stepper.ordered)
    if stepper.ordered:
        stepper.reorder(state)  # blocks in space order, as the engine steps at this size
    ws = stepper.ws

    def launch():
        stepper.launch_per_cell(kernel, [stepper.order, state.phi, state.theta, state.origin, stepper.Lx, stepper.Ly,
                                         *ws.tissue.flat("sums"), stepper.coefficients,
                                         float(2 * m.kappa / m.lambda_), float(1 / m.lambda_), float(1 / m.xi)],
                                [ws.force, ws.torque, *ws.tissue.flat("velocity")])

    launch()
    return launch, host(ws.force), host(ws.torque)


def engine_predictor(sim):
    """One evaluation of the engine ending in Heun's predictor on ``sim``'s state (forces with the tissue velocity,
    then the rate kernel): (launch, phi* (N, P, P), omega (N,), new area (N,), the areas and forces it read).
    ``launch()`` reruns it on the same state (each run reads the sums the one before scattered: the same work)."""
    stepper, state = sim.stepper, sim.state
    stepper.invalidate()
    stepper.prime(state)
    ws = stepper.ws
    area_in = wp.clone(ws.area)

    def launch():
        stepper.evaluate(state.phi, state.theta, state.origin, Update.PREDICT, h=sim.numerics.dt,
                         out=(ws.phi_star, ws.theta_star))

    launch()
    out = (launch, host(ws.phi_star), host(ws.omega), host(ws.area), area_in, wp.clone(ws.force))
    stepper.invalidate()  # the lattice sums now belong to phi*: the next step recomputes the state's
    return out


def site_predictor(sim, g: Gather, area, force):
    """The site-by-site predictor on ``sim``'s state from the engine's areas and forces (lists already made):
    (launch, phi* (N, P, P), omega (N,), new area (N,))."""
    state = sim.state
    out = patch_buffer(state.n_cells, state.patch, wp.float32, sim.device)

    def launch():
        g.predict(sim.stepper.flat(state.phi), sim.stepper.coefficients, area, force, sim.model, sim.numerics.dt,
                  sim.stepper.flat(out))

    launch()
    omega_area = host(g.omega_area)
    return launch, host(out), omega_area[:, 0], omega_area[:, 1]


def site_forces(sim, g: Gather):
    """The site-by-site forces on ``sim``'s state (lists already made): (force (N, 2), torque (N,))."""
    m = sim.model
    g.forces(sim.stepper.flat(sim.state.phi), float(2 * m.kappa / m.lambda_))
    f = host(g.force)
    return f[:, :2], f[:, 2] / m.lambda_


def kernel_times(launch, device, repeats: int) -> dict[str, float]:
    """Median GPU time per kernel name (µs) of ``launch()`` over ``repeats`` runs; on the CPU the wall time of the
    whole of it (Warp times no CPU kernel)."""
    from l2_ceiling import short

    launch()  # warm: modules loaded
    wp.synchronize_device(device)
    if wp.get_device(device).is_cpu:
        walls = []
        for _ in range(repeats):
            start = time.perf_counter()
            launch()
            walls.append((time.perf_counter() - start) * 1e6)
        return {"(all, wall time)": statistics.median(walls)}
    per_name: dict[str, list[float]] = {}
    for _ in range(repeats):
        with wp.ScopedTimer("probe", cuda_filter=wp.TIMING_KERNEL | wp.TIMING_MEMSET, report_func=lambda *a: None,
                            print=False) as timer:
            launch()
            wp.synchronize_device(device)
        run: dict[str, float] = {}
        for r in timer.timing_results:
            name = short(r.name)
            run[name] = run.get(name, 0.0) + r.elapsed * 1e3
        for name, t in run.items():
            per_name.setdefault(name, []).append(t)
    return {name: statistics.median(ts) for name, ts in per_name.items()}


def instructions(P: int, tiles) -> int:
    """Registers and each loop's instructions of the site-by-site kernels, compiled for sm_90 without a GPU. A list
    walk's loop body serves one, two or four list entries (the compiler unrolls them): count its loads to tell."""
    import shutil
    import tempfile
    from pathlib import Path

    import kernel_registers

    ptxas = shutil.which("ptxas")
    if ptxas is None or shutil.which("nvdisasm") is None:
        print("error: --instructions needs ptxas and nvdisasm on PATH (the CUDA toolkit, or the nvidia-cuda-nvdisasm "
              "wheel for nvdisasm)", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as tmp:
        for tile in tiles:
            kernels = build(P, *tile, CAPACITY)
            for name in ("gather_sums", "site_forces", "site_predict"):
                where = Path(tmp) / f"{tile[0]}x{tile[1]}-{name}"
                regs, spills = kernel_registers.usage(getattr(kernels, name), ptxas, where, where / "kernel.cubin")
                print(f"{tile[0]}x{tile[1]} {name}: {regs} registers, {spills} spill bytes")
                for loop in kernel_registers.memory_order(where / "kernel.cubin", tile[0] * tile[1], P * P):
                    print(f"    loop of {loop}")
    return 0


def err(a, b) -> float:
    """max |a - b| / max |b|."""
    return float(np.abs(a - b).max() / np.abs(b).max())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--cells", type=int, default=14336, help="at the paper's density: L = 400 sqrt(N / 896)")
    ap.add_argument("--patch", type=int, default=None, help="patch side (default: the paper preset's)")
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--capacity", type=int, default=CAPACITY, help="cells a tile's list holds")
    ap.add_argument("--tiles", nargs="+", default=["32x2", "32x1", "16x2"],
                    help="tile shapes (sites along x by y) to time on CUDA, each checked; the CPU's is 1x1")
    ap.add_argument("--instructions", action="store_true",
                    help="no run: the site-by-site kernels' machine code for sm_90 (ptxas, nvdisasm; no GPU needed), "
                         "per loop, as scripts/kernel_registers.py --memory-order prints the engine's")
    args = ap.parse_args(argv)
    sys.path.insert(0, __file__.rsplit("/", 1)[0])
    from bench import PAPER, copy_bandwidth, paper_side  # noqa: E402

    if args.instructions:
        return instructions(args.patch or PAPER["patch"], [tuple(int(v) for v in t.split("x")) for t in args.tiles])

    L = paper_side(args.cells)
    params = {**PAPER, **({"patch": args.patch} if args.patch else {})}
    sim = warpcell.Simulation.seeded(args.cells, L, L, params, seed=1, random_angles=True, device=args.device)
    sim.relax(1.0)
    stepper, state = sim.stepper, sim.state
    P, N = state.patch, state.n_cells
    engine, force, torque = engine_forces(sim)
    evaluation, phi_star, omega, area_new, area_in, force_in = engine_predictor(sim)
    print(f"{N} cells on {L}^2, P = {P}, {sim.device}; patches over a site: {N * P * P / (L * L):.1f}")
    if sim.device.is_cuda:
        patch_bytes = N * P * P * 4
        print(f"one read of the patches ({patch_bytes / 1e6:.0f} MB) at the copy bandwidth: "
              f"{patch_bytes / copy_bandwidth(sim.device) * 1e6:.1f} us")
    ws = stepper.ws
    out = wp.zeros(stepper.rows * stepper.Lx, dtype=vec4, device=sim.device)
    phi = stepper.flat(state.phi)
    rep_coef = float(2 * sim.model.kappa / sim.model.lambda_)

    def scatter():
        wp.launch(stepper.kernels.clear_tissue, stepper.rows * stepper.Lx, [], ws.tissue.arrays(), device=sim.device)
        stepper.launch_tissue_sums(stepper.kernels, state.phi, state.theta, state.origin)

    def report(label, launch):
        times = kernel_times(launch, sim.device, args.repeats)
        for name, t in times.items():
            print(f"  {name:38s} {t:9.1f}")
        print(f"{label:40s} {sum(times.values()):9.1f}")

    print(f"{'kernel':40s} {'us':>9s}")
    report("scatter sums (engine)", scatter)
    report("forces (engine, J = 0)", engine)
    report("an evaluation (engine: forces, predictor)", evaluation)
    worst = 0.0
    for tile in ([tuple(int(v) for v in t.split("x")) for t in args.tiles] if sim.device.is_cuda else [None]):
        scattered, gathered, g = scatter_and_gather(sim, args.capacity, tile)
        if g.overflow():
            print(f"error: a tile of {g.tile[0]} x {g.tile[1]} sites has {g.overflow()} cells more than its list holds "
                  f"({args.capacity}): raise --capacity; the next tile shape follows", file=sys.stderr)
            worst = math.inf
            continue
        site_force, site_torque = site_forces(sim, g)
        predict, site_phi, site_omega, site_area = site_predictor(sim, g, area_in, force_in)
        errs = (err(gathered, scattered), err(site_force, force), err(site_torque, torque), err(site_phi, phi_star),
                err(site_omega, omega), err(site_area, area_new))
        worst = max(worst, *errs)
        counts = g.count.numpy()
        print(f"tiles of {g.tile[0]} x {g.tile[1]} sites: {counts.mean():.1f} cells listed a tile (at most "
              f"{counts.max()}); max |difference| / max |value| against the engine: sums {errs[0]:.1e}, "
              f"force {errs[1]:.1e}, torque {errs[2]:.1e}, phi* {errs[3]:.1e}, omega {errs[4]:.1e}, new area {errs[5]:.1e}")
        report("  gather sums, lists made", lambda: g.sums(phi, out))
        report("  forces site by site, lists made", lambda: g.forces(phi, rep_coef))
        report("  predictor site by site, lists made", predict)
        report("  making the lists", lambda: g.list(state.origin, state.theta, stepper.coefficients))
    return 0 if worst < 1e-4 else 1


if __name__ == "__main__":
    sys.exit(main())
