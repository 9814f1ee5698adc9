"""Tissue fields on the full lattice: sums over cells (MODEL.md §4 step 1), the pressure and the stress.

Launch layout (same source on every device, see ``warpcell.stepper``): every patch kernel runs one
block of ``block`` threads per cell (``dim = N * block``); the lanes stride over the patch nodes, and
per-cell integrals (here A_i) are reduced with ``wp.tile_sum``, so an integral is one plain store
instead of P^2 contended atomics. On the serial CPU device ``block = 1``: one thread walks a patch.
Patch buffers and lattice fields are flat (``kernels/stencil.py``).
"""

import functools

import warp as wp

from . import free_energy
from .stencil import cell_and_lane, lattice_index, next_node, patch_node
from .terms import Terms, module_options


@functools.cache
def build_clear(scalar, terms: Terms):
    """clear_sums(k, ...): zero, at flat lattice site k, every accumulator this term set uses."""

    @wp.func
    def clear_sums(
        k: int,
        sum_phi2: wp.array(dtype=scalar),
        sum_phi4: wp.array(dtype=scalar),
        sum_phi: wp.array(dtype=scalar),
        Qxx: wp.array(dtype=scalar),
        Qxy: wp.array(dtype=scalar),
        vx: wp.array(dtype=scalar),
        vy: wp.array(dtype=scalar),
    ):
        zero = scalar(0.0)
        sum_phi2[k] = zero
        if wp.static(terms.repulsion):
            sum_phi4[k] = zero
        if wp.static(terms.nematic):
            Qxx[k] = zero
            Qxy[k] = zero
        if wp.static(terms.diagnostics):
            sum_phi[k] = zero
        if wp.static(terms.vorticity_torque):
            vx[k] = zero
            vy[k] = zero

    return clear_sums


@functools.cache
def build(scalar, terms: Terms, deterministic_records: int = 0):
    options = module_options(deterministic_records)
    clear_sums = build_clear(scalar, terms)
    _, pressure_at = free_energy.build(scalar, terms)

    @wp.kernel(module="unique", module_options=options)
    def tissue_sums(
        phi: wp.array(dtype=scalar),
        theta: wp.array(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        P: int,
        Lx: int,
        Ly: int,
        block: int,
        sum_phi2: wp.array(dtype=scalar),
        sum_phi4: wp.array(dtype=scalar),
        sum_phi: wp.array(dtype=scalar),
        Qxx: wp.array(dtype=scalar),
        Qxy: wp.array(dtype=scalar),
        area: wp.array(dtype=scalar),
    ):
        """A_i = sum phi_i^2 and the tissue sums sum(phi^2), sum(phi^4) (for the pressure), Q (and sum(phi)
        for output)."""
        i, lane = cell_and_lane(wp.tid(), block)
        x0 = origin[i, 0]
        y0 = origin[i, 1]
        row0 = origin[i, 2]
        c2 = wp.cos(scalar(2.0) * theta[i])
        s2 = wp.sin(scalar(2.0) * theta[i])
        r, c = patch_node(lane, P)
        dr, dc = patch_node(block, P)
        base = i * P * P
        a = scalar(0.0)
        for j in range(lane, P * P, block):
            p = phi[base + j]
            site = lattice_index(x0, y0, row0, r, c, Lx, Ly)
            wp.atomic_add(sum_phi2, site, p * p)
            if wp.static(terms.repulsion):
                wp.atomic_add(sum_phi4, site, (p * p) * (p * p))
            if wp.static(terms.nematic):
                wp.atomic_add(Qxx, site, p * c2)
                wp.atomic_add(Qxy, site, p * s2)
            if wp.static(terms.diagnostics):
                wp.atomic_add(sum_phi, site, p)
            a += p * p
            r, c = next_node(r, c, dr, dc, P)
        total = wp.tile_sum(wp.tile(a))
        if lane == 0:
            area[i] = total[0]

    @wp.kernel(module="unique", module_options=options)
    def clear_tissue(
        sum_phi2: wp.array(dtype=scalar),
        sum_phi4: wp.array(dtype=scalar),
        sum_phi: wp.array(dtype=scalar),
        Qxx: wp.array(dtype=scalar),
        Qxy: wp.array(dtype=scalar),
        vx: wp.array(dtype=scalar),
        vy: wp.array(dtype=scalar),
    ):
        """Zero every lattice accumulator this term set uses, in one launch instead of one memset each."""
        clear_sums(wp.tid(), sum_phi2, sum_phi4, sum_phi, Qxx, Qxy, vx, vy)

    @wp.kernel(module="unique", module_options=options)
    def tissue_stress(
        sum_phi2: wp.array(dtype=scalar),
        sum_phi4: wp.array(dtype=scalar),
        Qxx: wp.array(dtype=scalar),
        Qxy: wp.array(dtype=scalar),
        rep_coef: scalar,  # 2 kappa / lambda
        replica_zeta: wp.array(dtype=scalar),  # zeta of each replica (rows b Ly .. (b+1) Ly - 1)
        Lx: int,
        Ly: int,
        pressure: wp.array(dtype=scalar),
        sxx: wp.array(dtype=scalar),
        sxy: wp.array(dtype=scalar),
        syy: wp.array(dtype=scalar),
    ):
        """The pressure P and sigma = -P I - zeta Q, per lattice site (for output)."""
        k = wp.tid()
        p = pressure_at(sum_phi2[k], sum_phi4[k], rep_coef)
        zeta = replica_zeta[k // (Lx * Ly)]
        pressure[k] = p
        sxx[k] = -p - zeta * Qxx[k]
        sxy[k] = -zeta * Qxy[k]
        syy[k] = -p + zeta * Qxx[k]

    return clear_tissue, tissue_sums, tissue_stress
