"""How far above 1 does phi go while a seeded tissue relaxes?  MODEL.md §6 calls phi > 1.5 a blow-up; at the
paper's packing and gamma = 0.01 the passive relaxation goes past that and comes back, at any dt. This prints the
largest phi of any cell every ``--every`` time units, the range check off, for each (gamma, mu, dt) given, so a
reader can see whether a stop is the scheme's or the model's (docs/FIGURES.md, "gamma = 0.01").

    python scripts/relaxation_phi_peak.py --lattice 96 --gammas 0.01,0.05 --mus 10 --dts 0.2,0.1 [--device cuda]

The cells are the figure scripts' (common.BASE_MODEL, patch 49), at the paper's packing (896 on 400²); the
relaxation drops zeta, K and J.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent / "figures"))
import common  # noqa: E402  (the figure scripts' cells and list option)

from warpcell import Simulation  # noqa: E402
from warpcell.errors import StabilityError  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lattice", type=int, default=96, help="side L; the cell count keeps the paper's packing")
    ap.add_argument("--gammas", type=common.floats, default=[0.01, 0.05])
    ap.add_argument("--mus", type=common.floats, default=[10.0])
    ap.add_argument("--dts", type=common.floats, default=[0.2])
    ap.add_argument("--t-relax", type=float, default=200.0)
    ap.add_argument("--every", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--device", default="cpu")
    args = ap.parse_args(argv)
    n = round(896 * (args.lattice / 400) ** 2)
    print(f"{n} cells on {args.lattice}², relaxed {args.t_relax:g}; largest phi every {args.every:g} time units")
    for gamma in args.gammas:
        for mu in args.mus:
            for dt in args.dts:
                params = {**common.BASE_MODEL, "gamma": gamma, "mu": mu, "dt": dt, "integrator": "heun", "stencil": "5pt",
                          "precision": "float32", "patch": 49, "phi_min": -1e3, "phi_max": 1e3}
                sim = Simulation.seeded(n, args.lattice, args.lattice, params, seed=args.seed, device=args.device)
                t0, peaks, t = time.time(), [], 0.0
                while t < args.t_relax - 1e-9:
                    try:
                        sim.relax(args.every)
                    except StabilityError as e:
                        peaks.append(f"stopped: {str(e)[:80]}")
                        break
                    t += args.every
                    peaks.append(f"{float(np.max(sim.cell_fields())):.3g}")
                print(f"gamma={gamma:g} mu={mu:g} dt={dt:g}: {' '.join(peaks)} ({time.time() - t0:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
