"""Fields averaged around defects in each defect's own frame (paper Fig. 5e).

Around every defect of one charge, the flow and the nematic tensor are sampled on a square
window rotated by the defect's orientation ψ, and expressed in that rotated frame (vectors
turned by -ψ, Q by -2ψ), so that all comets point along +x before averaging.
"""

from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class DefectAverage:
    """Average fields on the window offsets ``s`` (the same along ξ and η): arrays [η, ξ]."""

    s: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    Qxx: np.ndarray
    Qxy: np.ndarray
    count: int


def defect_averaged_fields(found, vx, vy, Qxx, Qxy, half_width, charge=0.5):
    """Average v and Q over the ``charge`` defects of ``found`` in windows of ±``half_width`` nodes.

    Fields are sampled by periodic bilinear interpolation; window axis ξ is the defect's
    orientation ψ (its comet axis for +½, one arm for -½), η is ξ turned by +90°.
    """
    sel = found.of_charge(charge)
    s = np.arange(-half_width, half_width + 1, dtype=float)
    eta, xi = np.meshgrid(s, s, indexing="ij")
    shape = (s.size, s.size)
    if len(sel) == 0:
        nan = np.full(shape, np.nan)
        return DefectAverage(s, nan, nan.copy(), nan.copy(), nan.copy(), 0)

    c, sn = np.cos(sel.psi)[:, None, None], np.sin(sel.psi)[:, None, None]
    X = sel.x[:, None, None] + c * xi - sn * eta
    Y = sel.y[:, None, None] + sn * xi + c * eta

    def sample(f):
        return ndimage.map_coordinates(np.asarray(f, float), [Y.ravel(), X.ravel()], order=1,
                                       mode="grid-wrap").reshape(X.shape)

    ux, uy, qxx, qxy = sample(vx), sample(vy), sample(Qxx), sample(Qxy)
    c2, s2 = np.cos(2 * sel.psi)[:, None, None], np.sin(2 * sel.psi)[:, None, None]
    return DefectAverage(
        s=s,
        vx=np.mean(c * ux + sn * uy, axis=0),
        vy=np.mean(-sn * ux + c * uy, axis=0),
        Qxx=np.mean(c2 * qxx + s2 * qxy, axis=0),
        Qxy=np.mean(-s2 * qxx + c2 * qxy, axis=0),
        count=len(sel),
    )
