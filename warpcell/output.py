"""Callbacks of the simulation loop: trajectory frames, checkpoints and a progress line."""

from __future__ import annotations

import sys
import time

from warpcell import __version__
from warpcell.checkpoint import save_checkpoint
from warpcell.trajectory import TrajectoryWriter


class TrajectoryOutput:
    """Appends the tissue fields and per-cell series of the current (checked) state as one frame."""

    def __init__(self, writer: TrajectoryWriter):
        self.writer = writer

    def __call__(self, sim) -> None:
        if self.writer.last_step == sim.step_count:
            return  # this step's frame is already there (a resumed run starts on it)
        self.writer.append(sim.time, sim.step_count, sim.tissue_fields(), sim.cell_series())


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
