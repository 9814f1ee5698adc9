"""``defects`` on a Warp device, for sampling a run every few steps: numpy fields in, the same ``Defects`` out.

The kernels are ``warpcell.kernels.defects``; ``tests/test_defect_finder.py`` holds them to ``topology.defects``.
Not imported by ``warpcell.analysis`` itself, which stays numpy only.
"""

import numpy as np
import warp as wp

from warpcell.kernels import defects as kernels

from .topology import Defects


class DefectFinder:
    """The ±½ defects of Q after a periodic box average of ``width`` nodes, on ``device``, for fields of ``shape``
    (Ly, Lx). Built once per lattice: it keeps its device arrays between frames."""

    def __init__(self, shape, width=1, device=None):
        ly, lx = (int(n) for n in shape)
        width = int(width)
        if width < 1 or width > min(lx, ly):
            raise ValueError(f"coarse-graining width must be in 1..{min(lx, ly)}, got {width}")
        self.shape, self.width = (ly, lx), width
        self.device = wp.get_device(device)
        self._q = wp.zeros((ly, lx), dtype=wp.vec2d, device=self.device)
        self._tmp = wp.zeros_like(self._q)
        self._count = wp.zeros(1, dtype=wp.int32, device=self.device)
        self._reserve(max(64, ly * lx // 64))

    def _reserve(self, capacity):
        """Room for ``capacity`` defects; a frame with more finds them again into a list that fits."""
        self._y, self._x = (wp.empty(capacity, dtype=wp.int32, device=self.device) for _ in range(2))
        self._charge, self._psi = (wp.empty(capacity, dtype=wp.float64, device=self.device) for _ in range(2))

    def __call__(self, Qxx, Qxy) -> Defects:
        if np.shape(Qxx) != self.shape or np.shape(Qxy) != self.shape:
            raise ValueError(f"fields of shape {np.shape(Qxx)} and {np.shape(Qxy)}; this finder is for {self.shape}")
        q = np.stack([np.asarray(Qxx, dtype=np.float64), np.asarray(Qxy, dtype=np.float64)], axis=-1)
        self._q.assign(q)
        if self.width > 1:
            args = (self.width // 2, int(self.width % 2 == 0), 1.0 / self.width)
            wp.launch(kernels.box_average, dim=self.shape, inputs=[self._q, 1, *args, self._tmp], device=self.device)
            wp.launch(kernels.box_average, dim=self.shape, inputs=[self._tmp, 0, *args, self._q], device=self.device)
        while True:
            self._count.zero_()
            wp.launch(kernels.find_defects, dim=self.shape,
                      inputs=[self._q, self._count, self._y, self._x, self._charge, self._psi], device=self.device)
            n = int(self._count.numpy()[0])
            if n <= self._y.shape[0]:
                break
            self._reserve(n)
        iy, ix, charge, psi = (a.numpy()[:n] for a in (self._y, self._x, self._charge, self._psi))
        order = np.lexsort((ix, iy))  # the host's order: row by row
        iy, ix = iy[order].astype(np.int64), ix[order].astype(np.int64)
        return Defects(x=ix + 0.5, y=iy + 0.5, charge=charge[order], psi=psi[order])
