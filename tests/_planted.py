"""Planted fields with known answers for the analysis tests (built here, never by the code under test).

Director fields with ±½ defects at chosen positions that are exactly periodic: e^{2iθ} is a
product of normalised Jacobi theta functions ϑ1 (one simple zero per defect, quasi-periodic),
times the linear phase that makes the product periodic in y; it is periodic in x because the
charges sum to zero.
"""

import numpy as np


def _theta1(u, q, terms=12):
    n = np.arange(terms)
    return 2 * np.sum(((-1.0) ** n * q ** ((n + 0.5) ** 2))[:, None]
                      * np.sin((2 * n + 1)[:, None] * u.ravel()[None, :]), axis=0).reshape(u.shape)


def _phase(z, z0, lx, ly):
    """Unit complex number with a simple, positively winding zero at z0 (quasi-periodic)."""
    q = np.exp(-np.pi * ly / lx)
    t = _theta1(np.pi * (z - z0) / lx, q)
    return t / np.abs(t)


def planted_director(shape, planted, psi0=0.0):
    """Director angle θ[y, x] of defects ``planted`` = [(x, y, k), ...] (k = ±½, Σk = 0).

    Returns (theta, psi): psi[j] is the orientation of defect j from the local form of the field,
    e^{2iθ} ≈ C_j e^{±iφ}: ψ = arg C_j for +½, arg C_j / 3 wrapped to (-π/3, π/3] for -½.
    """
    ly, lx = shape
    assert abs(sum(k for _, _, k in planted)) < 1e-12

    def field(z):
        f = np.full(z.shape, np.exp(2j * psi0))
        for x0, y0, k in planted:
            p = _phase(z, x0 + 1j * y0, lx, ly)
            f = f * (p if k > 0 else np.conj(p))
        return f

    # The linear phase e^{-icy} that cancels the product's phase jump between y = 0 and y = Ly.
    xs = np.array([0.3 * lx]) + 0.0j
    jump = np.angle(field(xs + 1j * ly) / field(xs))[0]
    c = jump / ly

    y, x = np.mgrid[0:ly, 0:lx].astype(float)
    f = field(x + 1j * y) * np.exp(-1j * c * y)
    theta = 0.5 * np.angle(f)

    psi = []
    for j, (x0, y0, k) in enumerate(planted):
        z0 = np.array([x0 + 1j * y0])
        cj = np.exp(2j * psi0) * np.exp(-1j * c * y0)
        for i, (x1, y1, k1) in enumerate(planted):
            if i != j:
                p = _phase(z0, x1 + 1j * y1, lx, ly)[0]
                cj = cj * (p if k1 > 0 else np.conj(p))
        a = np.angle(cj)
        psi.append(a if k > 0 else (a / 3 + np.pi / 3) % (2 * np.pi / 3) - np.pi / 3)
    return theta, np.array(psi)


def q_of(theta, magnitude=1.0):
    """Q components (Qxx, Qxy) of a director angle field."""
    return magnitude * np.cos(2 * theta), magnitude * np.sin(2 * theta)


def angle_diff(a, b, period=2 * np.pi):
    """Smallest signed difference a - b of angles defined modulo ``period``."""
    return (a - b + period / 2) % period - period / 2
