"""Does a preset keep its cells intact?  Smallest and median cell area every 10 time units.

    python scripts/preset_areas.py paper 0.2 2500 [SECTION.KEY=VALUE ...]   # preset, dt, end time, overrides

Stops with the monitor's message if a cell dissolves or reaches its patch edge (docs/VALIDATION.md,
"paper preset", was measured with this on the CPU).
"""

import sys
import time

import numpy as np
import warp as wp

wp.config.log_level = 30

from warpcell import driver  # noqa: E402
from warpcell.errors import StabilityError  # noqa: E402
from warpcell.scene import apply_overrides, load_preset  # noqa: E402


def main() -> int:
    name, dt, t_end = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    scene = apply_overrides(load_preset(name), [f"numerics.dt={dt}", "run.device=cpu", *sys.argv[4:]])
    sim = driver.build_simulation(scene, "cpu")
    every, A0, t0 = round(10 / dt), sim.model.A0, time.time()
    while sim.time < t_end:
        try:
            sim.step(every)
        except StabilityError as e:
            print("STOP", e, flush=True)
            return 1
        a = sim.cell_series()["area"]
        i = int(np.argmin(a))
        print(f"t={sim.time:.0f} min area {a[i] / A0:.3f} A0 (cell {i}) median {np.median(a) / A0:.3f}  "
              f"wall {time.time() - t0:.0f}s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
