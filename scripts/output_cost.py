"""What one trajectory frame and one checkpoint of a scene cost on this machine's CPU and disk.

The writer process (``warpcell/writer_process.py``) stores both in one ordered queue, so a run whose
frames and checkpoints take longer to store than the GPU takes to step between them is bound by
this, not by the kernels. Prints the median of ``--repeat`` appends and saves, the save split into
fsync and the rest (checkpoint.py fsyncs every file and directory before it commits).

    python scripts/output_cost.py                 # the paper scene: 400^2 lattice, 896 cells, patch 45
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import numpy as np
import zarr

from warpcell import checkpoint
from warpcell.simulation import CELL_SERIES, TISSUE_FIELDS
from warpcell.trajectory import TrajectoryWriter


def median_ms(f, repeat: int) -> float:
    times = []
    for k in range(repeat):
        t = time.perf_counter()
        f(k)
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--L", type=int, default=400)
    ap.add_argument("--cells", type=int, default=896)
    ap.add_argument("--patch", type=int, default=45)
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--concurrency", type=int, nargs="+", default=[zarr.config.get("async.concurrency")],
                    help="zarr's async.concurrency values to time the frame append with")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    # smooth fields (compress like simulation output, unlike white noise)
    x = np.linspace(0, 8 * np.pi, args.L, dtype=np.float32)
    fields = {n: (np.sin(x[None, :] + k) * np.cos(x[:, None] - k)).astype(np.float32) for k, n in enumerate(TISSUE_FIELDS)}
    cells = {n: rng.random(args.cells, dtype=np.float32) for n in CELL_SERIES}
    r = np.hypot(*np.meshgrid(np.arange(args.patch) - args.patch // 2, np.arange(args.patch) - args.patch // 2))
    disc = (0.5 * (1 - np.tanh((r - 8) / 2))).astype(np.float32)
    arrays = {"phi": np.repeat(disc[None], args.cells, axis=0), "origin": np.zeros((args.cells, 3), np.int32),
              "theta": rng.random(args.cells, dtype=np.float32)}
    with tempfile.TemporaryDirectory(dir=os.environ.get("TMPDIR")) as d:
        w = TrajectoryWriter.create(os.path.join(d, "t.zarr"), args.L, args.L, args.cells,
                                    field_names=TISSUE_FIELDS, cell_names=CELL_SERIES)
        frame = {}
        for n, c in enumerate(args.concurrency):
            with zarr.config.set({"async.concurrency": c}):
                step0 = n * args.repeat
                frame[c] = median_ms(lambda k: w.append(float(step0 + k), step0 + k, fields, cells), args.repeat)
        ckpt = os.path.join(d, "checkpoints")
        save = median_ms(lambda k: checkpoint.save_checkpoint(ckpt, arrays, {"step": k}), args.repeat)
        fsync_tree, fsync_path = checkpoint._fsync_tree, checkpoint._fsync_path
        checkpoint._fsync_tree = checkpoint._fsync_path = lambda path: None
        unsynced = median_ms(lambda k: checkpoint.save_checkpoint(ckpt, arrays, {"step": 1000 + k}), args.repeat)
        checkpoint._fsync_tree, checkpoint._fsync_path = fsync_tree, fsync_path
    appends = ", ".join(f"{ms:.1f} ms (zarr async.concurrency {c})" for c, ms in frame.items())
    print(f"{args.cells} cells, {args.L}^2, patch {args.patch}: frame append {appends}; "
          f"checkpoint save {save:.1f} ms ({save - unsynced:.1f} ms of it fsync)")


if __name__ == "__main__":
    main()
