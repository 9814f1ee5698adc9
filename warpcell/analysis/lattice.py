"""Periodic-lattice primitives shared by the observables: derivatives, minimum image, labelling.

Every field is a 2-D array indexed ``[y, x]`` with lattice spacing 1, periodic in both axes.
"""

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def ddx(f):
    """Central difference (f[x+1] - f[x-1]) / 2 along x (axis 1), periodic (MODEL.md §3)."""
    return 0.5 * (np.roll(f, -1, axis=1) - np.roll(f, 1, axis=1))


def ddy(f):
    """Central difference (f[y+1] - f[y-1]) / 2 along y (axis 0), periodic (MODEL.md §3)."""
    return 0.5 * (np.roll(f, -1, axis=0) - np.roll(f, 1, axis=0))


def minimum_image(d, box):
    """Wrap displacements ``d`` (last axis: x, y, ...) into [-L/2, L/2) for box lengths ``box``."""
    box = np.asarray(box, dtype=float)
    return d - box * np.floor(d / box + 0.5)


def label_periodic(mask):
    """Label 4-connected True regions of ``mask``, joining regions that meet across the edges.

    Returns (labels, n): labels is 0 outside the mask and 1..n inside, like ``ndimage.label``,
    but a region that wraps around the box carries one label.
    """
    labels, n = ndimage.label(mask)
    if n == 0:
        return labels, 0
    # Pairs of labels that touch across the periodic seams (x = Lx-1 | 0 and y = Ly-1 | 0).
    a = np.concatenate([labels[:, -1], labels[-1, :]])
    b = np.concatenate([labels[:, 0], labels[0, :]])
    keep = (a > 0) & (b > 0)
    a, b = a[keep], b[keep]
    graph = coo_matrix((np.ones(a.size), (a - 1, b - 1)), shape=(n, n))
    n_merged, root = connected_components(graph, directed=False)
    lookup = np.concatenate([[0], root + 1])
    return lookup[labels], n_merged


def region_areas(mask):
    """Areas (node counts) of the periodic 4-connected True regions of ``mask``."""
    labels, n = label_periodic(mask)
    return np.bincount(labels.ravel(), minlength=n + 1)[1:]
