"""The functional derivative dF/dphi_i at a patch node and the pressure it makes (MODEL.md §2).

Both are functions, not kernels: dF/dphi_i is evaluated where the rate needs it (``kernels/rates.py``,
from the same stencil neighbourhood as the advection), so it never goes through memory; the pressure
P = sum_i phi_i (2 kappa / lambda) phi_i (sum phi^2 - phi_i^2) is, summed over i, exactly
(2 kappa / lambda) ((sum phi^2)^2 - sum phi^4): a function of two tissue sums, so a lattice site's
pressure needs no scatter pass of its own and the forces can follow the tissue sums at once.
"""

import functools

import warp as wp

from .terms import Terms


@functools.cache
def build(scalar, terms: Terms):
    @wp.func
    def derivative(p: scalar, lap: scalar, s2: scalar, ch_bulk: scalar, ch_grad: scalar, area_term: scalar,
                   rep_coef: scalar) -> scalar:
        """dF/dphi_i at a node with phi_i = p, Laplacian lap and sum phi^2 = s2; ch_bulk = 8 gamma / lambda,
        ch_grad = 2 gamma lambda, area_term = (4 mu / A0)(1 - A_i / A0), rep_coef = 2 kappa / lambda."""
        d = scalar(0.0)
        if wp.static(terms.cahn_hilliard):
            d = ch_bulk * p * (scalar(1.0) - p) * (scalar(1.0) - scalar(2.0) * p) - ch_grad * lap
        if wp.static(terms.area):
            d = d - area_term * p
        if wp.static(terms.repulsion):
            d = d + rep_coef * p * (s2 - p * p)
        return d

    @wp.func
    def pressure(s2: scalar, s4: scalar, rep_coef: scalar) -> scalar:
        """P at a site with sum phi^2 = s2 and sum phi^4 = s4."""
        return rep_coef * (s2 * s2 - s4)

    return derivative, pressure
