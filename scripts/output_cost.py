"""What one trajectory frame and one checkpoint of a scene cost on this machine's CPU and disk.

The writer process (``warpcell/writer_process.py``) stores both in one ordered queue, so a run whose
frames and checkpoints take longer to store than the GPU takes to step between them is bound by
this, not by the kernels. Prints the median of ``--repeat`` appends and saves, the save split into
fsync and the rest (checkpoint.py fsyncs every file and directory before it commits).

    python scripts/output_cost.py                 # the paper scene: 400^2 lattice, 896 cells, its patch
    python scripts/output_cost.py --codecs        # and the append with the frames' chunks left uncompressed
    python scripts/output_cost.py --no-stress     # a frame without sigma_xx/xy/yy (the scene key output.stress = false)
    python scripts/output_cost.py --sustained 301 # a paper run's 301 frames back to back: does the pace hold?
    python scripts/output_cost.py --through-writer 301 --device cuda   # and as a run hands them to its writer

``--codecs`` times what the append would cost if the store's frames were not Zstd-compressed: the chunk files
written raw, and raw with a CRC32C checksum (the integrity check Zstd's content checksum gives now). Neither is a
format warpcell writes (docs/FORMAT.md): the timing says what such a format change would buy.

``--through-writer`` hands frames to the process's writer as a run does (``warpcell.output``): each one's arrays
copied off the device into pinned memory behind an event, taken off by the writer's fetching thread and stored
by its child process. Its pace is what bounds a run whose GPU outpaces the writer; the appends above time the
child's part alone.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import numpy as np
import warp as wp
import zarr

from warpcell import checkpoint
from warpcell.device import resolve_device
from warpcell.output import TrajectoryOutput
from warpcell.scene import load_preset
from warpcell.simulation import CELL_SERIES, TISSUE_FIELDS
from warpcell.trajectory import STRESS_FIELDS, TrajectoryWriter
from warpcell.transfer import HostCopies


class Raw:
    """Chunk bytes as they are (the ``bytes`` codec alone)."""

    def encode(self, data: np.ndarray) -> bytes:
        return data.tobytes()


class RawCrc32c:
    """Chunk bytes and their CRC32C, little-endian (zarr v3's ``crc32c`` codec after ``bytes``)."""

    def encode(self, data: np.ndarray) -> bytes:
        import google_crc32c

        raw = data.tobytes()
        return raw + google_crc32c.value(raw).to_bytes(4, "little")


def median_ms(f, repeat: int) -> float:
    times = []
    for k in range(repeat):
        t = time.perf_counter()
        f(k)
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


class DeviceFrames:
    """Stands in for a ``Simulation`` before a ``TrajectoryOutput``: the same frame at every step, its arrays on
    ``device`` and copied off as ``Simulation.request_output`` copies them (``HostCopies``)."""

    def __init__(self, fields: dict, cells: dict, device: str):
        dev = resolve_device(device)
        self._fields = {k: wp.array(v, device=dev) for k, v in fields.items()}
        self._cells = {k: wp.array(v, device=dev) for k, v in cells.items()}
        self._copies = HostCopies(dev)
        self.step_count, self.time = 0, 0.0

    def request_output(self):
        names = list(self._fields)
        raw = self._copies.copy({**self._fields, **{f"cell_{c}": a for c, a in self._cells.items()}})
        return raw.then(lambda h: {"fields": {f: h[f] for f in names}, "cells": {c: h[f"cell_{c}"] for c in self._cells}})


def through_writer(d: str, fields: dict, cells: dict, frames: int, device: str) -> float:
    """Seconds a frame, over ``frames`` frames handed to the process's writer from ``device`` arrays."""
    source = DeviceFrames(fields, cells, device)
    Ly, Lx = next(iter(fields.values())).shape
    out = TrajectoryOutput.create(os.path.join(d, "lane.zarr"), Lx, Ly, len(cells["x"]), {}, dtype="float32",
                                  fields=list(fields), frames=frames)
    out.wait()
    t = time.perf_counter()
    for k in range(frames):
        source.step_count, source.time = k, float(k)
        out(source)
    out.wait()
    return (time.perf_counter() - t) / frames


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--L", type=int, default=400)
    ap.add_argument("--cells", type=int, default=896)
    ap.add_argument("--patch", type=int, default=load_preset("paper")["cells"]["patch"], help="default: the paper preset's")
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--concurrency", type=int, nargs="+", default=[zarr.config.get("async.concurrency")],
                    help="zarr's async.concurrency values to time the frame append with")
    ap.add_argument("--codecs", action="store_true", help="also time the append with uncompressed chunk files")
    ap.add_argument("--no-stress", action="store_true", help="frames without the stress fields (output.stress = false)")
    ap.add_argument("--sustained", type=int, default=0, metavar="FRAMES",
                    help="then append this many frames back to back and print the first and last tenth's mean")
    ap.add_argument("--through-writer", type=int, default=0, metavar="FRAMES",
                    help="then hand this many frames to the process's writer, as a run does, from --device arrays")
    ap.add_argument("--device", default="cpu", help="where --through-writer's arrays live (cpu, cuda)")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    # smooth fields (compress like simulation output, unlike white noise)
    x = np.linspace(0, 8 * np.pi, args.L, dtype=np.float32)
    names = [n for n in TISSUE_FIELDS if not (args.no_stress and n in STRESS_FIELDS)]
    fields = {n: (np.sin(x[None, :] + k) * np.cos(x[:, None] - k)).astype(np.float32) for k, n in enumerate(names)}
    cells = {n: rng.random(args.cells, dtype=np.float32) for n in CELL_SERIES}
    r = np.hypot(*np.meshgrid(np.arange(args.patch) - args.patch // 2, np.arange(args.patch) - args.patch // 2))
    disc = (0.5 * (1 - np.tanh((r - 8) / 2))).astype(np.float32)
    arrays = {"phi": np.repeat(disc[None], args.cells, axis=0), "origin": np.zeros((args.cells, 3), np.int32),
              "theta": rng.random(args.cells, dtype=np.float32)}
    with tempfile.TemporaryDirectory(dir=os.environ.get("TMPDIR")) as d:
        frames = len(args.concurrency) * args.repeat + 3 * args.repeat * args.codecs + args.sustained
        w = TrajectoryWriter.create(os.path.join(d, "t.zarr"), args.L, args.L, args.cells, field_names=names,
                                    cell_names=CELL_SERIES, frames=frames)  # room for them all, as a run's store has
        frame = {}
        for n, c in enumerate(args.concurrency):
            with zarr.config.set({"async.concurrency": c}):
                step0 = n * args.repeat
                frame[c] = median_ms(lambda k: w.append(float(step0 + k), step0 + k, fields, cells), args.repeat)
        codecs = {}
        if args.codecs:  # in turns, append by append: a store's later appends cost more than its first ones
            encodings = {"zstd": w._chunks._codec, "raw": Raw(), "raw + crc32c": RawCrc32c()}
            times = {label: [] for label in encodings}
            step = len(frame) * args.repeat
            for _ in range(args.repeat):
                for label, codec in encodings.items():
                    w._chunks._codec = codec  # the same files, other bytes in them
                    t = time.perf_counter()
                    w.append(float(step), step, fields, cells)
                    times[label].append(time.perf_counter() - t)
                    step += 1
            codecs = {label: 1e3 * statistics.median(ts) for label, ts in times.items()}
        sustained = []
        step = w.frames_complete
        for k in range(args.sustained):  # a run's worth: what a run pays, which the bursts above do not show
            t = time.perf_counter()
            w.append(float(step + k), step + k, fields, cells)
            sustained.append(time.perf_counter() - t)
        ckpt = os.path.join(d, "checkpoints")
        save = median_ms(lambda k: checkpoint.save_checkpoint(ckpt, arrays, {"step": k}), args.repeat)
        fsync_tree, fsync_path = checkpoint._fsync_tree, checkpoint._fsync_path
        checkpoint._fsync_tree = checkpoint._fsync_path = lambda path: None
        unsynced = median_ms(lambda k: checkpoint.save_checkpoint(ckpt, arrays, {"step": 1000 + k}), args.repeat)
        checkpoint._fsync_tree, checkpoint._fsync_path = fsync_tree, fsync_path
        lane = through_writer(d, fields, cells, args.through_writer, args.device) if args.through_writer else None
    appends = ", ".join(f"{ms:.1f} ms (zarr async.concurrency {c})" for c, ms in frame.items())
    print(f"{args.cells} cells, {args.L}^2, patch {args.patch}, {len(names)} fields: frame append {appends}; "
          f"checkpoint save {save:.1f} ms ({save - unsynced:.1f} ms of it fsync)")
    if codecs:
        print("frame append by chunk encoding: " + ", ".join(f"{label} {ms:.1f} ms" for label, ms in codecs.items()))
    if sustained:
        tenth = max(1, len(sustained) // 10)
        mb = sum(v.nbytes for v in (*fields.values(), *cells.values())) / 1e6
        print(f"{len(sustained)} appends back to back ({mb:.1f} MB of values each): {1e3 * statistics.mean(sustained):.1f} ms "
              f"a frame on average, first tenth {1e3 * statistics.mean(sustained[:tenth]):.1f} ms, last tenth "
              f"{1e3 * statistics.mean(sustained[-tenth:]):.1f} ms; {mb * len(sustained) / sum(sustained):.0f} MB/s")
    if lane is not None:
        print(f"{args.through_writer} frames through the process's writer from {args.device} arrays: {1e3 * lane:.1f} ms a frame")


if __name__ == "__main__":
    main()
