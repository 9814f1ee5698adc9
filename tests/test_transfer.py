"""Device-to-host copies behind events (``warpcell.transfer``): a copy holds the values of the moment it
was queued, whatever runs after it; a value is computed once, by whichever thread asks first; the
writer waits for a frame's values in its own thread and counts them in its byte budget."""

import threading
import time

import numpy as np
import pytest
import warp as wp

from test_driver import small_scene
from warpcell import driver, output
from warpcell.transfer import Deferred, HostCopies


def test_a_deferred_value_is_computed_once_whichever_thread_asks_first():
    calls = []

    def compute():
        calls.append(threading.get_ident())
        time.sleep(0.05)
        return 7

    d = Deferred(compute, nbytes=8)
    doubled = d.then(lambda v: 2 * v)
    results = []
    threads = [threading.Thread(target=lambda: results.append(d.result())) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == [7] * 4 and len(calls) == 1
    assert doubled.result() == 14 and doubled.nbytes == 8 and len(calls) == 1
    assert d.then(lambda v: v, nbytes=0).nbytes == 0


def test_a_copy_holds_the_values_of_the_moment_it_was_queued(device):
    """The source is overwritten right after the copy is queued (as the next steps overwrite the state);
    the copy still has the old values, and the reused pinned buffers do not mix two copies up."""
    a = wp.array(np.arange(12, dtype=np.float32).reshape(3, 4), device=device)
    v = wp.array(np.ones((5, 2), dtype=np.float32), dtype=wp.vec2, device=device)
    copies = HostCopies(wp.get_device(device))
    first = copies.copy({"a": a, "v": v})
    a.fill_(-1.0)
    v.fill_(wp.vec2(3.0, 4.0))
    second = copies.copy({"a": a, "v": v})
    a.fill_(5.0)
    assert first.nbytes == 12 * 4 + 5 * 8
    np.testing.assert_array_equal(first.result()["a"], np.arange(12).reshape(3, 4))
    np.testing.assert_array_equal(first.result()["v"], np.ones((5, 2)))
    third = copies.copy({"a": a, "v": v})  # may reuse the first copy's pinned buffers
    np.testing.assert_array_equal(second.result()["a"], -np.ones((3, 4)))
    np.testing.assert_array_equal(second.result()["v"], np.tile([3.0, 4.0], (5, 1)))
    np.testing.assert_array_equal(third.result()["a"], np.full((3, 4), 5.0))
    assert first.result()["a"] is first.result()["a"]  # computed once


def test_the_writer_waits_for_a_frame_in_its_own_thread_and_budgets_its_bytes(monkeypatch):
    """A request's ``Deferred`` values are resolved by the lane's thread, not the caller's; the byte
    budget counts them; a value that fails to arrive fails its request in the simulation's thread."""
    resolved_in, budgets = [], []

    class Recorder:
        def call(self, op, path, *args):
            assert not any(isinstance(a, Deferred) for a in args)
            return args

        def stop(self):
            pass

        def wait(self):
            pass

    monkeypatch.setattr(output, "WriterProcess", Recorder)
    writer = output._Writer()
    value = Deferred(lambda: resolved_in.append(threading.current_thread().name) or {"x": np.zeros(3)}, nbytes=10**6)
    future = writer.submit("append", "t", 0.0, 0, value, {})
    budgets.append(sum(n for _, n in writer._queued))
    assert future.result()[2]["x"].shape == (3,)
    assert resolved_in and resolved_in[0].startswith("warpcell-frames") and budgets[0] >= 10**6

    def lost():
        raise RuntimeError("the device is gone")

    requests = output._Requests.__new__(output._Requests)
    requests.writer, requests.pending = writer, []
    requests.submit("append", "t", 1.0, 1, Deferred(lost, 0), {})
    with pytest.raises(RuntimeError, match="the device is gone"):
        requests.wait()
    writer.close()


def test_an_output_evaluation_is_queued_once_per_step(tmp_path, device):
    """The frame the writer stores is the state's output at its step, as ``tissue_fields`` reads it."""
    sim = driver.start(small_scene(), str(tmp_path / "run.zarr"), device=device)
    pending = sim.request_output()
    fields = sim.tissue_fields()
    assert pending.result()["fields"]["pressure"] is fields["pressure"]  # one evaluation per step
    sim.step(10)
    assert sim.request_output() is not pending  # a step empties the cache
    assert not np.array_equal(sim.tissue_fields()["phi_sum"], fields["phi_sum"])


def test_a_copy_is_waited_for_only_outside_a_graph_capture(monkeypatch):
    """Warp refuses to synchronise an event while a CUDA graph is being captured, so the writer's thread must not
    wait for a frame's event while the simulation's thread captures (an RKL2 paper run on an H200 stopped with
    that RuntimeError, 2026-12-14). A CUDA copy's wait takes ``CAPTURE_LOCK``, which the capture holds: here a fake
    CUDA device's copy, resolved on another thread while the lock is held, waits until it is released."""
    from warpcell import transfer

    synced = []
    fake_wp = type("FakeWarp", (), {
        "empty": staticmethod(lambda shape, dtype, device, pinned: wp.empty(shape, dtype=dtype, device="cpu")),
        "copy": staticmethod(wp.copy),
        "get_stream": staticmethod(lambda device: type("Stream", (), {"record_event": lambda self: "event"})()),
        "synchronize_event": staticmethod(lambda event: synced.append(transfer.CAPTURE_LOCK.locked())),
    })
    monkeypatch.setattr(transfer, "wp", fake_wp)
    copies = HostCopies(type("FakeCuda", (), {"is_cuda": True})())
    d = copies.copy({"a": wp.array(np.arange(4.0), dtype=wp.float64, device="cpu")})
    results = []
    with transfer.CAPTURE_LOCK:  # a capture in progress
        waiter = threading.Thread(target=lambda: results.append(d.result()))
        waiter.start()
        time.sleep(0.2)
        assert waiter.is_alive() and not synced  # still waiting for the capture to end
    waiter.join(5)
    assert synced == [True] and np.array_equal(results[0]["a"], np.arange(4.0))


def test_a_graph_is_captured_under_the_capture_lock(monkeypatch):
    """The other half: ``Stepper._graph`` captures holding ``CAPTURE_LOCK`` (a fake capture on the CPU device
    records whether the lock is held; the steps it wraps just run)."""
    import warpcell
    from warpcell import stepper, transfer

    held = []

    class FakeCapture:
        graph = "graph"

        def __init__(self, **kw):
            pass

        def __enter__(self):
            held.append(transfer.CAPTURE_LOCK.locked())
            return self

        def __exit__(self, *exc):
            return False

    sim = warpcell.Simulation.seeded(3, 32, 32, {"R": 5.0, "lambda": 2.0, "dt": 0.05, "integrator": "rkl2"}, device="cpu")
    monkeypatch.setattr(stepper.wp, "ScopedCapture", FakeCapture)
    graph, _ = sim.stepper._graph(sim.state, 2)
    assert graph == "graph" and held == [True] and not transfer.CAPTURE_LOCK.locked()
