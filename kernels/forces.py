"""Per-cell integrals over the patch: interface force F_i, alignment torque tau_i, vorticity torque omega_i."""

import functools

import warp as wp

from . import stencil
from .stencil import wrap_once
from .terms import Terms


@functools.cache
def build(scalar, terms: Terms, nine_point: bool):
    _, _, gradient, _ = stencil.build(scalar, nine_point)

    @wp.kernel(module="unique")
    def force_and_torque(
        phi: wp.array3d(dtype=scalar),
        theta: wp.array(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        pressure: wp.array2d(dtype=scalar),
        Qxx: wp.array2d(dtype=scalar),
        Qxy: wp.array2d(dtype=scalar),
        nloop: int,
        zeta: scalar,
        inv_lambda: scalar,
        force: wp.array2d(dtype=scalar),
        torque: wp.array(dtype=scalar),
    ):
        """F_i = sum P grad phi_i + zeta Q . grad phi_i;  tau_i = (1/lambda) sum phi_i Q_i ^ Q."""
        i, r, t = wp.tid()
        Ly = pressure.shape[0]
        Lx = pressure.shape[1]
        y = wrap_once(origin[i, 1] + r, Ly)
        c2 = wp.cos(scalar(2.0) * theta[i])
        s2 = wp.sin(scalar(2.0) * theta[i])
        fx = scalar(0.0)
        fy = scalar(0.0)
        tq = scalar(0.0)
        for k in range(nloop):
            c = t * nloop + k
            x = wrap_once(origin[i, 0] + c, Lx)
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
        if wp.static(terms.force):
            wp.atomic_add(force, i, 0, fx)
            wp.atomic_add(force, i, 1, fy)
        if wp.static(terms.torque):
            wp.atomic_add(torque, i, tq * inv_lambda)

    @wp.kernel(module="unique")
    def vorticity_torque(
        phi: wp.array3d(dtype=scalar),
        origin: wp.array2d(dtype=wp.int32),
        vx: wp.array2d(dtype=scalar),
        vy: wp.array2d(dtype=scalar),
        nloop: int,
        omega: wp.array(dtype=scalar),
    ):
        """omega_i = sum (v_x d_y phi_i - v_y d_x phi_i): the tissue vorticity seen by cell i."""
        i, r, t = wp.tid()
        Ly = vx.shape[0]
        Lx = vx.shape[1]
        y = wrap_once(origin[i, 1] + r, Ly)
        w = scalar(0.0)
        for k in range(nloop):
            c = t * nloop + k
            x = wrap_once(origin[i, 0] + c, Lx)
            g = gradient(phi, i, r, c)
            w += vx[y, x] * g[1] - vy[y, x] * g[0]
        wp.atomic_add(omega, i, w)

    return force_and_torque, vorticity_torque
