"""Where a run's wall time goes: stepping, the output callbacks in the simulation's thread, and the
writer process's time per request (measured around each request in the parent's writer thread).

    python scripts/run_timing.py paper --device cuda [--set output.checkpoint_every=15000 ...] [--profile-start]

The stepping time includes waiting for the GPU; the callbacks' time is what the simulation's thread
spends copying frames and checkpoints off the device and handing them over (the GPU idles then);
"writer busy" is the sum of the requests' round trips, which overlap the stepping.
"""

from __future__ import annotations

import time

T_IMPORT = time.perf_counter()
T_BEGAN = time.time()  # epoch s: with the launch's and the exit's (date +%s.%N), the interpreter's start and exit

import argparse  # noqa: E402
import collections  # noqa: E402
import cProfile  # noqa: E402
import pstats  # noqa: E402
import tempfile  # noqa: E402

from warpcell import driver, output, simulation  # noqa: E402
from warpcell.scene import apply_overrides, load_preset  # noqa: E402
from warpcell.writer_process import WriterProcess  # noqa: E402

T_IMPORTED = time.perf_counter()


def timed(totals, key, f):
    def wrapper(*args, **kw):
        t = time.perf_counter()
        try:
            return f(*args, **kw)
        finally:
            n, s = totals[key]
            totals[key] = (n + 1, s + time.perf_counter() - t)

    return wrapper


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--profile-start", action="store_true", help="print where the start goes (cProfile, top 25)")
    args = ap.parse_args(argv)
    scene = apply_overrides(load_preset(args.scene), args.set)
    totals = collections.defaultdict(lambda: (0, 0.0))
    simulation.Simulation._advance = timed(totals, "stepping (Simulation._advance)", simulation.Simulation._advance)
    output.TrajectoryOutput.__call__ = timed(totals, "frames handed over (main thread)", output.TrajectoryOutput.__call__)
    output.Checkpointer.__call__ = timed(totals, "checkpoints handed over (main thread)", output.Checkpointer.__call__)
    call = WriterProcess.call

    def call_by_op(self, op, *rest):
        return timed(totals, f"writer busy: {op}", call)(self, op, *rest)

    WriterProcess.call = call_by_op
    with tempfile.TemporaryDirectory() as d:
        profile = cProfile.Profile() if args.profile_start else None
        t0 = time.perf_counter()
        if profile:
            profile.enable()
        sim = driver.start(scene, f"{d}/run.zarr", device=args.device)
        t1 = time.perf_counter()
        if profile:
            profile.disable()
            pstats.Stats(profile).sort_stats("cumulative").print_stats(25)
        driver.run_to_end(sim, scene)
        t2 = time.perf_counter()
    print(f"{args.scene} {' '.join(args.set)}: imports {T_IMPORTED - T_IMPORT:.2f} s, start (seed, relax, frame 0, "
          f"checkpoint 0) {t1 - t0:.2f} s, run {t2 - t1:.2f} s, store removed {time.perf_counter() - t2:.2f} s")
    for key, (n, s) in sorted(totals.items()):
        print(f"  {key:40s} {n:6d} calls {s:8.2f} s ({1e3 * s / max(n, 1):7.2f} ms each)")
    print(f"script began at {T_BEGAN:.3f}, main returned at {time.time():.3f} (epoch s; the rest of the process's life "
          "is its exit)", flush=True)


if __name__ == "__main__":
    main()
