"""The dynamic variables of a simulation, as device arrays: what a checkpoint must hold."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp


@dataclass
class State:
    """Per-cell patches phi (N, P, P) with their placements (N, 3) = (x0, y0, row0), the angles theta (N,),
    and the clock.  ``phi[i, r, c]`` lives on node ``((x0 + c) % Lx, (y0 + r) % Ly)`` of its replica's
    Lx x Ly lattice; independent replicas are stacked along y, replica b starting at row0 = b Ly."""

    phi: wp.array
    theta: wp.array
    origin: wp.array
    Lx: int
    Ly: int
    step: int = 0
    time: float = 0.0
    replicas: int = 1

    @property
    def n_cells(self) -> int:
        return self.phi.shape[0]

    @property
    def patch(self) -> int:
        return self.phi.shape[1]

    @classmethod
    def from_numpy(cls, phi, theta, origin, Lx, Ly, *, scalar, device, step=0, time=0.0, replicas=1) -> "State":
        origin = np.asarray(origin, dtype=np.int32)
        if origin.shape[1] == 2:  # one replica: row offset 0
            origin = np.concatenate([origin, np.zeros((len(origin), 1), np.int32)], axis=1)
        return cls(
            phi=wp.array(np.ascontiguousarray(phi), dtype=scalar, device=device),
            theta=wp.array(np.ascontiguousarray(theta), dtype=scalar, device=device),
            origin=wp.array(np.ascontiguousarray(origin, dtype=np.int32), dtype=wp.int32, device=device),
            Lx=int(Lx),
            Ly=int(Ly),
            step=int(step),
            time=float(time),
            replicas=int(replicas),
        )

    def cell_fields(self) -> np.ndarray:
        """Every phi_i on its replica's full lattice, shape (N, Ly, Lx)."""
        phi, origin = self.phi.numpy(), self.origin.numpy()
        P = self.patch
        out = np.zeros((self.n_cells, self.Ly, self.Lx), dtype=phi.dtype)
        for i, (x0, y0) in enumerate(origin[:, :2]):
            rows = (y0 + np.arange(P)) % self.Ly
            cols = (x0 + np.arange(P)) % self.Lx
            out[i][np.ix_(rows, cols)] = phi[i]
        return out
