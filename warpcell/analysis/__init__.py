"""Observables of the paper on numpy fields (periodic boxes throughout)."""

from .coarse import coarse_grain
from .lattice import ddx, ddy, label_periodic, minimum_image, region_areas
from .nematic import bend_splay, bend_splay_density, director
from .topology import Defects, defects, winding
from .tracking import (Track, defect_density, defect_speeds, diffusion_exponent,
                       msd_from_creation, pair_creation_rate, track_defects)

__all__ = [
    "coarse_grain",
    "ddx", "ddy", "label_periodic", "minimum_image", "region_areas",
    "bend_splay", "bend_splay_density", "director",
    "Defects", "defects", "winding",
    "Track", "defect_density", "defect_speeds", "diffusion_exponent", "msd_from_creation",
    "pair_creation_rate", "track_defects",
]
