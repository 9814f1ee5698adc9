"""A trajectory frame written as zarr v3 chunk files directly: each array's chunk is compressed and
stored on a thread of its own, with none of zarr's per-array Python machinery.

A paper-scene frame is 21 arrays (nine 400^2 fields, ten per-cell series, time, step). Through
zarr's ``setitem`` it took the writer 25-34 ms on an H100 host, more than the 28 ms the GPU needs
for the 250 steps between two frames, so the paper run was bound by its output; about half of that
was zarr's coroutines and buffers per array, the rest Zstd and the file writes, one after another.
Here the same bytes go into the same files (a frame's chunk of each time-dimensioned array: the
``bytes`` codec, little-endian, then Zstd level 1 with checksum, as ``TrajectoryWriter.create``
declares them), written to a temporary name and renamed as zarr's ``LocalStore`` does. Arrays whose
metadata declares anything else (a store from another writer) are written through zarr.
"""

from __future__ import annotations

import os
import uuid
from concurrent.futures import ThreadPoolExecutor

import numpy as np

CODECS = [{"name": "bytes", "configuration": {"endian": "little"}},
          {"name": "zstd", "configuration": {"level": 1, "checksum": True}}]


# zarr's "default" chunk keys: "c.i.0.0" since format 2, every chunk in its array's directory, and "c/i/0/0" in
# format 1, where each frame's chunk made a directory of its own: writing a lean frame's 18 files on eight threads
# took 4.5 ms that way and 1.8 ms flat (docs/BENCHMARKS.md, session 19)
SEPARATORS = (".", "/")


def chunk_separator(array) -> str | None:
    """The separator of ``array``'s "default" chunk keys (zarr v3 metadata), None for any other key encoding."""
    try:
        encoding = array.metadata.chunk_key_encoding.to_dict()
    except AttributeError:  # another metadata version
        return None
    if encoding.get("name") != "default":
        return None
    return encoding.get("configuration", {}).get("separator", "/")


def chunk_file(root: str, name: str, i: int, ndim: int, separator: str) -> str:
    """The file of frame i's chunk, (i, 0, ...), of array ``name`` in the store at ``root``."""
    return os.path.join(root, name, separator.join(["c", str(i), *["0"] * (ndim - 1)]))


def writable_directly(array) -> bool:
    """Whether frame i of ``array`` is exactly one chunk file (``chunk_file``) in the codecs above."""
    m = array.metadata
    try:
        return ([c.to_dict() for c in m.codecs] == CODECS
                and chunk_separator(array) in SEPARATORS
                and tuple(m.chunk_grid.chunk_shape) == (1, *array.shape[1:])
                and array.dtype.byteorder in "<=|")
    except AttributeError:  # another metadata version or chunk grid
        return False


def replace_file(path: str, data: bytes) -> None:
    """Write ``data`` to a temporary name beside ``path`` and rename it there, as zarr's ``LocalStore``
    does: a reader sees the old file or the new one, never part of it."""
    tmp = f"{path}.{uuid.uuid4().hex}.partial"
    try:
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


class FrameChunks:
    """Writes frame i of a set of arrays (``writable_directly``) under the store at ``root``."""

    def __init__(self, root: str, arrays: dict, threads: int | None = None):
        import numcodecs

        self.root = root
        self.dtypes = {name: a.dtype.newbyteorder("<") for name, a in arrays.items()}
        self.ndims = {name: a.ndim for name, a in arrays.items()}
        self.separators = {name: chunk_separator(a) for name, a in arrays.items()}
        zstd = CODECS[1]["configuration"]
        self._codec = numcodecs.Zstd(level=zstd["level"], checksum=zstd["checksum"])
        self._threads = threads or min(8, os.cpu_count() or 1)
        self._pool: ThreadPoolExecutor | None = None  # started by the first write (a parent that only creates
        # the store and hands it to a writer process never starts one)

    def chunk_path(self, name: str, i: int) -> str:
        return chunk_file(self.root, name, i, self.ndims[name], self.separators[name])

    def write(self, i: int, values: dict[str, np.ndarray]) -> None:
        """Store every array's frame i (each value shaped like one frame), all at once; re-raises the
        first failure after every write has ended."""
        if self._pool is None:
            self._pool = ThreadPoolExecutor(self._threads, thread_name_prefix="warpcell-chunks")
        futures = [self._pool.submit(self._write_one, name, i, v) for name, v in values.items()]
        errors = [f.exception() for f in futures]
        for e in errors:
            if e is not None:
                raise e

    def _write_one(self, name: str, i: int, value: np.ndarray) -> None:
        data = np.ascontiguousarray(value, dtype=self.dtypes[name])
        encoded = self._codec.encode(data.reshape(-1))
        path = self.chunk_path(name, i)
        if self.separators[name] == "/":  # format 1: a directory per frame
            os.makedirs(os.path.dirname(path), exist_ok=True)
        replace_file(path, encoded)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
