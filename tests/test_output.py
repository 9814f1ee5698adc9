"""Frames are stored by a child process (``warpcell.frame_writer``): a checkpoint never runs ahead of
the stored frames, the store equals a synchronous run's, and a failed write or a dead writer reaches
the simulation's thread."""

import os
import shutil
import subprocess
import sys
import time

import socket
import threading
from multiprocessing.connection import Connection

import numpy as np
import pytest
import zarr

from test_driver import assert_same_run, small_scene
from traj_kill import LX, LY, N, frame
from warpcell import checkpoint, driver, output, writer_process
from warpcell.trajectory import TrajectoryWriter, open_trajectory
from warpcell.transfer import Deferred


def test_the_store_equals_a_synchronous_run(tmp_path, monkeypatch):
    scene = small_scene()
    sync = str(tmp_path / "sync.zarr")
    monkeypatch.setitem(output.TrajectoryOutput.create.__func__.__kwdefaults__, "background", False)  # in-process writes
    sim = driver.start(scene, sync)
    assert driver.run_to_end(sim, scene)
    monkeypatch.undo()

    store = str(tmp_path / "background.zarr")
    sim = driver.start(scene, store)
    assert driver.run_to_end(sim, scene)
    assert_same_run(sync, store)
    raw = zarr.open_group(store, mode="r")  # the flush at the end of the run trimmed the arrays to the frames
    assert raw["phi_sum"].shape[0] == raw["step"].shape[0] == raw.attrs["frames_complete"] == len(open_trajectory(store))


def test_the_writer_stores_a_checkpoint_after_the_frames_handed_over_before_it(tmp_path, monkeypatch):
    """The child serves requests in order: a checkpoint never names a step whose frames are not stored,
    however far the requests run ahead of the replies (here: all sent before the first reply is read)."""
    store = str(tmp_path / "t.zarr")
    TrajectoryWriter.create(store, LX, LY, N).close()
    seen = []
    monkeypatch.setattr(checkpoint, "save_checkpoint", lambda d, arrays, meta: seen.append(
        (meta["step"], open_trajectory(store).step[-1])))
    mine, theirs = socket.socketpair()
    server = threading.Thread(target=writer_process._serve, args=(Connection(theirs.detach()), None, os.getppid()))
    server.start()
    conn = Connection(mine.detach())
    requests = [("open", store, False)]
    for step in range(1, 13):
        requests.append(("append", store, *frame(step)))
        if step % 4 == 0:
            requests.append(("checkpoint", str(tmp_path / "ck"), {}, {"step": frame(step)[1]}))
    for r in requests:
        conn.send(r)
    replies = [conn.recv() for _ in requests]
    conn.send(None)
    server.join()
    assert all(ok for ok, _ in replies), replies
    assert seen == [(frame(k)[1], frame(k)[1]) for k in (4, 8, 12)]


def test_the_writer_closes_its_stores_quietly_when_the_parent_dies_with_replies_unread(tmp_path):
    """kill -9 of the run leaves the writer's last replies unread, so its next read is a connection reset, not an
    end of file: it must close its stores as at an end of file, with no traceback."""
    store = str(tmp_path / "t.zarr")
    TrajectoryWriter.create(store, LX, LY, N).close()
    mine, theirs = socket.socketpair()
    conn = Connection(mine.detach())
    failed = []
    server = threading.Thread(target=lambda: _record_failure(failed, writer_process._serve,
                                                             Connection(theirs.detach()), None, os.getppid()))
    server.start()
    conn.send(("open", store, False))
    assert conn.recv()[0]
    conn.send(("append", store, *frame(1)))
    assert conn.poll(30)  # the frame is stored and its reply sent; it stays unread
    conn.close()
    server.join(10)
    assert not server.is_alive() and failed == []
    assert open_trajectory(store).step.tolist() == [frame(1)[1]]


def _record_failure(failed, fn, *args):
    try:
        fn(*args)
    except BaseException as e:
        failed.append(e)


def test_a_failed_frame_write_is_raised_in_the_simulation_thread(tmp_path):
    scene = small_scene()
    store = tmp_path / "run.zarr"
    sim = driver.start(scene, str(store))
    sim.flush_outputs()  # the writer process has opened the store
    shutil.rmtree(store / "phi_sum")
    (store / "phi_sum").write_text("not a directory")  # the next chunk cannot be stored
    with pytest.raises(OSError):
        driver.run_to_end(sim, scene)
    assert np.isfinite(sim.time)


def test_a_dead_writer_process_is_reported_in_one_line(tmp_path, monkeypatch):
    monkeypatch.setattr(output, "_WRITER", None)  # a writer of this test's own
    scene = small_scene()
    sim = driver.start(scene, str(tmp_path / "run.zarr"))
    sim.flush_outputs()
    writer = output._writer()
    writer.frames.process._process.kill()
    with pytest.raises(RuntimeError, match=r"writer process died \(exit code -9\) while storing to .*run.zarr"):
        driver.run_to_end(sim, scene)
    writer.close()


def test_frames_and_checkpoints_are_stored_by_child_processes_that_exit_with_their_parent(tmp_path):
    """The writers are separate processes (no GIL shared with the stepping) and close cleanly."""
    script = f"""
import os
from test_driver import small_scene
from warpcell import driver, output
scene = small_scene()
sim = driver.start(scene, {str(tmp_path / "run.zarr")!r})
assert driver.run_to_end(sim, scene)
w = output._writer()
print(w.frames.process.pid, w.checkpoints.process.pid, os.getpid())
"""
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300,
                         cwd=os.path.dirname(__file__))
    assert run.returncode == 0, run.stderr
    *children, parent = map(int, run.stdout.split()[-3:])  # after Warp's banner
    assert parent not in children and len(set(children)) == 2
    for child in children:
        with pytest.raises(ProcessLookupError):
            os.kill(child, 0)  # gone: the parent's exit closed it
    scene = small_scene()
    frames = driver.steps_of(scene, scene["run"]["t_run"], "") // driver.steps_of(scene, scene["output"]["frame_every"], "")
    assert len(open_trajectory(str(tmp_path / "run.zarr"), verify=True)) == frames + 1


def test_requests_run_ahead_of_the_writer_by_at_most_its_byte_budget(tmp_path, monkeypatch):
    monkeypatch.setattr(output, "_WRITER", None)  # a writer of this test's own
    monkeypatch.setattr(output._Writer, "BUDGET", 1)  # every frame is over it: one request in flight at most
    submit, ahead = output._Writer.submit, []

    def counting_submit(self, *args, **kw):
        future = submit(self, *args, **kw)
        ahead.append(sum(not f.done() for f, _ in self._queued))
        return future

    monkeypatch.setattr(output._Writer, "submit", counting_submit)
    scene = small_scene()
    sim = driver.start(scene, str(tmp_path / "run.zarr"))
    assert driver.run_to_end(sim, scene)
    output._writer().close()
    assert len(ahead) > 5 and max(ahead) == 1


class _FakeProcess:
    """Stands in for a WriterProcess: records when each request starts and ends; appends are slow."""

    log: list = []

    def call(self, op, path, *args):
        start = time.perf_counter()
        time.sleep(0.05 if op == "append" else 0.0)
        if op == "append" and args[1] == 30:
            raise OSError("disk full")
        self.log.append((op, args[1] if op == "append" else args[-1]["step"], start, time.perf_counter()))

    def stop(self):
        pass

    def wait(self):
        pass


def test_a_checkpoint_waits_for_the_frames_before_it_and_is_skipped_after_a_failed_one(monkeypatch):
    monkeypatch.setattr(output, "WriterProcess", _FakeProcess)
    monkeypatch.setattr(_FakeProcess, "log", [])
    writer = output._Writer()
    frames = [writer.submit("append", "t", float(k), k, {}, {}) for k in (10, 20)]
    first = writer.submit("checkpoint", "ck", {}, {"step": 20}, follows="t")
    first.result()
    assert all(f.done() for f in frames)
    (_, _, _, end20), = [e for e in _FakeProcess.log if e[:2] == ("append", 20)]
    (_, _, start, _), = [e for e in _FakeProcess.log if e[0] == "checkpoint"]
    assert start >= end20  # the checkpoint began after the last frame before it was stored
    writer.submit("append", "t", 30.0, 30, {}, {})
    with pytest.raises(RuntimeError, match="not checkpointed: an earlier frame write failed"):
        writer.submit("checkpoint", "ck", {}, {"step": 30}, follows="t").result()
    writer.submit("checkpoint", "other", {}, {"step": 30}, follows="u").result()  # another run's store is not stopped
    writer.close()


def test_the_writer_fetches_a_frames_values_while_its_child_stores_the_frame_before(monkeypatch):
    """One thread takes a frame's values off the device (its ``Deferred`` values) while another waits for the
    child to store the frame before: the copies out of pinned memory do not add to the child's time a frame."""
    fetched = threading.Event()

    class Process(_FakeProcess):
        def call(self, op, path, *args):
            if args[1] == 10:  # the first frame is stored only once the second's values are fetched
                assert fetched.wait(5), "the second frame's values were fetched only after the first was stored"
            return super().call(op, path, *args)

    monkeypatch.setattr(output, "WriterProcess", Process)
    monkeypatch.setattr(_FakeProcess, "log", [])
    writer = output._Writer()
    first = writer.submit("append", "t", 1.0, 10, {}, {})
    second = writer.submit("append", "t", 2.0, 20, Deferred(lambda: fetched.set() or {}, 0), {})
    first.result()
    second.result()
    writer.close()
    assert [e[:2] for e in _FakeProcess.log] == [("append", 10), ("append", 20)]


def test_arrays_travel_through_the_shared_buffer_bit_for_bit_and_it_grows(tmp_path):
    """Every numeric array of a request (any dtype, 0-d, empty, strided, nested in dicts and tuples)
    reaches the child intact through the shared buffer, which is replaced by a larger one when a
    request needs more."""
    rng = np.random.default_rng(1)
    small = {"a": rng.random((3, 5)), "b": (np.ones(4, np.int32), np.array(2.5, np.float32)),
             "c": np.zeros((0, 3), np.float64), "d": np.arange(6, dtype=np.int64).reshape(2, 3)[:, ::2], "e": "text"}
    buffer = bytearray(writer_process.payload_bytes(small))
    back = writer_process._unpack(writer_process._pack(small, buffer, [0]), buffer)
    assert back["e"] == "text" and isinstance(back["b"], tuple)
    for got, want in ((back["a"], small["a"]), (back["b"][0], small["b"][0]), (back["b"][1], small["b"][1]),
                      (back["c"], small["c"]), (back["d"], small["d"])):
        assert got.dtype == want.dtype and got.shape == want.shape and np.array_equal(got, want)
    process = writer_process.WriterProcess()
    try:
        for step, n in enumerate((10, 10_000, 1_000_000)):  # 80 B, 80 KB, 8 MB: the buffer grows twice
            arrays = {"x": rng.random(n), "i": rng.integers(0, 9, (n, 2)).astype(np.int32)}
            process.call("checkpoint", str(tmp_path / "ck"), arrays, {"step": step})
            stored, meta = checkpoint.load_checkpoint(str(tmp_path / "ck"))
            assert meta["step"] == step and all(np.array_equal(stored[k], v) for k, v in arrays.items())
    finally:
        process.close()


def test_output_cost_hands_frames_to_the_writer_as_a_run_does(tmp_path, monkeypatch):
    """``scripts/output_cost.py --through-writer`` times what a run's writer does: so its frames must arrive whole."""
    monkeypatch.syspath_prepend(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scripts"))
    import output_cost
    from warpcell.simulation import CELL_SERIES

    fields = {"phi_sum": np.arange(48, dtype=np.float32).reshape(6, 8), "pressure": np.full((6, 8), 2.5, np.float32)}
    cells = {c: np.arange(3, dtype=np.float32) + k for k, c in enumerate(CELL_SERIES)}
    assert output_cost.through_writer(str(tmp_path), fields, cells, 4, "cpu") > 0
    t = open_trajectory(tmp_path / "lane.zarr", verify=True)
    assert (len(t), t.Lx, t.Ly, t.N) == (4, 8, 6, 3) and list(t.step) == [0, 1, 2, 3]
    np.testing.assert_array_equal(t.field("phi_sum"), np.broadcast_to(fields["phi_sum"], (4, 6, 8)))
    np.testing.assert_array_equal(t.cell("theta")[3], cells["theta"])
