"""A child process that stores trajectory frames and checkpoints, so that zarr's Python work never
holds the GIL that the simulation's thread needs between two waits on the GPU.

A paper-scene frame costs zarr tens of milliseconds of Python (a coroutine, a codec pipeline and
metadata per array), a checkpoint more. On a thread of the simulation's process that work holds the
GIL, and the thread that queues the GPU's next steps waits for it after every health check: on an
H100 the paper run took twice as long with output as without. The child (``python -m
warpcell.writer_process``, started by ``subprocess``: it inherits neither CUDA nor zarr's event-loop
thread, and never re-runs the user's script as multiprocessing's spawn would) owns one
``TrajectoryWriter`` per store and serves requests strictly in order over a socket pair: ``open``,
``append``, ``trim``, ``close`` a trajectory, ``checkpoint`` a state. Every request gets a reply; a
failed one re-raises the child's exception in the caller. (``warpcell.output`` runs one child for
trajectories and one for checkpoints, and orders the two.)

The child lives and dies with its parent: it has its own session (a Ctrl-C at the terminal reaches
the parent, which stops with a checkpoint, not the child), and it exits when the parent says so,
closes the socket, or dies: a run killed at any moment stops writing within a tenth of a second,
so a resumed run never shares its store with an orphan.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from multiprocessing.connection import Connection


class WriterProcess:
    """The parent's end: ``call(op, path, *args)`` sends one request and returns the child's reply."""

    def __init__(self):
        mine, theirs = socket.socketpair()
        self._process = subprocess.Popen(
            [sys.executable, "-m", "warpcell.writer_process", str(theirs.fileno()), str(os.getpid())],
            pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL, start_new_session=True)
        theirs.close()
        self._conn = Connection(mine.detach())
        self._lock = threading.Lock()  # one request and its reply at a time

    @property
    def pid(self) -> int:
        return self._process.pid

    def call(self, op: str, path: str, *args):
        with self._lock:
            if self._conn is None:
                raise RuntimeError("the writer process is closed")
            try:
                self._conn.send((op, path, *args))
                ok, value = self._conn.recv()
            except (EOFError, OSError) as e:
                code = self._process.poll()
                raise RuntimeError(f"the writer process died (exit code {code}) while storing to {path}: {e}") from None
        if not ok:
            raise value
        return value

    def close(self, timeout: float = 60.0) -> None:
        """Let the child finish its requests and close its stores; wait for it to exit."""
        with self._lock:
            if self._conn is None:
                return
            try:
                self._conn.send(None)
            except OSError:
                pass
            self._conn.close()
            self._conn = None
        try:
            self._process.wait(timeout)
        except subprocess.TimeoutExpired:
            self._process.kill()


def _exit_with(parent: int) -> None:
    """Stop within 0.1 s of the parent's death (it may be killed mid-run; a resumed run then owns the store)."""
    while os.getppid() == parent:
        time.sleep(0.1)
    os._exit(1)


def _serve(conn: Connection, parent: int) -> None:
    from warpcell.checkpoint import save_checkpoint
    from warpcell.trajectory import TrajectoryWriter

    threading.Thread(target=_exit_with, args=(parent,), daemon=True).start()
    writers: dict[str, TrajectoryWriter] = {}
    while True:
        try:
            request = conn.recv()
        except EOFError:
            break
        if request is None or os.getppid() != parent:
            break
        op, path, *args = request
        try:
            if op == "open":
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


if __name__ == "__main__":
    _serve(Connection(int(sys.argv[1])), int(sys.argv[2]))
