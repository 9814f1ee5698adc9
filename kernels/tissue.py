"""Tissue fields on the full lattice: sums over cells (MODEL.md §4 step 1), the pressure and the stress.

Launch layout (same source on every device, see ``warpcell.stepper``): every patch kernel runs one
block of ``block`` threads per cell (``dim = N * block``); the lanes stride over the patch nodes, and
per-cell integrals (here A_i) are reduced with ``wp.tile_sum``, so an integral is one plain store
instead of P^2 contended atomics. On the serial CPU device ``block = 1``: one thread walks a patch.
The patch kernels are built for one P and block (compile-time constants, ``stencil.walk``).
Patch buffers and lattice fields are flat (``kernels/stencil.py``). The lattice accumulators are
``sums`` = (sum phi^2, sum phi^4, Qxx, Qxy) per site, one 4-vector, and ``velocity`` = (vx, vy), so a
node adds each with one vector reduction; sum phi is for output only. Their representation (float, or fixed
point in deterministic mode) is ``kernels/accumulators.py``.

Inside a time step the tissue sums of a new state are scattered by the rate kernel that writes it
(``kernels/rates.py``, with the same ``build_add_node``); ``tissue_sums`` here fills them where no rate
kernel did: for a state set from outside, after an output evaluation, and between RKL2 stages (the
invariant is in ``warpcell.stepper.Workspace``).
"""

import functools

import warp as wp

from . import access, accumulators, free_energy
from .stencil import cell_and_lane, lattice_index, next_node, patch_node, walk
from .terms import Terms, launch_bounds, module_options


@functools.cache
def build_clear(scalar, terms: Terms, deterministic: bool):
    """clear_sums(k, ...): zero, at flat lattice site k, every accumulator this term set uses."""
    acc = accumulators.build(scalar, deterministic)

    @wp.func
    def clear_sums(k: int, sums: wp.array(dtype=acc.sums), sum_phi: wp.array(dtype=acc.sum_phi),
                   velocity: wp.array(dtype=acc.velocity)):
        acc.clear4(sums, k)
        if wp.static(terms.diagnostics):
            acc.clear(sum_phi, k)
        if wp.static(terms.vorticity_torque):
            acc.clear2(velocity, k)

    return clear_sums


@functools.cache
def build_add_node(scalar, terms: Terms, deterministic: bool):
    """add_node(sums, sum_phi, site, p, c2, s2): add a node with phi_i = p and (cos, sin) 2 theta_i = (c2, s2)
    into the tissue sums at a site. One function for every kernel that scatters them: the same arithmetic."""
    acc = accumulators.build(scalar, deterministic)
    vec4 = wp.types.vector(length=4, dtype=scalar)

    @wp.func
    def add_node(sums: wp.array(dtype=acc.sums), sum_phi: wp.array(dtype=acc.sum_phi), site: int, p: scalar,
                 c2: scalar, s2: scalar):
        p2 = p * p
        acc.add4(sums, site, vec4(p2, p2 * p2, p * c2, p * s2))
        if wp.static(terms.diagnostics):
            acc.add(sum_phi, site, p)

    return add_node


@functools.cache
def build(scalar, terms: Terms, P: int, block: int, deterministic: bool = False, min_blocks: int = 0):
    """``deterministic``: fixed-point lattice sums (``kernels/accumulators.py``)."""
    options = module_options()
    nodes, dr, dc = walk(P, block)
    clear_sums = build_clear(scalar, terms, deterministic)
    _, pressure_at = free_energy.build(scalar, terms)
    add_node = build_add_node(scalar, terms, deterministic)
    load = access.build(scalar).load
    acc = accumulators.build(scalar, deterministic)

    @wp.kernel(module="unique", module_options=options, launch_bounds=launch_bounds(block, min_blocks))
    def tissue_sums(
        phi: wp.array(dtype=scalar),
        theta: wp.array(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        Lx: int,
        Ly: int,
        sums: wp.array(dtype=acc.sums),
        sum_phi: wp.array(dtype=acc.sum_phi),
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
        base = i * nodes
        a = scalar(0.0)
        for j in range(lane, nodes, block):
            p = load(phi, base + j)
            add_node(sums, sum_phi, lattice_index(x0, y0, row0, r, c, Lx, Ly), p, c2, s2)
            a += p * p
            r, c = next_node(r, c, dr, dc, P)
        total = wp.tile_sum(wp.tile(a))
        if lane == 0:
            area[i] = total[0]

    @wp.kernel(module="unique", module_options=options)
    def clear_tissue(sums: wp.array(dtype=acc.sums), sum_phi: wp.array(dtype=acc.sum_phi),
                     velocity: wp.array(dtype=acc.velocity)):
        """Zero every lattice accumulator this term set uses, in one launch instead of one memset each."""
        clear_sums(wp.tid(), sums, sum_phi, velocity)

    @wp.kernel(module="unique", module_options=options)
    def tissue_stress(
        sums: wp.array(dtype=acc.sums),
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
        s = acc.load4(sums, k)
        p = pressure_at(s[0], s[1], rep_coef)
        zeta = replica_zeta[k // (Lx * Ly)]
        pressure[k] = p
        sxx[k] = -p - zeta * s[2]
        sxy[k] = -zeta * s[3]
        syy[k] = -p + zeta * s[2]

    return clear_tissue, tissue_sums, tissue_stress
