"""Tissue fields on the full lattice: sums over cells (MODEL.md §4 step 1) and the stress.

Launch layout (same source on every device, see ``warpcell.stepper``): every patch kernel runs one
block of ``block`` threads per cell (``dim = N * block``); the lanes stride over the patch nodes, and
per-cell integrals (here A_i) are reduced with ``wp.tile_sum``, so an integral is one plain store
instead of P^2 contended atomics. On the serial CPU device ``block = 1``: one thread walks a patch.
"""

import functools

import warp as wp

from .stencil import cell_and_lane, lattice_site, patch_node
from .terms import Terms, module_options


@functools.cache
def build_clear(scalar, terms: Terms):
    """clear_sums(y, x, ...): zero, at one lattice site, every accumulator this term set uses."""

    @wp.func
    def clear_sums(
        y: int,
        x: int,
        sum_phi2: wp.array2d(dtype=scalar),
        sum_phi: wp.array2d(dtype=scalar),
        Qxx: wp.array2d(dtype=scalar),
        Qxy: wp.array2d(dtype=scalar),
        pressure: wp.array2d(dtype=scalar),
        vx: wp.array2d(dtype=scalar),
        vy: wp.array2d(dtype=scalar),
    ):
        zero = scalar(0.0)
        sum_phi2[y, x] = zero
        if wp.static(terms.nematic):
            Qxx[y, x] = zero
            Qxy[y, x] = zero
        if wp.static(terms.diagnostics):
            sum_phi[y, x] = zero
        if wp.static(terms.repulsion):
            pressure[y, x] = zero
        if wp.static(terms.vorticity_torque):
            vx[y, x] = zero
            vy[y, x] = zero

    return clear_sums


@functools.cache
def build(scalar, terms: Terms, deterministic_records: int = 0):
    options = module_options(deterministic_records)
    clear_sums = build_clear(scalar, terms)

    @wp.kernel(module="unique", module_options=options)
    def tissue_sums(
        phi: wp.array3d(dtype=scalar),
        theta: wp.array(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        Ly: int,
        block: int,
        sum_phi2: wp.array2d(dtype=scalar),
        sum_phi: wp.array2d(dtype=scalar),
        Qxx: wp.array2d(dtype=scalar),
        Qxy: wp.array2d(dtype=scalar),
        area: wp.array(dtype=scalar),
    ):
        """A_i = sum phi_i^2 and the tissue sums sum(phi^2), Q (and sum(phi) for output)."""
        i, lane = cell_and_lane(wp.tid(), block)
        P = phi.shape[1]
        Lx = sum_phi2.shape[1]
        c2 = wp.cos(scalar(2.0) * theta[i])
        s2 = wp.sin(scalar(2.0) * theta[i])
        a = scalar(0.0)
        for j in range(lane, P * P, block):
            r, c = patch_node(j, P)
            p = phi[i, r, c]
            y, x = lattice_site(origin, i, r, c, Lx, Ly)
            wp.atomic_add(sum_phi2, y, x, p * p)
            if wp.static(terms.nematic):
                wp.atomic_add(Qxx, y, x, p * c2)
                wp.atomic_add(Qxy, y, x, p * s2)
            if wp.static(terms.diagnostics):
                wp.atomic_add(sum_phi, y, x, p)
            a += p * p
        total = wp.tile_sum(wp.tile(a))
        if lane == 0:
            area[i] = total[0]

    @wp.kernel(module="unique", module_options=options)
    def clear_tissue(
        sum_phi2: wp.array2d(dtype=scalar),
        sum_phi: wp.array2d(dtype=scalar),
        Qxx: wp.array2d(dtype=scalar),
        Qxy: wp.array2d(dtype=scalar),
        pressure: wp.array2d(dtype=scalar),
        vx: wp.array2d(dtype=scalar),
        vy: wp.array2d(dtype=scalar),
    ):
        """Zero every lattice accumulator this term set uses, in one launch instead of one memset each."""
        y, x = wp.tid()
        clear_sums(y, x, sum_phi2, sum_phi, Qxx, Qxy, pressure, vx, vy)

    @wp.kernel(module="unique", module_options=options)
    def tissue_stress(
        pressure: wp.array2d(dtype=scalar),
        Qxx: wp.array2d(dtype=scalar),
        Qxy: wp.array2d(dtype=scalar),
        replica_zeta: wp.array(dtype=scalar),  # zeta of each replica (rows b Ly .. (b+1) Ly - 1)
        Ly: int,
        sxx: wp.array2d(dtype=scalar),
        sxy: wp.array2d(dtype=scalar),
        syy: wp.array2d(dtype=scalar),
    ):
        """sigma = -P I - zeta Q, per lattice site."""
        y, x = wp.tid()
        p = pressure[y, x]
        zeta = replica_zeta[y // Ly]
        sxx[y, x] = -p - zeta * Qxx[y, x]
        sxy[y, x] = -zeta * Qxy[y, x]
        syy[y, x] = -p + zeta * Qxx[y, x]

    return clear_tissue, tissue_sums, tissue_stress
