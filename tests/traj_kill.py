"""Kill -9 trials for trajectory appends (used by tests/test_trajectory.py).

As a script: ``python tests/traj_kill.py STORE`` creates STORE and appends frames k = 0, 1, ...
forever, printing ``ready`` once and ``frame k`` after each append returns.
"""

from __future__ import annotations

import os
import sys

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LX, LY, N = 48, 40, 12


def frame(k: int):
    """(time, step, fields, cells) of frame k: known content derived from k."""
    sys.path.insert(0, REPO)
    from warpcell.trajectory import CELL_NAMES, FIELD_NAMES

    base = np.arange(LY * LX, dtype=np.float32).reshape(LY, LX) * 1e-3
    fields = {n: base + (k + 0.01 * i) for i, n in enumerate(FIELD_NAMES)}
    cells = {n: np.arange(N, dtype=np.float32) + (k + 0.1 * i) for i, n in enumerate(CELL_NAMES)}
    return 2.5 * k, 10 * k + 3, fields, cells


def check_frames(t, start: int = 0) -> None:
    """Assert that every frame of Trajectory t matches frame(k)."""
    for k in range(start, t.n_frames):
        time, step, fields, cells = frame(k)
        fr = t.frame(k)
        assert fr["time"] == time and fr["step"] == step, (k, fr["time"], fr["step"])
        for n, v in fields.items():
            assert np.array_equal(fr["fields"][n], v), (k, n)
        for n, v in cells.items():
            assert np.array_equal(fr["cells"][n], v), (k, n)


def writer(path: str) -> None:
    sys.path.insert(0, REPO)
    from warpcell.trajectory import TrajectoryWriter

    w = TrajectoryWriter.create(path, LX, LY, N, {"scene": {"lattice": {"Lx": LX, "Ly": LY}}})
    print("ready", flush=True)
    k = 0
    while True:
        w.append(*frame(k))
        print(f"frame {k}", flush=True)
        k += 1


if __name__ == "__main__":
    writer(sys.argv[1])
