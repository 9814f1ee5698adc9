"""Where the time of one Fig. 5 sample goes: the steps between two samples, the output evaluation and its copy to
the host (``sim.tissue_fields``), the defects found on the host (numpy) and on the device (``DefectFinder``), and
v_rms. One run of fig5_defects.py's configuration at the largest |zeta| and gamma (the most defects), taken
``--t-warm`` time units into its turbulence first; the median of ``--repeats`` samples each.

    python scripts/sample_cost.py --size paper --device cuda --repeats 50
"""

import statistics
import sys
import time
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parent / "figures"))
import common  # noqa: E402
import fig5_defects  # noqa: E402

from warpcell import analysis as wa  # noqa: E402
from warpcell.analysis.defect_finder import DefectFinder  # noqa: E402


def main(argv=None):
    p = common.add_sweep_options(common.parser(__doc__.splitlines()[0]))
    p.add_argument("--repeats", type=int, default=20, help="samples timed (default 20)")
    p.add_argument("--t-warm", type=float, default=500.0, help="active time units run before timing (default 500)")
    args = p.parse_args(argv)
    s = common.settings(args, fig5_defects.OVERRIDES, options=common.SWEEP_OPTIONS)
    cfg = common.make_config(s, 0, zeta=max(s["zetas"]), gamma=max(s["gammas"]))
    print(common.describe(s), f"zeta={cfg['model']['zeta']:g} gamma={cfg['model']['gamma']:g}")
    sim = common.build(cfg)
    steps = round(cfg["sample_every"] / cfg["dt"])
    sim.step(round(args.t_warm / cfg["dt"]))
    finder = DefectFinder((cfg["L"], cfg["L"]), cfg["width"], cfg["device"])
    times = {k: [] for k in ("steps", "tissue_fields", "defects_host", "defects_device", "v_rms", "fig5 sample")}
    counts = []

    def timed(key, fn):
        t0 = time.perf_counter()
        out = fn()
        wp.synchronize_device(cfg["device"])
        times[key].append(time.perf_counter() - t0)
        return out

    for _ in range(args.repeats):
        timed("steps", lambda: sim.step(steps))
        fields = timed("tissue_fields", sim.tissue_fields)
        host = timed("defects_host", lambda: wa.defects(fields["Qxx"], fields["Qxy"], cfg["width"]))
        dev = timed("defects_device", lambda: finder(fields["Qxx"], fields["Qxy"]))
        assert np.array_equal(host.x, dev.x) and np.array_equal(host.y, dev.y), "the finders disagree"
        timed("v_rms", lambda: wa.v_rms(fields["vx"], fields["vy"]))
        timed("fig5 sample", lambda: fig5_defects.sample(sim, fields, sim.cell_series(), cfg))
        counts.append(len(host))
    print(f"{steps} steps a sample, {statistics.median(counts):.0f} defects a frame (median), on {cfg['device']}")
    for key, values in times.items():
        print(f"  {key:16s} {1e3 * statistics.median(values):8.2f} ms")


if __name__ == "__main__":
    main()
