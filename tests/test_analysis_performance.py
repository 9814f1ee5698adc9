"""The per-frame analysis of a 400x400 frame (the paper's lattice) stays well under a second."""

import time

import numpy as np

from warpcell.analysis import (bend_splay, coarse_grain, defects, okubo_weiss, vortex_areas,
                               vorticity_correlation, vorticity_length)


def test_400x400_frame_analysis_under_one_second():
    rng = np.random.default_rng(0)
    qxx, qxy, vx, vy = (coarse_grain(rng.normal(size=(400, 400)), 9) for _ in range(4))
    t0 = time.perf_counter()
    found = defects(qxx, qxy, width=24)
    bend_splay(qxx, qxy, width=24)
    vortex_areas(okubo_weiss(vx, vy))
    vorticity_length(*vorticity_correlation(vx, vy))
    elapsed = time.perf_counter() - t0
    assert len(found) > 50  # a frame with work to do
    assert elapsed < 1.0
