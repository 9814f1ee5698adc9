"""Functional derivative dF/dphi_i per patch node, and the pressure it scatters (MODEL.md §2, §4.2)."""

import functools

import warp as wp

from . import stencil
from .stencil import wrap_once
from .terms import Terms, module_options


@functools.cache
def build(scalar, terms: Terms, nine_point: bool, deterministic: bool = False):
    _, laplacian, _, _ = stencil.build(scalar, nine_point)

    @wp.kernel(module="unique", module_options=module_options(deterministic))
    def free_energy(
        phi: wp.array3d(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        Ly: int,
        area: wp.array(dtype=scalar),
        sum_phi2: wp.array2d(dtype=scalar),
        nloop: int,
        coefficients: wp.array2d(dtype=scalar),  # per cell; columns 3, 4: 8 gamma / lambda, 2 gamma lambda
        area_coef: scalar,  # 4 mu / A0
        inv_A0: scalar,
        rep_coef: scalar,  # 2 kappa / lambda
        dF: wp.array3d(dtype=scalar),
        pressure: wp.array2d(dtype=scalar),
    ):
        i, r, t = wp.tid()
        Lx = sum_phi2.shape[1]
        y = origin[i, 2] + wrap_once(origin[i, 1] + r, Ly)
        ch_bulk = coefficients[i, 3]
        ch_grad = coefficients[i, 4]
        area_term = scalar(0.0)
        if wp.static(terms.area):
            area_term = area_coef * (scalar(1.0) - area[i] * inv_A0)
        for k in range(nloop):
            c = t * nloop + k
            p = phi[i, r, c]
            d = scalar(0.0)
            if wp.static(terms.cahn_hilliard):
                d = ch_bulk * p * (scalar(1.0) - p) * (scalar(1.0) - scalar(2.0) * p) - ch_grad * laplacian(phi, i, r, c)
            if wp.static(terms.area):
                d = d - area_term * p
            if wp.static(terms.repulsion):
                x = wrap_once(origin[i, 0] + c, Lx)
                rep = rep_coef * p * (sum_phi2[y, x] - p * p)
                d = d + rep
                wp.atomic_add(pressure, y, x, p * rep)
            dF[i, r, c] = d

    return free_energy
