"""Functional derivative dF/dphi_i per patch node, and the pressure it scatters (MODEL.md §2, §4.2)."""

import functools

import warp as wp

from . import stencil
from .stencil import cell_and_lane, lattice_index, next_node, patch_node
from .terms import Terms, module_options


@functools.cache
def build(scalar, terms: Terms, nine_point: bool, deterministic_records: int = 0):
    neighbourhood, laplacian, _, _ = stencil.build(scalar, nine_point)

    @wp.kernel(module="unique", module_options=module_options(deterministic_records))
    def free_energy(
        phi: wp.array(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        P: int,
        Lx: int,
        Ly: int,
        area: wp.array(dtype=scalar),
        sum_phi2: wp.array(dtype=scalar),
        coefficients: wp.array2d(dtype=scalar),  # per cell; columns 3, 4: 8 gamma / lambda, 2 gamma lambda
        area_coef: scalar,  # 4 mu / A0
        inv_A0: scalar,
        rep_coef: scalar,  # 2 kappa / lambda
        block: int,
        dF: wp.array(dtype=scalar),
        pressure: wp.array(dtype=scalar),
    ):
        """dF/dphi_i at every patch node (one block per cell), and the pressure term scattered to the lattice."""
        i, lane = cell_and_lane(wp.tid(), block)
        x0 = origin[i, 0]
        y0 = origin[i, 1]
        row0 = origin[i, 2]
        ch_bulk = coefficients[i, 3]
        ch_grad = coefficients[i, 4]
        area_term = scalar(0.0)
        if wp.static(terms.area):
            area_term = area_coef * (scalar(1.0) - area[i] * inv_A0)
        r, c = patch_node(lane, P)
        dr, dc = patch_node(block, P)
        base = i * P * P
        for j in range(lane, P * P, block):
            k = base + j
            p = phi[k]
            d = scalar(0.0)
            if wp.static(terms.cahn_hilliard):
                lap = laplacian(neighbourhood(phi, k, r, c, P))
                d = ch_bulk * p * (scalar(1.0) - p) * (scalar(1.0) - scalar(2.0) * p) - ch_grad * lap
            if wp.static(terms.area):
                d = d - area_term * p
            if wp.static(terms.repulsion):
                site = lattice_index(x0, y0, row0, r, c, Lx, Ly)
                rep = rep_coef * p * (sum_phi2[site] - p * p)
                d = d + rep
                wp.atomic_add(pressure, site, p * rep)
            dF[k] = d
            r, c = next_node(r, c, dr, dc, P)

    return free_energy
