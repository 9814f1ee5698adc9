"""Frames are written on a background thread: a checkpoint never runs ahead of the stored frames,
the store equals a synchronous run's, and a failed write reaches the simulation's thread."""

import time

import numpy as np
import pytest
import zarr

from test_driver import assert_same_run, small_scene
from warpcell import driver, output
from warpcell.output import Checkpointer
from warpcell.trajectory import TrajectoryWriter, open_trajectory


def test_checkpoints_wait_for_slow_frames_and_the_store_equals_a_synchronous_run(tmp_path, monkeypatch):
    scene = small_scene()
    sync = str(tmp_path / "sync.zarr")
    monkeypatch.setattr(output.TrajectoryOutput.__init__, "__defaults__", (False,))  # synchronous writes
    sim = driver.start(scene, sync)
    assert driver.run_to_end(sim, scene)
    monkeypatch.undo()

    append, save = TrajectoryWriter.append, Checkpointer.__call__
    seen = []

    def slow_append(self, *args):
        time.sleep(0.05)  # the writer thread lags behind the stepping
        append(self, *args)

    def checking_save(self, sim):
        seen.append((sim.step_count, int(open_trajectory(self.directory.rsplit("/checkpoints", 1)[0]).step[-1])))
        save(self, sim)

    monkeypatch.setattr(TrajectoryWriter, "append", slow_append)
    monkeypatch.setattr(Checkpointer, "__call__", checking_save)
    store = str(tmp_path / "background.zarr")
    sim = driver.start(scene, store)
    assert driver.run_to_end(sim, scene)
    every = driver.steps_of(scene, scene["output"]["frame_every"], "frame_every")
    assert len(seen) > 3 and all(last == step - step % every for step, last in seen), seen  # no frame missing
    assert_same_run(sync, store)
    raw = zarr.open_group(store, mode="r")  # the flush at the end of the run trimmed the arrays to the frames
    assert raw["phi_sum"].shape[0] == raw["step"].shape[0] == raw.attrs["frames_complete"] == len(open_trajectory(store))


def test_a_failed_frame_write_is_raised_in_the_simulation_thread(tmp_path, monkeypatch):
    scene = small_scene()
    sim = driver.start(scene, str(tmp_path / "run.zarr"))

    def broken(self, *args):
        raise OSError("No space left on device")

    monkeypatch.setattr(TrajectoryWriter, "append", broken)
    with pytest.raises(OSError, match="No space left"):
        driver.run_to_end(sim, scene)
    assert np.isfinite(sim.time)
