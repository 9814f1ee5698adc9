"""Callbacks of the simulation loop: trajectory frames, checkpoints and a progress line."""

from __future__ import annotations

import atexit
import os
import sys
import time
from concurrent.futures import Future, ThreadPoolExecutor

from warpcell import __version__
from warpcell.checkpoint import save_checkpoint
from warpcell.frame_writer import FrameWriterProcess
from warpcell.trajectory import TrajectoryWriter


class _FrameWriter:
    """The process's frame writer: a child process that stores the frames (``warpcell.frame_writer``),
    fed in order by one thread of this process, which waits for each reply so that the simulation's
    thread never does. One serves every ``TrajectoryOutput`` of the process (e.g. 100 replicas)."""

    def __init__(self):
        self.thread = ThreadPoolExecutor(1, thread_name_prefix="warpcell-frames")
        self.process = FrameWriterProcess()

    def submit(self, op: str, path: str, *args) -> Future:
        return self.thread.submit(self.process.call, op, path, *args)

    def close(self) -> None:
        self.thread.shutdown(wait=True)
        self.process.close()


_FRAME_WRITER: _FrameWriter | None = None


def _frame_writer() -> _FrameWriter:
    global _FRAME_WRITER
    if _FRAME_WRITER is None:
        _FRAME_WRITER = _FrameWriter()
    return _FRAME_WRITER


def _close_frame_writer() -> None:
    if _FRAME_WRITER is not None:
        _FRAME_WRITER.close()


def _forget_frame_writer() -> None:
    global _FRAME_WRITER
    _FRAME_WRITER = None  # a forked child has no copy of the parent's thread: it starts its own writer


os.register_at_fork(after_in_child=_forget_frame_writer)
atexit.register(_close_frame_writer)  # the child finishes what it was handed before this process exits


class TrajectoryOutput:
    """Appends the tissue fields and per-cell series of the current (checked) state as one frame.

    The frame is copied off the device at once; with ``background`` (the default) the process's frame
    writer stores it while the simulation steps on, at most ``MAX_PENDING`` frames of this output
    behind, in the order frames were handed over. The store then belongs to the writer's child process
    (``writer`` is trimmed and not used again). ``flush`` waits for the frames: ``Simulation.run``
    flushes before every checkpoint (so a checkpoint never names a step whose frames are not in the
    store) and when it returns or raises.
    """

    MAX_PENDING = 2

    def __init__(self, writer: TrajectoryWriter, background: bool = True):
        self.writer = writer
        self.last_step = writer.last_step
        self._server = _frame_writer() if background else None
        self._pending = []
        if self._server is not None:
            writer.trim()
            self._pending.append(self._server.submit("open", writer.path, writer.fsync))

    def __call__(self, sim) -> None:
        if self.last_step == sim.step_count:
            return  # this step's frame is already there (a resumed run starts on it)
        frame = (sim.time, sim.step_count, sim.tissue_fields(), sim.cell_series())
        self.last_step = sim.step_count
        if self._server is None:
            self.writer.append(*frame)
            return
        self._pending.append(self._server.submit("append", self.writer.path, *frame))
        while len(self._pending) > self.MAX_PENDING or (self._pending and self._pending[0].done()):
            self._pending.pop(0).result()  # re-raises a failed write here, in the simulation's thread

    def flush(self) -> None:
        """Wait until every frame handed over is in the store (re-raising a failed write), and trim the
        store's arrays to its frames (``TrajectoryWriter.trim``)."""
        if self._server is not None:
            self._pending.append(self._server.submit("trim", self.writer.path))
        while self._pending:
            self._pending.pop(0).result()
        if self._server is None:
            self.writer.trim()


class Checkpointer:
    """Writes a crash-safe checkpoint (``warpcell.checkpoint``) of the state and the scene."""

    checkpoints = True  # ``driver.write_checkpoints`` calls every callback that says so

    def __init__(self, directory: str, scene: dict):
        self.directory, self.scene = directory, scene

    def __call__(self, sim) -> None:
        meta = {"step": sim.step_count, "time": sim.time, "scene": self.scene, "warpcell_version": __version__,
                "dtype": sim.numerics.precision}
        save_checkpoint(self.directory, sim.checkpoint_arrays(), meta)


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
