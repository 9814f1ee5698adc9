"""Per-cell integrals over the patch: interface force F_i and alignment torque tau_i, and the tissue
velocity they make (the vorticity torque omega_i that reads it is summed in ``kernels/rates.py``).

One block of ``block`` threads per cell, reduced with ``wp.tile_sum`` (see ``kernels/tissue.py``)."""

import functools

import warp as wp

from . import stencil
from .stencil import cell_and_lane, lattice_site, patch_node
from .terms import Terms, module_options


@functools.cache
def build(scalar, terms: Terms, nine_point: bool, deterministic_records: int = 0):
    _, _, gradient, _ = stencil.build(scalar, nine_point)
    vec3 = wp.types.vector(length=3, dtype=scalar)

    @wp.kernel(module="unique", module_options=module_options(deterministic_records))
    def force_and_torque(
        phi: wp.array3d(dtype=scalar),
        theta: wp.array(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        Ly: int,
        pressure: wp.array2d(dtype=scalar),
        Qxx: wp.array2d(dtype=scalar),
        Qxy: wp.array2d(dtype=scalar),
        coefficients: wp.array2d(dtype=scalar),  # per cell, see warpcell.stepper.cell_coefficients
        inv_lambda: scalar,
        inv_xi: scalar,
        block: int,
        force: wp.array2d(dtype=scalar),
        torque: wp.array(dtype=scalar),
        vx: wp.array2d(dtype=scalar),
        vy: wp.array2d(dtype=scalar),
    ):
        """F_i = sum P grad phi_i + zeta Q . grad phi_i;  tau_i = (1/lambda) sum phi_i Q_i ^ Q (one block per cell);
        then, if the vorticity torque needs it, the tissue velocity v(x) = sum_i phi_i F_i / xi."""
        i, lane = cell_and_lane(wp.tid(), block)
        P = phi.shape[1]
        Lx = pressure.shape[1]
        c2 = wp.cos(scalar(2.0) * theta[i])
        s2 = wp.sin(scalar(2.0) * theta[i])
        zeta = coefficients[i, 0]
        fx = scalar(0.0)
        fy = scalar(0.0)
        tq = scalar(0.0)
        for j in range(lane, P * P, block):
            r, c = patch_node(j, P)
            y, x = lattice_site(origin, i, r, c, Lx, Ly)
            if wp.static(terms.force):
                g = gradient(phi, i, r, c)
                if wp.static(terms.repulsion):
                    pv = pressure[y, x]
                    fx += pv * g[0]
                    fy += pv * g[1]
                if wp.static(terms.active):
                    qxx = Qxx[y, x]
                    qxy = Qxy[y, x]
                    fx += zeta * (qxx * g[0] + qxy * g[1])
                    fy += zeta * (qxy * g[0] - qxx * g[1])
            if wp.static(terms.torque):
                tq += phi[i, r, c] * (c2 * Qxy[y, x] - s2 * Qxx[y, x])
        if wp.static(terms.force or terms.torque):
            total = wp.tile_sum(wp.tile(vec3(fx, fy, tq), preserve_type=True))[0]  # every lane holds the block's sums
            if lane == 0:
                if wp.static(terms.force):
                    force[i, 0] = total[0]
                    force[i, 1] = total[1]
                if wp.static(terms.torque):
                    torque[i] = total[2] * inv_lambda
            if wp.static(terms.force and terms.vorticity_torque):
                ux = total[0] * inv_xi
                uy = total[1] * inv_xi
                for j in range(lane, P * P, block):
                    r, c = patch_node(j, P)
                    p = phi[i, r, c]
                    y, x = lattice_site(origin, i, r, c, Lx, Ly)
                    wp.atomic_add(vx, y, x, p * ux)
                    wp.atomic_add(vy, y, x, p * uy)

    return force_and_torque
