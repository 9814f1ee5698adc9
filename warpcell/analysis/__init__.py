"""Observables of the paper on numpy fields (periodic boxes throughout)."""

from .averaging import DefectAverage, defect_averaged_fields
from .coarse import coarse_grain
from .flow import (divergence, okubo_weiss, radial_correlation, v_rms, vortex_areas,
                   vorticity, vorticity_correlation, vorticity_length)
from .gaps import cell_area_distribution, empty_fraction, gap_areas
from .lattice import ddx, ddy, label_periodic, minimum_image, region_areas
from .nematic import bend_splay, bend_splay_density, director
from .plotting import plot_flow, plot_nematic, plot_phi, write_movie
from .report import analyze_store, plot_store
from .topology import Defects, defects, winding
from .tracking import (Track, defect_density, defect_speeds, diffusion_exponent,
                       msd_from_creation, pair_creation_rate, track_defects)

__all__ = [
    "DefectAverage", "defect_averaged_fields",
    "divergence", "okubo_weiss", "radial_correlation", "v_rms", "vortex_areas", "vorticity",
    "vorticity_correlation", "vorticity_length",
    "cell_area_distribution", "empty_fraction", "gap_areas",
    "coarse_grain",
    "ddx", "ddy", "label_periodic", "minimum_image", "region_areas",
    "bend_splay", "bend_splay_density", "director",
    "Defects", "defects", "winding",
    "plot_flow", "plot_nematic", "plot_phi", "write_movie",
    "analyze_store", "plot_store",
    "Track", "defect_density", "defect_speeds", "diffusion_exponent", "msd_from_creation",
    "pair_creation_rate", "track_defects",
]
