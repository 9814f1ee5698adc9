"""Does a preset keep its cells intact?  Every 10 time units: smallest and median cell area, and the
largest |phi| on any patch edge (the monitor stops a run above numerics.edge_max); printed every
``--every`` time units as the extremes since the last line.

    python scripts/preset_areas.py paper --t-end 2500 [--device cuda] [--set cells.patch=47 ...]

Stops with the monitor's message if a cell dissolves or reaches its patch edge (docs/VALIDATION.md,
"paper preset", was measured with this).
"""

import argparse
import sys
import time

import numpy as np
import warp as wp

wp.config.log_level = 30

from warpcell import driver  # noqa: E402
from warpcell.errors import StabilityError  # noqa: E402
from warpcell.scene import apply_overrides, load_preset  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset")
    ap.add_argument("--t-end", type=float, default=2500.0)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--every", type=float, default=100.0, help="time units between printed lines")
    ap.add_argument("--set", nargs="+", action="extend", default=[], metavar="SECTION.KEY=VALUE",
                    help="scene overrides: several after one --set, or --set repeated")
    args = ap.parse_args(argv)
    scene = apply_overrides(load_preset(args.preset), [f"run.device={args.device}", *args.set])
    sim = driver.build_simulation(scene, args.device)
    dt, A0, t0 = sim.numerics.dt, sim.model.A0, time.time()
    print(f"{args.preset}: patch {sim.state.patch}, dt {dt:g}, {' '.join(args.set)}", flush=True)
    low, edge, next_line = np.inf, 0.0, args.every
    while sim.time < args.t_end - 1e-9:
        try:
            sim.step(round(10 / dt))
        except StabilityError as e:
            print("STOP", e, flush=True)
            return 1
        a = sim.cell_series()["area"]
        low = min(low, a.min() / A0)
        edge = max(edge, float(sim.stepper.health(sim.state)[:, 3].max()))
        if sim.time >= next_line - 1e-9:
            print(f"t={sim.time:.0f} min area {low:.3f} A0, median now {np.median(a) / A0:.3f}, max edge |phi| {edge:.2e}  "
                  f"wall {time.time() - t0:.0f}s", flush=True)
            low, edge, next_line = np.inf, 0.0, next_line + args.every
    return 0


if __name__ == "__main__":
    sys.exit(main())
