"""Session 38's CPU probe of gamma = 0.01's patch-edge stops (README.md beside this file).

The figure scripts' paper scene at gamma = 0.01 (896 cells on 400^2, or the same packing on LATTICE^2), patch 53,
phi_max 2.5, Heun at DT, stepped until the monitor stops it or T_MAX; at a stop, the stopping cell's patch is
described (pieces above 0.5, area, extent, edge value) and saved as edge_cell_<zeta>_<dt>.npy here, to tell a
stretched body from one split into pieces:

    PYTHONPATH=. python docs/results/cpu-2026-12-21-session38/edge_probe.py 0.04 0.2 3000          # paper scene
    PYTHONPATH=. python docs/results/cpu-2026-12-21-session38/edge_probe.py 0.04 0.2 6000 128      # 92 cells
"""

import sys
import time
from pathlib import Path

import numpy as np
from scipy import ndimage

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "scripts" / "figures"))
import common  # noqa: E402

from warpcell.errors import StabilityError  # noqa: E402


def describe_cell(phi: np.ndarray) -> str:
    lab, n = ndimage.label(phi > 0.5, structure=np.ones((3, 3)))
    sizes = sorted(ndimage.sum(np.ones_like(phi), lab, range(1, n + 1)), reverse=True)
    ys, xs = np.nonzero(phi > 0.05)
    edge = np.concatenate([phi[0], phi[-1], phi[:, 0], phi[:, -1]])
    P = phi.shape[-1]
    return (f"pieces above 0.5 = {n}, their sizes {[int(v) for v in sizes[:4]]} nodes; max phi {phi.max():.2f}; "
            f"area sum phi^2 {np.sum(phi ** 2):.0f} (pi R^2 = {np.pi * 64:.0f}); phi > 0.05 spans "
            f"{np.ptp(xs) + 1} x {np.ptp(ys) + 1} of {P} x {P}; max at the edge {edge.max():.4f}")


def main(argv):
    zeta, dt, t_max = float(argv[0]), float(argv[1]), float(argv[2])
    options = ["--size", "paper", "--patch", "53", "--phi-max", "2.5", "--dt", str(dt)]
    if len(argv) > 3:
        options += ["--lattice", argv[3]]
    cfg = common.make_config(common.settings(common.parser("x").parse_args(options)), 0, zeta=zeta, gamma=0.01)
    t0 = time.time()
    sim = common.build(cfg)
    print(f"N={cfg['N']} L={cfg['L']} P={cfg['patch']} relaxed in {time.time() - t0:.0f} s", flush=True)
    while sim.time < t_max:
        try:
            sim.step(round(10.0 / dt))
        except StabilityError as e:
            print(f"stopped near t={sim.time:.1f}: {str(e)[:220]}", flush=True)
            phi = sim.state.phi.numpy()[e.cell]  # the cell's own patch: no periodic wrap to undo
            print(f"cell {e.cell}: {describe_cell(phi)}", flush=True)
            np.save(Path(__file__).resolve().parent / f"edge_cell_{zeta}_{dt}.npy", phi)
            return
        if round(sim.time) % 100 == 0:
            print(f"t={sim.time:.0f} ({time.time() - t0:.0f} s)", flush=True)
    print(f"ran to t={sim.time:.0f} without a stop ({time.time() - t0:.0f} s)")


if __name__ == "__main__":
    main(sys.argv[1:])
