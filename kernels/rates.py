"""Rates of change (MODEL.md §4.5) and the explicit updates that combine them (§5)."""

import functools

import warp as wp

from . import stencil
from .terms import Terms


@functools.cache
def build(scalar, terms: Terms, nine_point: bool):
    _, _, gradient, _ = stencil.build(scalar, nine_point)

    @wp.kernel(module="unique")
    def phase_rate(
        phi: wp.array3d(dtype=scalar),
        dF: wp.array3d(dtype=scalar),
        force: wp.array2d(dtype=scalar),
        inv_xi: scalar,
        nloop: int,
        rate: wp.array3d(dtype=scalar),
    ):
        """d phi_i / dt = -dF/dphi_i - v_i . grad phi_i."""
        i, r, t = wp.tid()
        ux = scalar(0.0)
        uy = scalar(0.0)
        if wp.static(terms.force):
            ux = force[i, 0] * inv_xi
            uy = force[i, 1] * inv_xi
        for k in range(nloop):
            c = t * nloop + k
            d = -dF[i, r, c]
            if wp.static(terms.force):
                g = gradient(phi, i, r, c)
                d = d - (ux * g[0] + uy * g[1])
            rate[i, r, c] = d

    @wp.kernel(module="unique")
    def angle_rate(
        torque: wp.array(dtype=scalar),
        omega: wp.array(dtype=scalar),
        coefficients: wp.array2d(dtype=scalar),  # per cell (zeta, K, J, ...)
        rate: wp.array(dtype=scalar),
    ):
        """d theta_i / dt = K tau_i + J omega_i."""
        i = wp.tid()
        d = scalar(0.0)
        if wp.static(terms.alignment):
            d = coefficients[i, 1] * torque[i]
        if wp.static(terms.vorticity and terms.force):
            d = d + coefficients[i, 2] * omega[i]
        rate[i] = d

    return phase_rate, angle_rate


@functools.cache
def build_updates(scalar):
    @wp.kernel(module="unique")
    def euler_update(y0: wp.array(dtype=scalar), k1: wp.array(dtype=scalar), dt: scalar, out: wp.array(dtype=scalar)):
        """out = y0 + dt k1 (Euler step, or Heun's predictor)."""
        j = wp.tid()
        out[j] = y0[j] + dt * k1[j]

    @wp.kernel(module="unique")
    def heun_update(
        y0: wp.array(dtype=scalar),
        k1: wp.array(dtype=scalar),
        k2: wp.array(dtype=scalar),
        half_dt: scalar,
        out: wp.array(dtype=scalar),
    ):
        """out = y0 + (dt/2)(k1 + k2) (Heun's corrector)."""
        j = wp.tid()
        out[j] = y0[j] + half_dt * (k1[j] + k2[j])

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

    return euler_update, heun_update, stage_update
