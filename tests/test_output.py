"""Frames are stored by a child process (``warpcell.frame_writer``): a checkpoint never runs ahead of
the stored frames, the store equals a synchronous run's, and a failed write or a dead writer reaches
the simulation's thread."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import zarr

from test_driver import assert_same_run, small_scene
from warpcell import driver, output
from warpcell.output import Checkpointer
from warpcell.trajectory import open_trajectory


def test_checkpoints_wait_for_the_frames_and_the_store_equals_a_synchronous_run(tmp_path, monkeypatch):
    scene = small_scene()
    sync = str(tmp_path / "sync.zarr")
    monkeypatch.setattr(output.TrajectoryOutput.__init__, "__defaults__", (False,))  # synchronous writes
    sim = driver.start(scene, sync)
    assert driver.run_to_end(sim, scene)
    monkeypatch.undo()

    save = Checkpointer.__call__
    seen = []

    def checking_save(self, sim):
        seen.append((sim.step_count, int(open_trajectory(self.directory.rsplit("/checkpoints", 1)[0]).step[-1])))
        save(self, sim)

    monkeypatch.setattr(Checkpointer, "__call__", checking_save)
    store = str(tmp_path / "background.zarr")
    sim = driver.start(scene, store)
    assert driver.run_to_end(sim, scene)
    every = driver.steps_of(scene, scene["output"]["frame_every"], "frame_every")
    assert len(seen) > 3 and all(last == step - step % every for step, last in seen), seen  # no frame missing
    assert_same_run(sync, store)
    raw = zarr.open_group(store, mode="r")  # the flush at the end of the run trimmed the arrays to the frames
    assert raw["phi_sum"].shape[0] == raw["step"].shape[0] == raw.attrs["frames_complete"] == len(open_trajectory(store))


def test_a_failed_frame_write_is_raised_in_the_simulation_thread(tmp_path):
    scene = small_scene()
    store = tmp_path / "run.zarr"
    sim = driver.start(scene, str(store))
    sim.flush_outputs()  # the writer process has opened the store
    shutil.rmtree(store / "phi_sum" / "c")
    (store / "phi_sum" / "c").write_text("not a directory")  # the next chunk cannot be stored
    with pytest.raises(OSError):
        driver.run_to_end(sim, scene)
    assert np.isfinite(sim.time)


def test_a_dead_writer_process_is_reported_in_one_line(tmp_path, monkeypatch):
    monkeypatch.setattr(output, "_FRAME_WRITER", None)  # a writer of this test's own
    scene = small_scene()
    sim = driver.start(scene, str(tmp_path / "run.zarr"))
    sim.flush_outputs()
    writer = output._frame_writer()
    writer.process._process.kill()
    with pytest.raises(RuntimeError, match=r"frame writer process died \(exit code -9\) while storing to .*run.zarr"):
        driver.run_to_end(sim, scene)
    writer.close()


def test_frames_are_stored_by_a_child_process_that_exits_with_its_parent(tmp_path):
    """The writer is a separate process (no GIL shared with the stepping) and closes cleanly."""
    script = f"""
import os
from test_driver import small_scene
from warpcell import driver, output
scene = small_scene()
sim = driver.start(scene, {str(tmp_path / "run.zarr")!r})
assert driver.run_to_end(sim, scene)
print(output._frame_writer().process._process.pid, os.getpid())
"""
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300,
                         cwd=os.path.dirname(__file__))
    assert run.returncode == 0, run.stderr
    child, parent = map(int, run.stdout.split()[-2:])  # after Warp's banner
    assert child != parent
    with pytest.raises(ProcessLookupError):
        os.kill(child, 0)  # gone: the parent's exit closed it
    scene = small_scene()
    frames = driver.steps_of(scene, scene["run"]["t_run"], "") // driver.steps_of(scene, scene["output"]["frame_every"], "")
    assert len(open_trajectory(str(tmp_path / "run.zarr"), verify=True)) == frames + 1
