"""Rates of change (MODEL.md §4.5) fused with the explicit updates built on them (§5).

The last kernel of an evaluation: per patch node d phi_i/dt = -dF/dphi_i - v_i . grad phi_i (dF/dphi_i
and grad phi_i from one stencil neighbourhood), and per cell the vorticity torque omega_i (from the
same gradients) and d theta_i/dt = K tau_i + J omega_i, combined at once into the integrator's update
(``Update``), so a stage's rate never makes a round trip through memory unless a later stage needs it.

It also keeps the lattice sums, which are triple-buffered (``warpcell.stepper.Workspace``): it reads
this evaluation's set, scatters the tissue sums and areas of the state it writes into the next set, so
the next evaluation needs no tissue-sums launch, and zeroes the third (read by the previous evaluation;
the threads stride over the whole lattice, once per site), so no evaluation needs a clearing launch.
The new state's sums need its angle, known only after the block's omega reduction, so they are a
second pass over the patch after it: over phi* as written (Heun's predictor) or, when the kernel writes
the new state of a full step, inside the pass that moves the patch to its new centre of mass (MODEL.md
§3: the block reduces the centre, then writes the patch shifted into the state, and sums it there).
Heun's corrector writes the new phi straight into the state (y0, which it reads only node by node), so
in the usual step, where no patch moves by a whole node, that pass only reads it back; a block whose
patch moves copies it out first and shifts it from the copy.
"""

import functools
from enum import Enum

import warp as wp

from . import access, accumulators, free_energy, patches, stencil, tissue
from .stencil import (cell_and_lane, lattice_corner, lattice_index, next_node, ordered_cell_and_lane, patch_node,
                      patch_wraps, walk)
from .terms import Terms, launch_bounds, module_options


class Update(Enum):
    """What the rate kernel writes, with y0 the state at the start of the step (the corrector's stage input
    is y*)."""

    OMEGA = "omega"  # only omega_i (output evaluations: the rates themselves are not needed)
    STAGE = "stage"  # k1 = rate and y1 = y0 + h rate (RKL2's first stage)
    # RKL2's later stages from their input Y_{j-1} (the stage input): Y_j = mu Y_{j-1} + nu Y_{j-2} +
    # (1 - mu - nu) y0 + mu~ dt rate + gamma~ dt k1, with recurrence = (mu, nu, mu~ dt, gamma~ dt)
    LEGENDRE = "legendre"
    LEGENDRE_LAST = "legendre_last"  # the step's last: it also recentres the patches, as EULER and CORRECT do
    PREDICT = "predict"  # y* = y0 + h rate (Heun's predictor; the corrector needs no k1, see CORRECT)
    EULER = "euler"  # y_next = y0 + h rate
    # y_next = (y0 + y*) / 2 + h rate with h = dt / 2: Heun's corrector y0 + h (k1 + rate), since
    # y* = y0 + dt k1 (the same step in exact arithmetic, without storing and reloading k1)
    CORRECT = "correct"

    @property
    def stores_rate(self) -> bool:
        return self is Update.STAGE

    @property
    def recurs(self) -> bool:
        """An RKL2 recurrence stage: it reads y0, Y_{j-2} and k1 besides its stage input."""
        return self in (Update.LEGENDRE, Update.LEGENDRE_LAST)

    @property
    def advances(self) -> bool:
        """y = y0 + h rate from the stage input y0 (Heun's predictor, RKL2's first stage, Euler)."""
        return self in (Update.STAGE, Update.PREDICT, Update.EULER)

    @property
    def fills(self) -> bool:
        """Writes a new state, so it can scatter that state's tissue sums for the next evaluation."""
        return self is not Update.OMEGA

    @property
    def ends_step(self) -> bool:
        """The output is the new state of a full step: recentre its patches."""
        return self in (Update.EULER, Update.CORRECT, Update.LEGENDRE_LAST)

    @property
    def pairs_nodes(self) -> bool:
        """A lane takes two nodes per iteration. Not RKL2's last stage: its three extra inputs per node and the
        centre-of-mass sums need 72 registers with two nodes, more than the 64 that eight blocks of 128 lanes per
        SM allow (tests/test_cuda_build.py); with one, each iteration still has ten loads in flight."""
        return self is not Update.LEGENDRE_LAST


@functools.cache
def build(scalar, terms: Terms, nine_point: bool, update: Update, clear: bool, P: int, block: int,
          deterministic: bool = False, min_blocks: int = 0, ordered: bool = False):
    """The fused rate-and-update kernel of one term set and update. ``clear``: the kernel keeps the lattice
    sums' buffers (zeroes the third set; an update that writes a state also scatters that state's sums,
    ``Update.fills``); without it, it touches no lattice sums (output evaluations: OMEGA).
    ``deterministic``: fixed-point lattice sums (``kernels/accumulators.py``). ``ordered``: block b
    serves cell order[b] (``warpcell.cell_order``), else cell b."""
    fills = update.fills
    assert clear or not fills, "a state-writing update keeps the lattice buffers"
    nodes, dr, dc = walk(P, block)
    neighbourhood, laplacian, gradient = stencil.build(scalar, nine_point)
    dF_dphi, _ = free_energy.build(scalar, terms)
    centre_terms, recentre_cell, shifted = patches.build_centre(scalar)
    clear_sums = tissue.build_clear(scalar, terms, deterministic)
    add_node = tissue.build_add_node(scalar, terms, deterministic)
    memory = access.build(scalar)
    load, store = memory.load, memory.store
    acc = accumulators.build(scalar, deterministic)
    load2, load4 = acc.load2, acc.load4
    moves = terms.force
    spins = terms.vorticity_torque
    vec4 = wp.types.vector(length=4, dtype=scalar)
    vec2 = wp.types.vector(length=2, dtype=scalar)

    @wp.func
    def legendre(recurrence: vec4, y1: scalar, y2: scalar, y0: scalar, rate: scalar, k1: scalar):
        """RKL2's stage Y_j from Y_{j-1} (y1), Y_{j-2} (y2), y0, the rate at Y_{j-1} and k1."""
        mu = recurrence[0]
        nu = recurrence[1]
        return mu * y1 + nu * y2 + (scalar(1.0) - mu - nu) * y0 + recurrence[2] * rate + recurrence[3] * k1

    @wp.func
    def advance_node(k: int, x: int, y: int, centre: scalar, lap: scalar, g: vec2, s2: scalar, v: vec2, y0_k: scalar,
                     prev_k: scalar, k1_k: scalar, ch_bulk: scalar, ch_grad: scalar, area_term: scalar, rep_coef: scalar,
                     ux: scalar, uy: scalar, h: scalar, recurrence: vec4, trig_x: wp.array(dtype=vec2),
                     trig_y: wp.array(dtype=vec2), rate_phi: wp.array(dtype=scalar), out_phi: wp.array(dtype=scalar),
                     moved_phi: wp.array(dtype=scalar)):
        """Node k at lattice (x, y) from its loaded inputs (stencil centre, Laplacian, gradient, tissue sum phi^2,
        velocity, y0, and RKL2's Y_{j-2} and k1): its rate and update, stored; returns its omega and centre-of-mass
        terms."""
        d = -dF_dphi(centre, lap, s2, ch_bulk, ch_grad, area_term, rep_coef)
        w = scalar(0.0)
        if wp.static(moves):
            d = d - (ux * g[0] + uy * g[1])
        if wp.static(spins):
            w = v[0] * g[1] - v[1] * g[0]
        if wp.static(update.stores_rate):
            store(rate_phi, k, d)
        new = scalar(0.0)
        if wp.static(update.advances):
            new = centre + h * d  # y0 is the stage input here (Stepper.launch_rate)
            store(out_phi, k, new)
        if wp.static(update.recurs):
            new = legendre(recurrence, centre, prev_k, y0_k, d, k1_k)
            store(out_phi, k, new)
        if wp.static(update == Update.CORRECT):
            new = scalar(0.5) * (y0_k + centre) + h * d
            # into y0 itself, in place (only this lane reads y0's node k): the new state where the patch
            # stays put, as it does in most steps; a patch that moves is shifted from a copy below
            store(moved_phi, k, new)
        com = vec4()
        if wp.static(update.ends_step):
            com = centre_terms(new, x, y, trig_x, trig_y)
        return w, com

    @wp.func
    def pair_of(j: int, r: int, c: int):
        """Whether a lane's node j = (r, c) has a partner node j + block this iteration (``Update.pairs_nodes``; a
        lane's last node may be alone), and the partner's (row, column): its own where it has none."""
        pair = j + block < nodes
        if wp.static(not update.pairs_nodes):
            pair = False
        rb, cb = next_node(r, c, dr, dc, P)
        return pair, wp.where(pair, rb, r), wp.where(pair, cb, c)

    @wp.func
    def node_inputs(k: int, r: int, c: int, site: int, phi: wp.array(dtype=scalar), sums: wp.array(dtype=acc.sums),
                    velocity: wp.array(dtype=acc.velocity), y0_phi: wp.array(dtype=scalar),
                    prev_phi: wp.array(dtype=scalar), k1_phi: wp.array(dtype=scalar)):
        """What node k = (r, c) at lattice ``site`` reads: its stencil neighbourhood, the tissue's sum phi^2 and
        velocity there, and y0, RKL2's Y_{j-2} and k1 at the node (zero where the update reads none)."""
        hood = neighbourhood(phi, k, r, c, P)
        s2 = load4(sums, site)[0]
        v = vec2()
        if wp.static(spins):
            v = load2(velocity, site)
        y0 = scalar(0.0)
        if wp.static(update == Update.CORRECT or update.recurs):
            y0 = load(y0_phi, k)
        prev = scalar(0.0)
        k1 = scalar(0.0)
        if wp.static(update.recurs):
            prev = load(prev_phi, k)
            k1 = load(k1_phi, k)
        return hood, s2, v, y0, prev, k1

    @wp.func
    def advance_pair(ka: int, pair: bool, r: int, c: int, rb: int, cb: int, site_a: int, site_b: int, x0: int, y0: int,
                     w: scalar, com: vec4, phi: wp.array(dtype=scalar), sums: wp.array(dtype=acc.sums),
                     velocity: wp.array(dtype=acc.velocity), y0_phi: wp.array(dtype=scalar),
                     prev_phi: wp.array(dtype=scalar), k1_phi: wp.array(dtype=scalar), ch_bulk: scalar,
                     ch_grad: scalar, area_term: scalar, rep_coef: scalar, ux: scalar, uy: scalar, h: scalar,
                     recurrence: vec4, trig_x: wp.array(dtype=vec2), trig_y: wp.array(dtype=vec2),
                     rate_phi: wp.array(dtype=scalar), out_phi: wp.array(dtype=scalar),
                     moved_phi: wp.array(dtype=scalar)):
        """Nodes ka = (r, c) and, if ``pair``, ka + block = (rb, cb) at lattice sites site_a and site_b: all loads of
        both before any store (the stores may alias the loads, so the compiler keeps them in order, and one node's
        loads alone leave the warps waiting on memory: docs/BENCHMARKS.md session 8), then each node's rate and
        update (``advance_node``); returns omega and the centre-of-mass sums with theirs added."""
        hood_a, s2_a, v_a, y0_a, prev_a, k1_a = node_inputs(ka, r, c, site_a, phi, sums, velocity, y0_phi, prev_phi,
                                                            k1_phi)
        if wp.static(update.pairs_nodes):
            kb = wp.where(pair, ka + block, ka)  # a lone last node reads its own again, not past the patch
            hood_b, s2_b, v_b, y0_b, prev_b, k1_b = node_inputs(kb, rb, cb, site_b, phi, sums, velocity, y0_phi,
                                                                prev_phi, k1_phi)
        dw, dcom = advance_node(ka, x0 + c, y0 + r, hood_a[0], laplacian(hood_a), gradient(hood_a), s2_a, v_a, y0_a,
                                prev_a, k1_a, ch_bulk, ch_grad, area_term, rep_coef, ux, uy, h, recurrence, trig_x,
                                trig_y, rate_phi, out_phi, moved_phi)
        w += dw
        com += dcom
        if wp.static(update.pairs_nodes):
            if pair:
                dw, dcom = advance_node(kb, x0 + cb, y0 + rb, hood_b[0], laplacian(hood_b), gradient(hood_b), s2_b,
                                        v_b, y0_b, prev_b, k1_b, ch_bulk, ch_grad, area_term, rep_coef, ux, uy, h,
                                        recurrence, trig_x, trig_y, rate_phi, out_phi, moved_phi)
                w += dw
                com += dcom
        return w, com

    @wp.func
    def new_node(base: int, k: int, r: int, c: int, in_place: bool, dx: int, dy: int, out_phi: wp.array(dtype=scalar),
                 moved_phi: wp.array(dtype=scalar)) -> scalar:
        """Node k = (r, c) of the patch at ``base`` in the new state, as the sums pass reads it: at the end of a
        step moved to its new origin (and stored there), else as this lane's first pass wrote it."""
        if wp.static(update.ends_step):
            if in_place:
                return load(moved_phi, k)  # this lane's own node, written above
            p = shifted(out_phi, base, r, c, dx, dy, P)
            store(moved_phi, k, p)
            return p
        return load(out_phi, k)  # this lane's own node, written above

    @wp.kernel(module="unique", module_options=module_options(), launch_bounds=launch_bounds(block, min_blocks))
    def rate_update(
        order: wp.array(dtype=wp.int32),  # the cell of each block, if ``ordered`` (warpcell.cell_order)
        phi: wp.array(dtype=scalar),
        theta: wp.array(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        Lx: int,
        Ly: int,
        area: wp.array(dtype=scalar),  # A_i of this state; where the kernel fills, then of the new state
        force: wp.array2d(dtype=scalar),
        torque: wp.array(dtype=scalar),
        sums: wp.array(dtype=acc.sums),  # this evaluation's tissue sums (sum phi^2 for the repulsion)
        velocity: wp.array(dtype=acc.velocity),  # and its tissue velocity (for omega)
        coefficients: wp.array2d(dtype=scalar),  # per cell (zeta, K, J, 8 gamma / lambda, 2 gamma lambda)
        area_coef: scalar,  # 4 mu / A0
        inv_A0: scalar,
        rep_coef: scalar,  # 2 kappa / lambda
        inv_xi: scalar,
        y0_phi: wp.array(dtype=scalar),  # the state at the start of the step (the corrector's; else the stage input)
        y0_theta: wp.array(dtype=scalar),
        h: scalar,
        recurrence: vec4,  # RKL2's (mu, nu, mu~ dt, gamma~ dt) (Update.LEGENDRE)
        prev_phi: wp.array(dtype=scalar),  # and its Y_{j-2}
        prev_theta: wp.array(dtype=scalar),
        k1_phi: wp.array(dtype=scalar),  # and its first stage's rate
        k1_theta: wp.array(dtype=scalar),
        trig_x: wp.array(dtype=vec2),  # (cos, sin)(2 pi x / Lx) and (2 pi y / Ly): the centre-of-mass tables
        trig_y: wp.array(dtype=vec2),
        n_threads: int,
        omega: wp.array(dtype=scalar),
        rate_phi: wp.array(dtype=scalar),
        rate_theta: wp.array(dtype=scalar),
        out_phi: wp.array(dtype=scalar),
        out_theta: wp.array(dtype=scalar),
        moved_phi: wp.array(dtype=scalar),  # at the end of a step: out_phi moved onto the new patch
        centre: wp.array2d(dtype=scalar),
        new_sums: wp.array(dtype=acc.sums),  # the next set of lattice sums (zero): the new state's sums go here
        new_sum_phi: wp.array(dtype=acc.sum_phi),
        old_sums: wp.array(dtype=acc.sums),  # the third set, last read by the previous evaluation: zeroed here
        old_sum_phi: wp.array(dtype=acc.sum_phi),
        old_velocity: wp.array(dtype=acc.velocity),
    ):
        if wp.static(ordered):
            i, lane = ordered_cell_and_lane(order, wp.tid(), block)
        else:
            i, lane = cell_and_lane(wp.tid(), block)
        # every lane reads the origin and area before the tile reductions below (block barriers), after which
        # lane 0 moves the origin and writes the new area
        x0 = origin[i, 0]
        y0 = origin[i, 1]
        row0 = origin[i, 2]
        ch_bulk = coefficients[i, 3]
        ch_grad = coefficients[i, 4]
        area_term = scalar(0.0)
        if wp.static(terms.area):
            area_term = area_coef * (scalar(1.0) - area[i] * inv_A0)
        ux = scalar(0.0)
        uy = scalar(0.0)
        if wp.static(moves):
            ux = force[i, 0] * inv_xi
            uy = force[i, 1] * inv_xi
        r0, c0 = patch_node(lane, P)
        base = i * nodes
        com = vec4()  # centre-of-mass sums
        w = scalar(0.0)  # omega_i
        r = r0
        c = c0
        # two nodes per iteration, a stride apart (``advance_pair``). A patch clear of the lattice's edge finds its
        # sites without the wrap (``stencil.patch_wraps``); RKL2's last stage keeps the one walk, as a second would
        # need 72 registers, past the 64 that eight blocks of 128 lanes per SM allow
        if wp.static(update.pairs_nodes) and not patch_wraps(x0, y0, P, Lx, Ly):
            corner = lattice_corner(x0, y0, row0, Lx)
            for j in range(lane, nodes, 2 * block):
                pair, rb, cb = pair_of(j, r, c)
                w, com = advance_pair(base + j, pair, r, c, rb, cb, corner + r * Lx + c, corner + rb * Lx + cb, x0, y0,
                                      w, com, phi, sums, velocity, y0_phi, prev_phi, k1_phi, ch_bulk, ch_grad,
                                      area_term, rep_coef, ux, uy, h, recurrence, trig_x, trig_y, rate_phi, out_phi,
                                      moved_phi)
                r, c = next_node(rb, cb, dr, dc, P)
        else:
            for j in range(lane, nodes, wp.static(2 * block if update.pairs_nodes else block)):
                pair, rb, cb = pair_of(j, r, c)
                w, com = advance_pair(base + j, pair, r, c, rb, cb, lattice_index(x0, y0, row0, r, c, Lx, Ly),
                                      lattice_index(x0, y0, row0, rb, cb, Lx, Ly), x0, y0, w, com, phi, sums, velocity,
                                      y0_phi, prev_phi, k1_phi, ch_bulk, ch_grad, area_term, rep_coef, ux, uy, h,
                                      recurrence, trig_x, trig_y, rate_phi, out_phi, moved_phi)
                r, c = next_node(rb, cb, dr, dc, P)
        if wp.static(clear):
            # the third set was last read by the previous evaluation: zero it for the next one to fill, site
            # by site over the whole lattice (a patch-node clear would write each site ~P^2 N / L^2 times)
            for site in range(wp.tid(), old_sums.shape[0], n_threads):
                clear_sums(site, old_sums, old_sum_phi, old_velocity)
        if wp.static(spins):
            w = wp.tile_sum(wp.tile(w))[0]  # every lane holds the block's sum
        # d theta_i / dt and the new angle, in every lane (the new state's Q needs it); read here, not at the
        # start (fewer live registers in the first pass), but before the area's reduction, after which
        # lane 0 writes the new angle (into y0_theta itself at the end of a step)
        dt_theta = scalar(0.0)
        if wp.static(terms.alignment):
            dt_theta = coefficients[i, 1] * torque[i]
        if wp.static(spins and terms.vorticity and terms.force):
            dt_theta = dt_theta + coefficients[i, 2] * w
        theta_new = scalar(0.0)
        if wp.static(update.advances):
            theta_new = theta[i] + h * dt_theta
        if wp.static(update == Update.CORRECT):
            theta_new = scalar(0.5) * (y0_theta[i] + theta[i]) + h * dt_theta
        if wp.static(update.recurs):
            theta_new = legendre(recurrence, theta[i], prev_theta[i], y0_theta[i], dt_theta, k1_theta[i])
        ox = x0
        oy = y0
        dx = int(0)
        dy = int(0)
        in_place = False  # the new phi already lies where the step leaves it: Heun's corrector, patch not moved
        if wp.static(update.ends_step):
            # the reduction is a block barrier: every lane's new phi is written and every read of the
            # origin and of moved_phi (Euler's stage input, RKL2's y0) is done, so the block may move its patch
            s = wp.tile_sum(wp.tile(com, preserve_type=True))[0]
            cx, cy, ox, oy, dx, dy = recentre_cell(s[0], s[1], s[2], s[3], x0, y0, Lx, Ly, P // 2)
            if lane == 0:
                origin[i, 0] = ox
                origin[i, 1] = oy
                centre[i, 0] = cx
                centre[i, 1] = cy
            if wp.static(update == Update.CORRECT):
                in_place = dx == 0 and dy == 0
                if not in_place:  # the same in every lane, so the barrier below is the whole block's
                    for j in range(lane, nodes, block):
                        store(out_phi, base + j, load(moved_phi, base + j))
                    wp.tile_sum(wp.tile(dx))  # a block barrier: the copy is complete before the shift reads it
        if wp.static(fills):
            # the new state's tissue sums and area, for the next evaluation: a second pass over the new patch
            # (at the end of a step moved to its new origin, as it is written to moved_phi)
            c2 = wp.cos(scalar(2.0) * theta_new)
            s2 = wp.sin(scalar(2.0) * theta_new)
            a = scalar(0.0)
            r = r0
            c = c0
            if patch_wraps(ox, oy, P, Lx, Ly):
                for j in range(lane, nodes, block):
                    p = new_node(base, base + j, r, c, in_place, dx, dy, out_phi, moved_phi)
                    add_node(new_sums, new_sum_phi, lattice_index(ox, oy, row0, r, c, Lx, Ly), p, c2, s2)
                    a += p * p
                    r, c = next_node(r, c, dr, dc, P)
            else:
                corner = lattice_corner(ox, oy, row0, Lx)
                for j in range(lane, nodes, block):
                    p = new_node(base, base + j, r, c, in_place, dx, dy, out_phi, moved_phi)
                    add_node(new_sums, new_sum_phi, corner + r * Lx + c, p, c2, s2)
                    a += p * p
                    r, c = next_node(r, c, dr, dc, P)
            a = wp.tile_sum(wp.tile(a))[0]
            if lane == 0:
                area[i] = a
        if lane == 0:
            if wp.static(spins):
                omega[i] = w
            if wp.static(update.stores_rate):
                rate_theta[i] = dt_theta
            if wp.static(fills):
                out_theta[i] = theta_new

    return rate_update
