"""Callbacks of the simulation loop: trajectory frames, checkpoints and a progress line."""

from __future__ import annotations

import atexit
import os
import sys
import time
from concurrent.futures import Future, ThreadPoolExecutor, wait

from warpcell import __version__
from warpcell.trajectory import FIELD_NAMES, STRESS_FIELDS, TrajectoryWriter
from warpcell.transfer import Deferred
from warpcell.writer_process import WriterProcess, leaves, map_leaves, payload_bytes


class _Lane:
    """A child process (``warpcell.writer_process``) fed in order by two threads of this process: one takes each
    request's values off the device (its ``Deferred`` values, ``warpcell.transfer``: the copies out of pinned memory
    and a frame's assembly), the other hands the requests to the child and waits for each reply. So the next
    frame is copied while the child stores the last one, and the simulation's thread waits for neither."""

    def __init__(self, name: str):
        self.fetcher = ThreadPoolExecutor(1, thread_name_prefix=f"warpcell-{name}-fetch")
        self.thread = ThreadPoolExecutor(1, thread_name_prefix=f"warpcell-{name}")
        self.process = WriterProcess()

    def fetch(self, args: tuple) -> Future:
        """``args`` with their ``Deferred`` values resolved, on the fetching thread."""
        return self.fetcher.submit(map_leaves, args, lambda v: v.result() if isinstance(v, Deferred) else v)

    def call(self, op: str, path: str, fetched: Future):
        """The child's reply to a request whose arguments ``fetch`` resolves (its failure is the request's)."""
        return self.process.call(op, path, *fetched.result())

    def finish(self) -> None:
        """Wait until every request handed over is answered, then tell the child to exit."""
        self.thread.shutdown(wait=True)
        self.fetcher.shutdown(wait=True)
        self.process.stop()


class _Writer:
    """The process's writer: one lane for the trajectories' requests, one for checkpoints, so that the
    two stores' work overlaps. A checkpoint is written only after every trajectory request handed over
    before it has been stored (a checkpoint never names a step whose frames are missing), and not at
    all if a request for the trajectory it ``follows`` has failed (a frame of that run is missing;
    another run's failure does not stop it). One writer serves every output of the process (e.g. 100
    replicas).

    Requests may run ahead of the children by up to ``BUDGET`` bytes of data in all (at least one
    request): a slow store (a checkpoint's fsyncs) then delays the writer, not the stepping, as long as
    the children keep up on average; beyond it the simulation's thread waits for the oldest request."""

    BUDGET = 256 * 2**20

    def __init__(self):
        self.frames, self.checkpoints = _Lane("frames"), _Lane("checkpoints")
        self._last_frames: Future | None = None  # the trajectory lane's newest request
        self._failed: dict[str, BaseException] = {}  # trajectory path -> its first failed request's error
        self._queued: list[tuple[Future, int]] = []  # unanswered requests and their bytes, oldest first

    def submit(self, op: str, path: str, *args, follows: str | None = None) -> Future:
        """Hand a request over; a checkpoint names the trajectory it ``follows`` (None: none)."""
        lane = self.checkpoints if op == "checkpoint" else self.frames
        fetched = lane.fetch(args)
        if lane is self.checkpoints:
            future = lane.thread.submit(self._checkpoint, self._last_frames, follows, op, path, fetched)
        else:
            future = self._last_frames = lane.thread.submit(self._frames, op, path, fetched)
        size = payload_bytes(args) + sum(v.nbytes for v in leaves(args) if isinstance(v, Deferred))
        self._queued = [(f, n) for f, n in self._queued if not f.done()] + [(future, size)]
        while len(self._queued) > 1 and sum(n for _, n in self._queued) > self.BUDGET:
            wait([self._queued.pop(0)[0]])  # its result (or error) goes to the callback that made it
        return future

    def _frames(self, op: str, path: str, fetched: Future):
        try:
            return self.frames.call(op, path, fetched)
        except BaseException as e:
            self._failed.setdefault(path, e)  # before the request's future is done
            raise

    def _checkpoint(self, earlier: Future | None, follows: str | None, op: str, path: str, fetched: Future):
        """Store a checkpoint once the trajectory request before it (and so every one) is done, unless one
        for ``follows`` failed."""
        if earlier is not None:
            wait([earlier])
        if follows in self._failed:
            raise RuntimeError(f"not checkpointed: an earlier frame write failed ({self._failed[follows]})")
        return self.checkpoints.call(op, path, fetched)

    def close(self) -> None:
        """The frames first (a checkpoint may wait for them), then both children exit at once."""
        for lane in (self.frames, self.checkpoints):
            lane.finish()
        for lane in (self.frames, self.checkpoints):
            lane.process.wait()


_WRITER: _Writer | None = None


def _writer() -> _Writer:
    global _WRITER
    if _WRITER is None:
        _WRITER = _Writer()
    return _WRITER


def start_writer() -> None:
    """Start this process's writer now (its children import zarr as they start, 0.2-0.3 s on a 2-core CPU
    machine): the first frame or checkpoint handed over then need not wait for them."""
    _writer()


def close_writer() -> None:
    """Wait for this process's writer to store what it was handed, and let it exit."""
    if _WRITER is not None:
        _WRITER.close()


def _forget_writer() -> None:
    global _WRITER
    _WRITER = None  # a forked child has no copy of the parent's thread: it starts its own writer


os.register_at_fork(after_in_child=_forget_writer)
atexit.register(close_writer)  # the child finishes what it was handed before this process exits


class _Requests:
    """One callback's requests to the writer; a failed request is re-raised in the simulation's thread, at
    the callback's next request or at ``wait``."""

    def __init__(self):
        self.writer = _writer()
        self.pending: list[Future] = []

    def submit(self, op: str, path: str, *args, follows: str | None = None) -> None:
        self.pending.append(self.writer.submit(op, path, *args, follows=follows))
        while self.pending and self.pending[0].done():
            self.pending.pop(0).result()

    def wait(self) -> None:
        while self.pending:
            self.pending.pop(0).result()


def trajectory_fields(scene: dict) -> tuple[str, ...]:
    """The tissue fields a scene's trajectory stores: all, or without the stress (``output.stress = false``)."""
    return tuple(f for f in FIELD_NAMES if scene["output"]["stress"] or f not in STRESS_FIELDS)


class TrajectoryOutput:
    """Appends the tissue fields and per-cell series of the current (checked) state as one frame.

    The frame's copy off the device is queued at once (``Simulation.request_output``); with ``background``
    (the default) the process's writer waits for it and stores it while the simulation steps on (the
    store then belongs to the writer's child process: ``writer`` is trimmed and not used again).
    ``create`` makes a new store in the writer's child, so that this process need not import zarr.
    Only the store's fields travel to the writer (``trajectory_fields``). ``flush`` waits for the frames
    handed over.
    """

    def __init__(self, writer: TrajectoryWriter | None, background: bool = True):
        """``writer``: an open store (None only from ``create``, whose store the writer's child holds)."""
        self.writer = writer
        self.path = writer.path if writer is not None else None
        self.fields = writer.field_names if writer is not None else None
        self.last_step = writer.last_step if writer is not None else None
        self._requests = _Requests() if background else None
        if self._requests is not None and writer is not None:
            writer.trim()
            self._requests.submit("open", writer.path, writer.fsync)

    @classmethod
    def create(cls, path: str, Lx: int, Ly: int, N: int, attrs: dict, *, dtype: str, fields=FIELD_NAMES,
               overwrite: bool = False, frames: int = 0, background: bool = True) -> "TrajectoryOutput":
        """A new store (``TrajectoryWriter.create``) of the tissue ``fields`` with room for ``frames``, made by
        the writer's child process with ``background``, where it stays; a failure is raised at the next request,
        ``wait`` or ``flush``."""
        kwargs = {"dtype": dtype, "overwrite": overwrite, "field_names": list(fields), "frames": frames}
        if not background:
            return cls(TrajectoryWriter.create(path, Lx, Ly, N, attrs, **kwargs), background=False)
        out = cls(None)
        out.path, out.fields = path, tuple(fields)
        out._requests.submit("create", path, Lx, Ly, N, attrs, kwargs)
        return out

    def __call__(self, sim) -> None:
        if self.last_step == sim.step_count:
            return  # this step's frame is already there (a resumed run starts on it)
        output = sim.request_output()
        self.last_step = sim.step_count
        fields = output.then(lambda o: {f: o["fields"][f] for f in self.fields})
        if self._requests is None:
            self.writer.append(sim.time, sim.step_count, fields.result(), output.result()["cells"])
        else:
            self._requests.submit("append", self.path, sim.time, sim.step_count, fields,
                                  output.then(lambda o: o["cells"], 0))

    def wait(self) -> None:
        """Wait until every frame handed over is in the store (re-raising a failed write)."""
        if self._requests is not None:
            self._requests.wait()

    def flush(self) -> None:
        """``wait``, and trim the store's arrays to its frames (``TrajectoryWriter.trim``)."""
        if self._requests is None:
            self.writer.trim()
        else:
            self._requests.submit("trim", self.path)
            self._requests.wait()


class Checkpointer:
    """Writes a crash-safe checkpoint (``warpcell.checkpoint``) of the state and the scene.

    The state's copy off the device is queued at once (``Simulation.request_checkpoint``); the process's
    writer stores it after every frame handed over before it (``_Writer``), so a checkpoint never names
    a step whose frames are not in the store, and skips it once a frame of the trajectory at ``follows``
    (the run's store) has failed. ``flush`` waits for it."""

    checkpoints = True  # ``driver.write_checkpoints`` calls every callback that says so

    def __init__(self, directory: str, scene: dict, follows: str | None = None):
        self.directory, self.scene, self.follows = directory, scene, follows
        self._requests = _Requests()

    def __call__(self, sim) -> None:
        scene = self.scene
        if sim.patch != sim.numerics.patch_size(sim.model):  # grown (``patch_max``): resume on these
            scene = {**scene, "cells": {**scene["cells"], "patch": sim.patch}}
        meta = {"step": sim.step_count, "time": sim.time, "scene": scene, "warpcell_version": __version__,
                "dtype": sim.numerics.precision}
        self._requests.submit("checkpoint", self.directory, sim.request_checkpoint(), meta, follows=self.follows)

    def flush(self) -> None:
        self._requests.wait()


class Progress:
    """One self-overwriting line on a terminal: time, steps/s and ETA. Silent when stderr is not a terminal."""

    def __init__(self, total_steps: int, stream=None):
        self.total, self.stream = total_steps, stream or sys.stderr
        self.start = None
        self.enabled = self.stream.isatty()

    def __call__(self, sim) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.start is None:
            self.start = (now, sim.step_count)
            return
        done = sim.step_count - self.start[1]
        rate = done / max(now - self.start[0], 1e-9)
        eta = (self.total - sim.step_count) / rate if rate > 0 else float("inf")
        frac = sim.step_count / max(self.total, 1)
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r[{bar:<30}] t = {sim.time:10.1f}  {rate:8.1f} steps/s  ETA {eta:7.0f} s ")
        self.stream.flush()
        if sim.step_count >= self.total:
            self.stream.write("\n")
