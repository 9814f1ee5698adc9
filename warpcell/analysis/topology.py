"""Topological defects of the tissue director: charges from plaquette winding, positions, orientations.

MODEL.md §8: the winding of θ around each 2x2 loop of nodes (every step wrapped to (-π/2, π/2],
summed, over 2π) is the charge; the defect sits at the loop centre (x+½, y+½); its orientation
is ψ = (k/(1-k)) atan2(Σ(k ∂xQxy - ∂yQxx), Σ(∂xQxx + k ∂yQxy)).
"""

from dataclasses import dataclass

import numpy as np

from .coarse import coarse_grain
from .lattice import ddx, ddy
from .nematic import director

# The orientation sums run over the 4x4 nodes centred on the plaquette: symmetric about the
# defect's reported position, so the estimate of a planted defect carries no lattice bias.
_ORIENT_OFFSETS = np.arange(-1, 3)


@dataclass(frozen=True)
class Defects:
    """Defects of one frame: positions (x, y) in [0, L), charges ±½ and orientations ψ.

    ψ is the comet axis of a +½ defect (defined mod 2π) and one of the three arms of a -½
    defect (defined mod 2π/3, reported in (-π/3, π/3]).
    """

    x: np.ndarray
    y: np.ndarray
    charge: np.ndarray
    psi: np.ndarray

    def __len__(self):
        return self.x.size

    def of_charge(self, charge):
        """The subset with the given charge (+0.5 or -0.5)."""
        keep = self.charge == charge
        return Defects(self.x[keep], self.y[keep], self.charge[keep], self.psi[keep])

    @property
    def xy(self):
        """Positions as an (n, 2) array of (x, y)."""
        return np.column_stack([self.x, self.y])


def _wrap_half_pi(d):
    """Wrap director-angle steps into (-π/2, π/2] (n ≡ -n)."""
    return np.pi / 2 - np.mod(np.pi / 2 - d, np.pi)


def winding(theta):
    """Charge of every plaquette: array [y, x] for the loop (x,y)→(x+1,y)→(x+1,y+1)→(x,y+1).

    Each lattice edge's wrapped step is computed once and enters its two plaquettes with opposite
    signs, so the charges of a periodic lattice sum to zero exactly (and it takes two wraps, not four).
    """
    step_x = _wrap_half_pi(np.roll(theta, -1, axis=1) - theta)  # edge (x,y)→(x+1,y)
    step_y = _wrap_half_pi(np.roll(theta, -1, axis=0) - theta)  # edge (x,y)→(x,y+1)
    total = step_x + np.roll(step_y, -1, axis=1) - np.roll(step_x, -1, axis=0) - step_y
    return np.round(total / np.pi) / 2.0


def defects(Qxx, Qxy, width=1):
    """Find the ±½ defects of the director of Q after a periodic box average of ``width`` nodes.

    A box average (``width`` ≥ 3) removes the spurious ± pairs that noise makes on single
    plaquettes; the paper's analysis uses 24.
    """
    qxx, qxy = coarse_grain(Qxx, width), coarse_grain(Qxy, width)
    theta = director(qxx, qxy)
    charge_map = winding(theta)
    iy, ix = np.nonzero(charge_map)
    charge = charge_map[iy, ix]
    ly, lx = theta.shape

    # Orientation from the unit tensor (cos 2θ, sin 2θ): the formula is about the director
    # pattern, not the magnitude of Q, which varies with the local cell density.
    ux, uy = np.cos(2 * theta), np.sin(2 * theta)
    gx_xx, gy_xx, gx_xy, gy_xy = ddx(ux), ddy(ux), ddx(uy), ddy(uy)
    oy = (iy[:, None, None] + _ORIENT_OFFSETS[None, :, None]) % ly
    ox = (ix[:, None, None] + _ORIENT_OFFSETS[None, None, :]) % lx
    k = charge[:, None, None]
    num = (k * gx_xy[oy, ox] - gy_xx[oy, ox]).sum(axis=(1, 2))
    den = (gx_xx[oy, ox] + k * gy_xy[oy, ox]).sum(axis=(1, 2))
    psi = (charge / (1 - charge)) * np.arctan2(num, den)

    return Defects(x=ix + 0.5, y=iy + 0.5, charge=charge, psi=psi)
