"""Director, bend and splay of the tissue nematic field Q = Σ φ_i Q_i (MODEL.md §8, paper eqn 9)."""

import numpy as np

from .coarse import coarse_grain


def director(Qxx, Qxy):
    """Director angle θ = ½ atan2(Qxy, Qxx) in (-π/2, π/2]; n = (cos θ, sin θ), n ≡ -n."""
    return 0.5 * np.arctan2(Qxy, Qxx)


def _aligned_neighbour(nx, ny, shift, axis):
    """The neighbour's director rolled onto each node, flipped to the centre's sign (n ≡ -n)."""
    mx, my = np.roll(nx, shift, axis=axis), np.roll(ny, shift, axis=axis)
    sign = np.where(mx * nx + my * ny < 0.0, -1.0, 1.0)
    return sign * mx, sign * my


def bend_splay_density(Qxx, Qxy, width=1):
    """Per-node bend (∂x n_y - ∂y n_x)²/2 and splay (∇·n)²/2 of the director of Q.

    Q is first box-averaged over ``width`` nodes; derivatives are central differences taken
    after aligning each neighbour's n to the centre's sign, so the n ≡ -n jumps of θ do not count.
    """
    theta = director(coarse_grain(Qxx, width), coarse_grain(Qxy, width))
    nx, ny = np.cos(theta), np.sin(theta)
    xp = _aligned_neighbour(nx, ny, -1, 1)  # node x+1
    xm = _aligned_neighbour(nx, ny, 1, 1)   # node x-1
    yp = _aligned_neighbour(nx, ny, -1, 0)  # node y+1
    ym = _aligned_neighbour(nx, ny, 1, 0)   # node y-1
    dx_nx, dx_ny = 0.5 * (xp[0] - xm[0]), 0.5 * (xp[1] - xm[1])
    dy_nx, dy_ny = 0.5 * (yp[0] - ym[0]), 0.5 * (yp[1] - ym[1])
    bend = 0.5 * (dx_ny - dy_nx) ** 2
    splay = 0.5 * (dx_nx + dy_ny) ** 2
    return bend, splay


def bend_splay(Qxx, Qxy, width=1):
    """Total bend b and splay s of the tissue director (sums over the lattice), as floats."""
    bend, splay = bend_splay_density(Qxx, Qxy, width)
    return float(bend.sum()), float(splay.sum())
