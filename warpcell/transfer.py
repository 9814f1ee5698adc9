"""Device-to-host copies that do not stop the GPU: a frame, a checkpoint or a health check is copied
into pinned host memory behind an event, and whoever needs the values (the writer's thread, or the
caller) waits for that event, not the simulation's thread.

On an H100 a paper-scene frame cost the simulation's thread 8 ms of synchronous copies (the GPU idle
meanwhile), 300 times a run. Now the simulation's thread only queues the copies; the values arrive
while the next steps run.
"""

from __future__ import annotations

import threading
from typing import Any, Callable

import warp as wp

# Held while the simulation's thread captures a CUDA graph, and by whoever waits for a copy's event: Warp refuses to
# synchronise an event while a capture is active on the device, and the writer's thread would otherwise race the
# simulation's (a run that captures a new graph while a frame is on its way stopped with a RuntimeError).
CAPTURE_LOCK = threading.Lock()


class Deferred:
    """A host value that may still be on its way from the device. ``result()`` waits for it and computes
    it once (thread-safe); ``then(f)`` is the value ``f(result())``, computed when first asked for.
    ``nbytes``: about how much memory it holds (the writer's budget counts it)."""

    def __init__(self, compute: Callable[[], Any], nbytes: int):
        self._compute, self.nbytes = compute, nbytes
        self._lock = threading.Lock()
        self._value = None

    @classmethod
    def ready(cls, value, nbytes: int) -> "Deferred":
        d = cls(None, nbytes)
        d._value = value
        return d

    def result(self):
        with self._lock:
            if self._compute is not None:
                self._value, self._compute = self._compute(), None
            return self._value

    def then(self, f: Callable[[Any], Any], nbytes: int | None = None) -> "Deferred":
        return Deferred(lambda: f(self.result()), self.nbytes if nbytes is None else nbytes)


class HostCopies:
    """Copies of device arrays into pinned buffers that are reused (a pool per shape and type: allocating
    and freeing pinned memory is slow, and freeing it synchronises the device). On the CPU device a copy
    is taken at once (``numpy()`` is a view of an array the next step overwrites)."""

    def __init__(self, device):
        self.device = device
        self._free: dict[tuple, list[wp.array]] = {}
        self._lock = threading.Lock()

    def copy(self, arrays: dict[str, wp.array]) -> Deferred:
        """A ``Deferred`` dict of NumPy copies of ``arrays`` as they are once the work queued so far is done."""
        nbytes = sum(a.capacity for a in arrays.values())
        if not self.device.is_cuda:
            return Deferred.ready({k: a.numpy().copy() for k, a in arrays.items()}, nbytes)
        pinned = {k: self._take(a) for k, a in arrays.items()}
        for k, a in arrays.items():
            wp.copy(pinned[k], a)
        event = wp.get_stream(self.device).record_event()

        def finish():
            with CAPTURE_LOCK:
                wp.synchronize_event(event)
            values = {k: b.numpy().copy() for k, b in pinned.items()}
            self._give(pinned.values())
            return values

        return Deferred(finish, nbytes)

    def _take(self, a: wp.array) -> wp.array:
        with self._lock:
            free = self._free.get((a.shape, a.dtype))
            if free:
                return free.pop()
        return wp.empty(a.shape, dtype=a.dtype, device="cpu", pinned=True)

    def _give(self, buffers) -> None:
        with self._lock:
            for b in buffers:
                self._free.setdefault((b.shape, b.dtype), []).append(b)
