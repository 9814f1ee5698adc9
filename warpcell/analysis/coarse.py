"""Periodic box average of tissue fields before directors, defects and correlations (MODEL.md §8).

The analysis behind the paper averages over a box of 24 nodes (about 3R); width 1 is no averaging.
"""

import numpy as np


def _box_kernel_hat(n, width):
    """Fourier transform of a centred 1-D box of ``width`` nodes on a ring of ``n`` nodes.

    An odd width covers nodes -h..h; an even width covers -h..h with half weight on both end
    nodes, so the box stays centred on the node (no half-node shift) and sums to ``width``.
    """
    h = width // 2
    kernel = np.zeros(n)
    np.add.at(kernel, np.arange(-h, h + 1) % n, 1.0)  # repeated nodes when width ~ n
    if width % 2 == 0:
        kernel[h % n] -= 0.5
        kernel[-h % n] -= 0.5
    return np.fft.fft(kernel / width).real  # real: the kernel is symmetric


def coarse_grain(field, width):
    """Periodic box average of ``field`` ([y, x]) over ``width`` x ``width`` nodes, via FFT."""
    field = np.asarray(field, dtype=float)
    width = int(width)
    ly, lx = field.shape
    if width < 1 or width > min(lx, ly):
        raise ValueError(f"coarse-graining width must be in 1..{min(lx, ly)}, got {width}")
    if width == 1:
        return field.copy()
    kx = _box_kernel_hat(lx, width)[: lx // 2 + 1]
    ky = _box_kernel_hat(ly, width)
    return np.fft.irfft2(np.fft.rfft2(field) * ky[:, None] * kx[None, :], s=field.shape)
