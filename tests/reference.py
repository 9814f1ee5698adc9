"""An independent plain-NumPy implementation of MODEL.md's discrete equations, for the tests.

Every cell lives on the full lattice (no patches, no Warp): derivatives are ``np.roll`` stencils,
integrals are sums over the cell's window (the P x P region its patch covers), and phi_i is kept at
0 outside that window, which is what MODEL.md §3 prescribes.
"""

from __future__ import annotations

import numpy as np


def _lap5(f):
    return np.roll(f, 1, -1) + np.roll(f, -1, -1) + np.roll(f, 1, -2) + np.roll(f, -1, -2) - 4 * f


def _lap9(f):
    cross = np.roll(f, 1, -1) + np.roll(f, -1, -1) + np.roll(f, 1, -2) + np.roll(f, -1, -2)
    diag = sum(np.roll(np.roll(f, a, -1), b, -2) for a in (1, -1) for b in (1, -1))
    return (4 * cross + diag - 20 * f) / 6


def _grad5(f):
    return (np.roll(f, -1, -1) - np.roll(f, 1, -1)) / 2, (np.roll(f, -1, -2) - np.roll(f, 1, -2)) / 2


def _grad9(f):
    def shifted(dx, dy):  # f at (x + dx, y + dy)
        return np.roll(np.roll(f, -dx, -1), -dy, -2)

    gx = (4 * (shifted(1, 0) - shifted(-1, 0)) + shifted(1, 1) - shifted(-1, 1) + shifted(1, -1) - shifted(-1, -1)) / 12
    gy = (4 * (shifted(0, 1) - shifted(0, -1)) + shifted(1, 1) - shifted(1, -1) + shifted(-1, 1) - shifted(-1, -1)) / 12
    return gx, gy


class Reference:
    """State: phi (N, Ly, Lx), theta (N,), window origins (N, 2) = (x0, y0) of P x P windows."""

    def __init__(self, phi, theta, origin, P, p, nine_point=False):
        self.phi = np.array(phi, dtype=np.float64)
        self.theta = np.array(theta, dtype=np.float64)
        self.origin = np.array(origin, dtype=np.int64)
        self.P = P
        self.p = dict(p)
        self.N, self.Ly, self.Lx = self.phi.shape
        self.lap, self.grad = (_lap9, _grad9) if nine_point else (_lap5, _grad5)
        self.mask = self._mask(self.origin)
        self.phi *= self.mask

    def _mask(self, origin):
        m = np.zeros((self.N, self.Ly, self.Lx), dtype=bool)
        for i, (x0, y0) in enumerate(origin):
            rows = (y0 + np.arange(self.P)) % self.Ly
            cols = (x0 + np.arange(self.P)) % self.Lx
            m[i][np.ix_(rows, cols)] = True
        return m

    def rates(self, phi, theta):
        """Returns (dphi/dt, dtheta/dt, extras) for the state (phi, theta); MODEL.md §4."""
        p, m = self.p, self.mask
        R, lam, gamma, mu, kappa = p["R"], p["lambda"], p["gamma"], p["mu"], p["kappa"]
        xi, zeta, K, J = p["xi"], p["zeta"], p["K"], p["J"]
        A0 = np.pi * R * R
        area = np.sum(phi * phi, axis=(1, 2))
        c2, s2 = np.cos(2 * theta), np.sin(2 * theta)
        S2 = np.sum(phi * phi, axis=0)
        Qxx = np.einsum("i,iyx->yx", c2, phi)
        Qxy = np.einsum("i,iyx->yx", s2, phi)
        rep = (2 * kappa / lam) * phi * (S2[None] - phi * phi)
        dF = gamma * (8 * phi * (1 - phi) * (1 - 2 * phi) / lam - 2 * lam * self.lap(phi))
        dF -= (4 * mu / A0) * (1 - area / A0)[:, None, None] * phi
        dF += rep
        dF *= m
        pressure = np.sum(phi * rep, axis=0)
        gx, gy = self.grad(phi)
        Fx = np.sum(m * (pressure[None] * gx + zeta * (Qxx[None] * gx + Qxy[None] * gy)), axis=(1, 2))
        Fy = np.sum(m * (pressure[None] * gy + zeta * (Qxy[None] * gx - Qxx[None] * gy)), axis=(1, 2))
        tau = np.sum(m * phi * (c2[:, None, None] * Qxy[None] - s2[:, None, None] * Qxx[None]), axis=(1, 2)) / lam
        vx_c, vy_c = Fx / xi, Fy / xi
        vx = np.einsum("i,iyx->yx", vx_c, phi)
        vy = np.einsum("i,iyx->yx", vy_c, phi)
        omega = np.sum(m * (vx[None] * gy - vy[None] * gx), axis=(1, 2))
        dphi = (-dF - (vx_c[:, None, None] * gx + vy_c[:, None, None] * gy)) * m
        dtheta = K * tau + J * omega
        extras = dict(area=area, Fx=Fx, Fy=Fy, vx_c=vx_c, vy_c=vy_c, tau=tau, omega=omega, pressure=pressure,
                      Qxx=Qxx, Qxy=Qxy, vx=vx, vy=vy, phi_sum=phi.sum(axis=0))
        return dphi, dtheta, extras

    def step(self, dt, integrator="heun", stages=5):
        k1, l1, _ = self.rates(self.phi, self.theta)
        if integrator == "rkl2":  # Meyer, Balsara & Aslam (2014), eqs. for RKL2, written out here independently
            s = stages
            b = lambda j: 1 / 3 if j < 2 else (j * j + j - 2) / (2 * j * (j + 1))  # noqa: E731
            w1 = 4 / (s * s + s - 2)
            y0 = (self.phi, self.theta)
            l0 = (k1, l1)
            ym2 = y0
            ym1 = (self.phi + b(1) * w1 * dt * k1, self.theta + b(1) * w1 * dt * l1)
            for j in range(2, s + 1):
                mu, nu = (2 * j - 1) / j * b(j) / b(j - 1), -(j - 1) / j * b(j) / b(j - 2)
                lj = self.rates(*ym1)[:2]
                yj = tuple(mu * ym1[q] + nu * ym2[q] + (1 - mu - nu) * y0[q] + mu * w1 * dt * lj[q]
                           - (1 - b(j - 1)) * mu * w1 * dt * l0[q] for q in (0, 1))
                ym2, ym1 = ym1, yj
            self.phi, self.theta = ym1
        elif integrator == "heun":
            k2, l2, _ = self.rates(self.phi + dt * k1, self.theta + dt * l1)
            self.phi = self.phi + 0.5 * dt * (k1 + k2)
            self.theta = self.theta + 0.5 * dt * (l1 + l2)
        else:
            self.phi = self.phi + dt * k1
            self.theta = self.theta + dt * l1
        self._move_windows()

    def _move_windows(self):
        Lx, Ly, h = self.Lx, self.Ly, self.P // 2
        ax, ay = 2 * np.pi * np.arange(Lx) / Lx, 2 * np.pi * np.arange(Ly) / Ly
        wx, wy = self.phi.sum(axis=1), self.phi.sum(axis=2)
        cx = (np.arctan2(wx @ np.sin(ax), wx @ np.cos(ax)) * Lx / (2 * np.pi)) % Lx
        cy = (np.arctan2(wy @ np.sin(ay), wy @ np.cos(ay)) * Ly / (2 * np.pi)) % Ly
        self.origin = np.stack([(np.floor(cx + 0.5).astype(int) - h) % Lx, (np.floor(cy + 0.5).astype(int) - h) % Ly], 1)
        self.mask = self._mask(self.origin)
        self.phi *= self.mask
