"""Functional derivative dF/dphi_i per patch node, and the pressure it scatters (MODEL.md §2, §4.2)."""

import functools

import warp as wp

from . import stencil
from .stencil import cell_and_lane, lattice_site, patch_node
from .terms import Terms, module_options


@functools.cache
def build(scalar, terms: Terms, nine_point: bool, deterministic_records: int = 0):
    _, laplacian, _, _ = stencil.build(scalar, nine_point)

    @wp.kernel(module="unique", module_options=module_options(deterministic_records))
    def free_energy(
        phi: wp.array3d(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        Ly: int,
        area: wp.array(dtype=scalar),
        sum_phi2: wp.array2d(dtype=scalar),
        coefficients: wp.array2d(dtype=scalar),  # per cell; columns 3, 4: 8 gamma / lambda, 2 gamma lambda
        area_coef: scalar,  # 4 mu / A0
        inv_A0: scalar,
        rep_coef: scalar,  # 2 kappa / lambda
        block: int,
        dF: wp.array3d(dtype=scalar),
        pressure: wp.array2d(dtype=scalar),
    ):
        """dF/dphi_i at every patch node (one block per cell), and the pressure term scattered to the lattice."""
        i, lane = cell_and_lane(wp.tid(), block)
        P = phi.shape[1]
        Lx = sum_phi2.shape[1]
        ch_bulk = coefficients[i, 3]
        ch_grad = coefficients[i, 4]
        area_term = scalar(0.0)
        if wp.static(terms.area):
            area_term = area_coef * (scalar(1.0) - area[i] * inv_A0)
        for j in range(lane, P * P, block):
            r, c = patch_node(j, P)
            p = phi[i, r, c]
            d = scalar(0.0)
            if wp.static(terms.cahn_hilliard):
                d = ch_bulk * p * (scalar(1.0) - p) * (scalar(1.0) - scalar(2.0) * p) - ch_grad * laplacian(phi, i, r, c)
            if wp.static(terms.area):
                d = d - area_term * p
            if wp.static(terms.repulsion):
                y, x = lattice_site(origin, i, r, c, Lx, Ly)
                rep = rep_coef * p * (sum_phi2[y, x] - p * p)
                d = d + rep
                wp.atomic_add(pressure, y, x, p * rep)
            dF[i, r, c] = d

    return free_energy
