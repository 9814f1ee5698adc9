"""Rates of change (MODEL.md §4.5) fused with the explicit updates built on them (§5).

The last kernel of an evaluation: per patch node d phi_i/dt = -dF/dphi_i - v_i . grad phi_i, and on
lane 0 of each cell d theta_i/dt = K tau_i + J omega_i, combined at once into the integrator's
update (``Update``), so a stage's rate never makes a round trip through memory unless a later stage
needs it. It also zeroes the lattice accumulators (every read of them in this evaluation is done;
the threads stride over the whole lattice, once per site), so the next evaluation needs no clearing
launch, and, when it writes the new state of a full step, it sums the centre of mass and
recentres the patch (MODEL.md §3).
"""

import functools
from enum import Enum

import warp as wp

from . import patches, stencil, tissue
from .stencil import cell_and_lane, patch_node
from .terms import Terms


class Update(Enum):
    """What the rate kernel writes, with y0 the state at the start of the step and k1 its first rate."""

    RATE = "rate"  # k = rate (RKL2 combines the stages itself)
    PREDICT = "predict"  # k1 = rate and y* = y0 + h rate (Heun's predictor)
    EULER = "euler"  # y_next = y0 + h rate
    CORRECT = "correct"  # y_next = y0 + h (k1 + rate) (Heun's corrector, h = dt / 2)

    @property
    def stores_rate(self) -> bool:
        return self in (Update.RATE, Update.PREDICT)

    @property
    def ends_step(self) -> bool:
        """The output is the new state of a full step: recentre its patches."""
        return self in (Update.EULER, Update.CORRECT)


@functools.cache
def build(scalar, terms: Terms, nine_point: bool, update: Update, clear: bool):
    """The fused rate-and-update kernel of one term set and update; ``clear`` zeroes the lattice sums."""
    _, _, gradient, _ = stencil.build(scalar, nine_point)
    centre_terms, recentre_cell = patches.build_centre(scalar)
    clear_sums = tissue.build_clear(scalar, terms)
    moves = terms.force
    vec4 = wp.types.vector(length=4, dtype=scalar)

    @wp.kernel(module="unique")
    def rate_update(
        phi: wp.array3d(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        Ly: int,
        dF: wp.array3d(dtype=scalar),
        force: wp.array2d(dtype=scalar),
        torque: wp.array(dtype=scalar),
        omega: wp.array(dtype=scalar),
        coefficients: wp.array2d(dtype=scalar),  # per cell (zeta, K, J, ...)
        inv_xi: scalar,
        y0_phi: wp.array3d(dtype=scalar),
        y0_theta: wp.array(dtype=scalar),
        k1_phi: wp.array3d(dtype=scalar),
        k1_theta: wp.array(dtype=scalar),
        h: scalar,
        cos_x: wp.array(dtype=scalar),  # cos/sin(2 pi x / Lx), cos/sin(2 pi y / Ly): the centre-of-mass tables
        sin_x: wp.array(dtype=scalar),
        cos_y: wp.array(dtype=scalar),
        sin_y: wp.array(dtype=scalar),
        n_threads: int,
        block: int,
        rate_phi: wp.array3d(dtype=scalar),
        rate_theta: wp.array(dtype=scalar),
        out_phi: wp.array3d(dtype=scalar),
        out_theta: wp.array(dtype=scalar),
        sum_phi2: wp.array2d(dtype=scalar),
        sum_phi: wp.array2d(dtype=scalar),
        Qxx: wp.array2d(dtype=scalar),
        Qxy: wp.array2d(dtype=scalar),
        pressure: wp.array2d(dtype=scalar),
        vx: wp.array2d(dtype=scalar),
        vy: wp.array2d(dtype=scalar),
        shift: wp.array2d(dtype=wp.int32),
        centre: wp.array2d(dtype=scalar),
    ):
        i, lane = cell_and_lane(wp.tid(), block)
        P = phi.shape[1]
        Lx = sum_phi2.shape[1]
        ux = scalar(0.0)
        uy = scalar(0.0)
        if wp.static(moves):
            ux = force[i, 0] * inv_xi
            uy = force[i, 1] * inv_xi
        sums = vec4()
        for j in range(lane, P * P, block):
            r, c = patch_node(j, P)
            d = -dF[i, r, c]
            if wp.static(moves):
                g = gradient(phi, i, r, c)
                d = d - (ux * g[0] + uy * g[1])
            if wp.static(update.stores_rate):
                rate_phi[i, r, c] = d
            new = scalar(0.0)
            if wp.static(update == Update.PREDICT or update == Update.EULER):
                new = y0_phi[i, r, c] + h * d
            if wp.static(update == Update.CORRECT):
                new = y0_phi[i, r, c] + h * (k1_phi[i, r, c] + d)
            if wp.static(update != Update.RATE):
                out_phi[i, r, c] = new
            if wp.static(update.ends_step):
                sums += centre_terms(new, origin[i, 0] + c, origin[i, 1] + r, cos_x, sin_x, cos_y, sin_y)
        if wp.static(clear):
            # every read of the lattice sums in this evaluation is done: zero them for the next one,
            # site by site over the whole lattice (a patch-node clear would write each site ~P^2 N / L^2 times)
            for k in range(wp.tid(), sum_phi2.shape[0] * Lx, n_threads):
                y = k // Lx
                clear_sums(y, k - y * Lx, sum_phi2, sum_phi, Qxx, Qxy, pressure, vx, vy)
        if wp.static(update.ends_step):
            # after the reduction every lane is past its loop: lane 0 may move this cell's origin
            s0 = wp.tile_sum(wp.tile(sums[0]))
            s1 = wp.tile_sum(wp.tile(sums[1]))
            s2 = wp.tile_sum(wp.tile(sums[2]))
            s3 = wp.tile_sum(wp.tile(sums[3]))
            if lane == 0:
                recentre_cell(i, s0[0], s1[0], s2[0], s3[0], Lx, Ly, P // 2, origin, shift, centre)
        if lane == 0:
            dt_theta = scalar(0.0)
            if wp.static(terms.alignment):
                dt_theta = coefficients[i, 1] * torque[i]
            if wp.static(terms.vorticity and terms.force):
                dt_theta = dt_theta + coefficients[i, 2] * omega[i]
            if wp.static(update.stores_rate):
                rate_theta[i] = dt_theta
            if wp.static(update == Update.PREDICT or update == Update.EULER):
                out_theta[i] = y0_theta[i] + h * dt_theta
            if wp.static(update == Update.CORRECT):
                out_theta[i] = y0_theta[i] + h * (k1_theta[i] + dt_theta)

    return rate_update


@functools.cache
def build_stage_update(scalar):
    @wp.kernel(module="unique")
    def stage_update(
        y1: wp.array(dtype=scalar),
        y2: wp.array(dtype=scalar),
        y0: wp.array(dtype=scalar),
        l1: wp.array(dtype=scalar),
        l0: wp.array(dtype=scalar),
        a: scalar,
        b: scalar,
        c: scalar,
        d: scalar,
        e: scalar,
        out: wp.array(dtype=scalar),
    ):
        """out = a y1 + b y2 + c y0 + d l1 + e l0 (a stage of the Runge-Kutta-Legendre recurrence)."""
        j = wp.tid()
        out[j] = a * y1[j] + b * y2[j] + c * y0[j] + d * l1[j] + e * l0[j]

    return stage_update
