"""Time the per-frame analysis on a 400x400 frame (the paper's lattice) on one CPU core.

Runs defects (width 24, as in the paper), bend/splay (width 24), Okubo–Weiss with vortex areas,
and the vorticity correlation with its length, on a smooth random frame with many defects.
Usage (from the repository root): OMP_NUM_THREADS=1 taskset -c 0 python scripts/bench_analysis.py [N]
"""

import sys
import time

import numpy as np

from warpcell.analysis import (bend_splay, coarse_grain, defects, okubo_weiss, vortex_areas,
                               vorticity_correlation, vorticity_length)


def frame(L=400, seed=0):
    rng = np.random.default_rng(seed)
    qxx, qxy, vx, vy = (coarse_grain(rng.normal(size=(L, L)), 9) for _ in range(4))
    return qxx, qxy, vx, vy


def analyse(qxx, qxy, vx, vy):
    found = defects(qxx, qxy, width=24)
    b, s = bend_splay(qxx, qxy, width=24)
    areas = vortex_areas(okubo_weiss(vx, vy))
    length = vorticity_length(*vorticity_correlation(vx, vy))
    return len(found), b, s, areas.size, length


def main(repeats=10):
    fields = frame()
    analyse(*fields)  # warm-up (imports, FFT plans)
    parts = {
        "defects(width=24)": lambda: defects(fields[0], fields[1], width=24),
        "bend_splay(width=24)": lambda: bend_splay(fields[0], fields[1], width=24),
        "okubo_weiss+vortex_areas": lambda: vortex_areas(okubo_weiss(fields[2], fields[3])),
        "vorticity_correlation+length": lambda: vorticity_length(
            *vorticity_correlation(fields[2], fields[3])),
        "all of the above": lambda: analyse(*fields),
    }
    for name, fn in parts.items():
        best = min(_time(fn) for _ in range(repeats))
        print(f"{name:30s} {best * 1e3:8.1f} ms (best of {repeats})")
    n, b, s, n_vortex, length = analyse(*fields)
    print(f"frame: {n} defects, b = {b:.1f}, s = {s:.1f}, {n_vortex} vortices, "
          f"vorticity length {length:.0f}")


def _time(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
