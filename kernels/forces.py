"""Per-cell integrals over the patch: interface force F_i and alignment torque tau_i, and the tissue
velocity they make (the vorticity torque omega_i that reads it is summed in ``kernels/rates.py``).

One block of ``block`` threads per cell, reduced with ``wp.tile_sum`` (see ``kernels/tissue.py``)."""

import functools

import warp as wp

from . import access, accumulators, free_energy, stencil
from .stencil import (cell_and_lane, lattice_corner, lattice_index, lone_last, next_node, ordered_cell_and_lane,
                      patch_node, patch_wraps, walk)
from .terms import Terms, launch_bounds, module_options


@functools.cache
def build(scalar, terms: Terms, nine_point: bool, P: int, block: int, deterministic: bool = False, min_blocks: int = 0,
          ordered: bool = False):
    """``deterministic``: fixed-point lattice sums (``kernels/accumulators.py``). ``ordered``: block b serves cell
    order[b] (``warpcell.cell_order``), else cell b."""
    nodes, dr, dc = walk(P, block)
    neighbourhood, _, gradient = stencil.build(scalar, nine_point)
    _, pressure = free_energy.build(scalar, terms)
    load = access.build(scalar).load
    acc = accumulators.build(scalar, deterministic)
    load4, add2 = acc.load4, acc.add2
    vec2 = wp.types.vector(length=2, dtype=scalar)
    vec3 = wp.types.vector(length=3, dtype=scalar)
    vec4 = wp.types.vector(length=4, dtype=scalar)

    @wp.func
    def scatter(velocity: wp.array(dtype=acc.velocity), phi: wp.array(dtype=scalar), k: int, site: int, ux: scalar,
                uy: scalar):
        """phi u into the tissue velocity at node k's site."""
        p = load(phi, k)
        add2(velocity, site, vec2(p * ux, p * uy))

    @wp.func
    def scatter_pair(velocity: wp.array(dtype=acc.velocity), phi: wp.array(dtype=scalar), k: int, site_a: int,
                     site_b: int, ux: scalar, uy: scalar):
        """``scatter`` at nodes k and k + block, both loads before either reduction (which may alias them, so the
        compiler keeps them in order): twice the loads in flight."""
        p_a = load(phi, k)
        p_b = load(phi, k + block)
        add2(velocity, site_a, vec2(p_a * ux, p_a * uy))
        add2(velocity, site_b, vec2(p_b * ux, p_b * uy))

    @wp.func
    def node_terms(phi: wp.array(dtype=scalar), k: int, r: int, c: int, q: vec4, c2: scalar, s2: scalar, zeta: scalar,
                   rep_coef: scalar, acc: vec3) -> vec3:
        """acc = (Fx, Fy, tau lambda) with node k = (r, c) added, q its site's tissue sums. The sums come in and go
        out, so each term is one fused multiply-add (a returned term, added after, cost six more instructions)."""
        fx = acc[0]
        fy = acc[1]
        tq = acc[2]
        if wp.static(terms.force):
            g = gradient(neighbourhood(phi, k, r, c, P))
            if wp.static(terms.repulsion):
                pv = pressure(q[0], q[1], rep_coef)
                fx += pv * g[0]
                fy += pv * g[1]
            if wp.static(terms.active):
                fx += zeta * (q[2] * g[0] + q[3] * g[1])
                fy += zeta * (q[3] * g[0] - q[2] * g[1])
        if wp.static(terms.torque):
            tq += load(phi, k) * (c2 * q[3] - s2 * q[2])
        return vec3(fx, fy, tq)

    @wp.kernel(module="unique", module_options=module_options(),
               launch_bounds=launch_bounds(block, min_blocks))
    def force_and_torque(
        order: wp.array(dtype=wp.int32),  # the cell of each block, if ``ordered`` (warpcell.cell_order)
        phi: wp.array(dtype=scalar),
        theta: wp.array(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        Lx: int,
        Ly: int,
        sums: wp.array(dtype=acc.sums),  # (sum phi^2, sum phi^4, Qxx, Qxy) per site
        coefficients: wp.array2d(dtype=scalar),  # per cell, see warpcell.stepper.cell_coefficients
        rep_coef: scalar,  # 2 kappa / lambda
        inv_lambda: scalar,
        inv_xi: scalar,
        force: wp.array2d(dtype=scalar),
        torque: wp.array(dtype=scalar),
        velocity: wp.array(dtype=acc.velocity),
    ):
        """F_i = sum P grad phi_i + zeta Q . grad phi_i (P from the tissue sums, ``kernels/free_energy.py``);  tau_i = (1/lambda) sum phi_i Q_i ^ Q (one block per cell);
        then, if the vorticity torque needs it, the tissue velocity v(x) = sum_i phi_i F_i / xi."""
        if wp.static(ordered):
            i, lane = ordered_cell_and_lane(order, wp.tid(), block)
        else:
            i, lane = cell_and_lane(wp.tid(), block)
        x0 = origin[i, 0]
        y0 = origin[i, 1]
        row0 = origin[i, 2]
        c2 = wp.cos(scalar(2.0) * theta[i])
        s2 = wp.sin(scalar(2.0) * theta[i])
        zeta = coefficients[i, 0]
        r0, c0 = patch_node(lane, P)
        base = i * nodes
        acc = vec3()
        r = r0
        c = c0
        # a patch clear of the lattice's edge finds its sites without the wrap (``stencil.patch_wraps``)
        if patch_wraps(x0, y0, P, Lx, Ly):
            for j in range(lane, nodes, block):
                q = load4(sums, lattice_index(x0, y0, row0, r, c, Lx, Ly))
                acc = node_terms(phi, base + j, r, c, q, c2, s2, zeta, rep_coef, acc)
                r, c = next_node(r, c, dr, dc, P)
        else:
            corner = lattice_corner(x0, y0, row0, Lx)
            for j in range(lane, nodes, block):
                acc = node_terms(phi, base + j, r, c, load4(sums, corner + r * Lx + c), c2, s2, zeta, rep_coef, acc)
                r, c = next_node(r, c, dr, dc, P)
        if wp.static(terms.force or terms.torque):
            total = wp.tile_sum(wp.tile(acc, preserve_type=True))[0]  # every lane holds the block's sums
            if lane == 0:
                if wp.static(terms.force):
                    force[i, 0] = total[0]
                    force[i, 1] = total[1]
                if wp.static(terms.torque):
                    torque[i] = total[2] * inv_lambda
            if wp.static(terms.force and terms.vorticity_torque):
                ux = total[0] * inv_xi
                uy = total[1] * inv_xi
                r = r0
                c = c0
                # two nodes per iteration while a lane has two left (a partner test per iteration and its branch
                # cost 4 of a node's 17 instructions); a lane with an odd number of nodes ends on one
                # (``stencil.lone_last``)
                lone = lone_last(lane, nodes, block)
                if patch_wraps(x0, y0, P, Lx, Ly):
                    for j in range(lane, nodes - block, 2 * block):
                        rb, cb = next_node(r, c, dr, dc, P)
                        scatter_pair(velocity, phi, base + j, lattice_index(x0, y0, row0, r, c, Lx, Ly),
                                     lattice_index(x0, y0, row0, rb, cb, Lx, Ly), ux, uy)
                        r, c = next_node(rb, cb, dr, dc, P)
                    if lone >= 0:
                        scatter(velocity, phi, base + lone, lattice_index(x0, y0, row0, r, c, Lx, Ly), ux, uy)
                else:
                    corner = lattice_corner(x0, y0, row0, Lx)
                    for j in range(lane, nodes - block, 2 * block):
                        rb, cb = next_node(r, c, dr, dc, P)
                        scatter_pair(velocity, phi, base + j, corner + r * Lx + c, corner + rb * Lx + cb, ux, uy)
                        r, c = next_node(rb, cb, dr, dc, P)
                    if lone >= 0:
                        scatter(velocity, phi, base + lone, corner + r * Lx + c, ux, uy)

    return force_and_torque
