"""The dynamic variables of a simulation, as device arrays: what a checkpoint must hold."""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import warp as wp

_GUARDED = weakref.WeakValueDictionary()  # address -> a patch_buffer's patches


def patch_buffer(N: int, P: int, scalar, device, values=None) -> wp.array:
    """Zeroed (or ``values``) patches (N, P, P) with P + 1 unused elements before and after them in memory. The
    stencil reads a node's neighbours without first testing whether they lie on its patch (``kernels/stencil.py``:
    it reads them, then masks off-patch ones to 0), so the first and last cells' edge nodes read up to P + 1
    elements past the patches: these, not whatever the allocator put there."""
    guard = P + 1
    whole = wp.zeros(N * P * P + 2 * guard, dtype=scalar, device=device)
    patches = whole[guard:guard + N * P * P].reshape((N, P, P))  # a view: it keeps ``whole`` alive
    if values is not None:
        patches.assign(np.ascontiguousarray(values))
    _GUARDED[patches.ptr] = patches
    return patches


def padded_patches(phi: np.ndarray, origin: np.ndarray, P: int, Lx: int, Ly: int) -> tuple[np.ndarray, np.ndarray]:
    """Patches (N, P0, P0) padded with zero nodes to an odd side P > P0 around the old ones, and their origins moved
    to match: every phi_i is unchanged on the lattice, only its patch edge moves out (new nodes are 0, as nodes
    entering a moved patch are, MODEL.md §3). Origins are (x0, y0) or placements (x0, y0, row0)."""
    d = (P - phi.shape[1]) // 2
    out = np.zeros((len(phi), P, P), phi.dtype)
    out[:, d:d + phi.shape[1], d:d + phi.shape[1]] = phi
    moved = np.array(origin, copy=True)
    moved[:, 0] = (moved[:, 0] - d) % Lx
    moved[:, 1] = (moved[:, 1] - d) % Ly
    return out, moved


def guarded(a: wp.array) -> bool:
    """Whether ``a`` (or a view of it at the same address) is a ``patch_buffer``: the stepper reads no other."""
    b = _GUARDED.get(a.ptr)
    return b is not None and b.size == a.size and b.dtype == a.dtype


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
            phi=patch_buffer(phi.shape[0], phi.shape[1], scalar, device, phi),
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
