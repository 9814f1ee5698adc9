"""A child process that stores trajectory frames and checkpoints, so that zarr's Python work never
holds the GIL that the simulation's thread needs between two waits on the GPU.

A paper-scene frame costs zarr tens of milliseconds of Python (a coroutine, a codec pipeline and
metadata per array), a checkpoint more. On a thread of the simulation's process that work holds the
GIL, and the thread that queues the GPU's next steps waits for it after every health check: on an
H100 the paper run took twice as long with output as without. The child (``python -m
warpcell.writer_process``, started by ``subprocess``: it inherits neither CUDA nor zarr's event-loop
thread, and never re-runs the user's script as multiprocessing's spawn would) owns one
``TrajectoryWriter`` per store and serves requests strictly in order over a socket pair: ``create``
or ``open``, ``append``, ``trim``, ``close`` a trajectory, ``checkpoint`` a state. Every request gets a reply; a
failed one re-raises the child's exception in the caller. (``warpcell.output`` runs one child for
trajectories and one for checkpoints, and orders the two.)

Arrays travel through a shared memory buffer (a ``memfd`` handed to the child over the socket, grown
when a request needs more), not through the socket: a pickled paper-scene frame cost ~15 ms of copies
per frame on each side, a third of the writer's time. The parent copies a request's arrays into the
buffer once; the child stores straight from views of it, and the buffer is reused only after the
child's reply.

The child lives and dies with its parent: it has its own session (a Ctrl-C at the terminal reaches
the parent, which stops with a checkpoint, not the child), and it exits when the parent says so,
closes the socket, or dies: a run killed at any moment stops writing within a tenth of a second,
so a resumed run never shares its store with an orphan.
"""

from __future__ import annotations

import mmap
import os
import socket
import subprocess
import sys
import threading
import time
from multiprocessing.connection import Connection

import numpy as np


class WriterProcess:
    """The parent's end: ``call(op, path, *args)`` sends one request and returns the child's reply."""

    def __init__(self):
        mine, theirs = socket.socketpair()
        self._process = subprocess.Popen(
            [sys.executable, "-m", "warpcell.writer_process", str(theirs.fileno()), str(os.getpid())],
            pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL, start_new_session=True)
        theirs.close()
        self._socket = mine  # for handing over the shared buffer
        self._conn = Connection(os.dup(mine.fileno()))
        self._lock = threading.Lock()  # one request and its reply at a time
        self._shared: mmap.mmap | None = None

    @property
    def pid(self) -> int:
        return self._process.pid

    def call(self, op: str, path: str, *args):
        with self._lock:
            if self._conn is None:
                raise RuntimeError("the writer process is closed")
            try:
                request = (op, path, *self._share(args))
                self._conn.send(request)
                ok, value = self._conn.recv()
            except (EOFError, OSError) as e:
                code = self._process.poll()
                raise RuntimeError(f"the writer process died (exit code {code}) while storing to {path}: {e}") from None
        if not ok:
            raise value
        return value

    def _share(self, args):
        """``args`` with their arrays copied into the shared buffer (grown first if they do not fit)."""
        need = payload_bytes(args)
        if need == 0 or not hasattr(os, "memfd_create"):
            return args
        if self._shared is None or len(self._shared) < need:
            size = max(need, 2 * len(self._shared or b""))
            fd = os.memfd_create("warpcell-writer")
            try:
                try:
                    os.posix_fallocate(fd, 0, size)  # fails here, not with SIGBUS later, if memory is short
                    shared = mmap.mmap(fd, size)
                except OSError:
                    return args  # no room for a shared buffer: this request goes pickled
                self._conn.send(("buffer", "", size))
                socket.send_fds(self._socket, [b"F"], [fd])
                ok, value = self._conn.recv()
            finally:
                os.close(fd)
            if not ok:
                raise value
            self._shared = shared  # the old buffer is unmapped once nothing views it
        return _pack(args, self._shared, [0])

    def close(self, timeout: float = 60.0) -> None:
        """Let the child finish its requests and close its stores; wait for it to exit."""
        self.stop()
        self.wait(timeout)

    def stop(self) -> None:
        """Tell the child to close its stores and exit once its requests are done (``wait`` for it)."""
        with self._lock:
            if self._conn is None:
                return
            try:
                self._conn.send(None)
            except OSError:
                pass
            self._conn.close()
            self._conn = None
            self._socket.close()

    def wait(self, timeout: float = 60.0) -> None:
        try:
            self._process.wait(timeout)
        except subprocess.TimeoutExpired:
            self._process.kill()


ALIGN = 64  # bytes: every array in the shared buffer starts on a cache line


class _Shared:
    """Stands for an array that lies in the shared buffer."""

    def __init__(self, offset: int, dtype: str, shape: tuple):
        self.offset, self.dtype, self.shape = offset, dtype, shape


def _is_array(x) -> bool:
    return isinstance(x, np.ndarray) and x.dtype.kind in "biufc"


def leaves(x):
    """The leaves of ``x``: dicts, lists and tuples are walked, anything else is a leaf."""
    if isinstance(x, dict):
        x = x.values()
    elif not isinstance(x, (list, tuple)):
        yield x
        return
    for v in x:
        yield from leaves(v)


def map_leaves(x, f):
    """``x`` with ``f`` applied to each of its leaves (``leaves``), its dicts, lists and tuples rebuilt."""
    if isinstance(x, dict):
        return {k: map_leaves(v, f) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return type(x)(map_leaves(v, f) for v in x)
    return f(x)


def _aligned(nbytes: int) -> int:
    return -(-nbytes // ALIGN) * ALIGN


def payload_bytes(x) -> int:
    """Bytes of the numeric arrays in ``x`` (arrays, and dicts, lists and tuples of them), as laid out in
    the shared buffer."""
    return sum(_aligned(v.nbytes) for v in leaves(x) if _is_array(v))


def _pack(x, buffer, offset: list):
    """``x`` with every numeric array copied into ``buffer`` at ``offset[0]`` on (advanced past it)."""
    def place(v):
        if not _is_array(v):
            return v
        a = np.asarray(v, order="C")  # (ascontiguousarray would make a 0-d array 1-d)
        np.frombuffer(buffer, np.uint8, a.nbytes, offset[0])[:] = a.reshape(-1).view(np.uint8)
        placed = _Shared(offset[0], a.dtype.str, a.shape)
        offset[0] += _aligned(a.nbytes)
        return placed

    return map_leaves(x, place)


def _unpack(x, buffer):
    """The inverse of ``_pack``: views of ``buffer`` for the placeholders."""
    def view(v):
        if not isinstance(v, _Shared):
            return v
        count = int(np.prod(v.shape, dtype=np.int64))
        return np.frombuffer(buffer, np.dtype(v.dtype), count, v.offset).reshape(v.shape)

    return map_leaves(x, view)


def _exit_with(parent: int) -> None:
    """Stop within 0.1 s of the parent's death (it may be killed mid-run; a resumed run then owns the store)."""
    while os.getppid() == parent:
        time.sleep(0.1)
    os._exit(1)


def _serve(conn: Connection, sock: socket.socket, parent: int) -> None:
    import zarr  # noqa: F401  every store request needs it: imported now, while the parent seeds and relaxes

    from warpcell.checkpoint import save_checkpoint
    from warpcell.trajectory import TrajectoryWriter, wait_for_discards

    threading.Thread(target=_exit_with, args=(parent,), daemon=True).start()
    writers: dict[str, TrajectoryWriter] = {}
    shared = None
    while True:
        try:
            request = conn.recv()
        except (EOFError, ConnectionResetError):  # the parent is gone; a reset when it died with replies unread
            break
        if request is None or os.getppid() != parent:
            break
        op, path, *args = request
        try:
            args = _unpack(args, shared)
            if op == "buffer":  # a new shared buffer, whose descriptor follows on the socket
                _, fds, _, _ = socket.recv_fds(sock, 1, 1)
                shared = mmap.mmap(fds[0], args[0])
                os.close(fds[0])
                value = None
            elif op == "create":
                Lx, Ly, N, attrs, kwargs = args
                writers[path] = TrajectoryWriter.create(path, Lx, Ly, N, attrs, **kwargs)
                value = None
            elif op == "open":
                writers[path] = TrajectoryWriter.open(path, fsync=args[0])
                value = None
            elif op == "append":
                value = writers[path].append(*args)
            elif op == "trim":
                value = writers[path].trim()
            elif op == "close":
                value = writers.pop(path).close()
            elif op == "checkpoint":
                value = save_checkpoint(path, *args)
            else:
                raise ValueError(f"unknown writer request {op!r}")
            conn.send((True, value))
        except Exception as e:  # the caller re-raises it
            try:
                conn.send((False, e))
            except Exception:  # an exception that does not pickle
                conn.send((False, RuntimeError(f"{type(e).__name__}: {e}")))
    for w in writers.values():
        w.close()
    wait_for_discards()


if __name__ == "__main__":
    from warpcell import writer_process  # the module itself, not this __main__ copy: requests unpickle into its classes

    fd = int(sys.argv[1])
    writer_process._serve(Connection(os.dup(fd)), socket.socket(fileno=fd), int(sys.argv[2]))
    # every store is closed, every request answered and every discarded store deleted: skip the interpreter's
    # teardown (zarr's event-loop thread, its modules), which took the checkpoint child ~0.1 s of every run's
    # end on the 2-core CPU
    os._exit(0)
