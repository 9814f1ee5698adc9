"""Zarr v3 trajectory store: lattice fields and per-cell observables, one frame per chunk.

Layout of a STORE directory (a zarr v3 group; see docs/FORMAT.md)::

    zarr.json                 root attributes: format = "warpcell-trajectory", format_version,
                              warpcell_version, scene, Lx, Ly, N, dtype, field_names,
                              cell_names, frames_complete, + the caller's attrs
    time   (T,)        float64   dims (time,)          chunk (1,)
    step   (T,)        int64     dims (time,)          chunk (1,)
    x (Lx,), y (Ly,), cell (N,)  int32 node / cell indices (coordinates)
    <field> (T, Ly, Lx) dtype    dims (time, y, x)     chunk (1, Ly, Lx)   e.g. phi_sum, Qxx
    cell_<name> (T, N)  dtype    dims (time, cell)     chunk (1, N)        e.g. cell_x, cell_area
    checkpoints/              (not a zarr node; see warpcell.checkpoint)

Chunk keys are ``c.<frame>.0.0`` in the array's directory (format 2; format 1's ``c/<frame>/0/0``, a directory
per frame, is still read and appended to).

Per-cell arrays carry the prefix ``cell_`` (``x``, ``y``, ``vx``, ``vy`` would clash with the
lattice dimensions and fields). ``xarray.open_zarr(STORE, consolidated=False)`` opens the whole
store as one dataset with dims ``time, y, x, cell``.

Crash safety: each append writes the frame's chunk of every time-dimensioned array (each file is
written to a temporary name and renamed, by ``warpcell.chunk_files`` or, for other codecs, by zarr;
a new run's arrays have room for its frames, and past it grow ``GROW_FRAMES`` frames at first, then double), and
only then sets ``frames_complete``. Frames at
index >= ``frames_complete`` are incomplete (NaN fill): readers ignore them;
:meth:`TrajectoryWriter.trim` (called at every flush of the outputs and at the end of a run) and
:meth:`TrajectoryWriter.open` remove them.

This module does not import Warp: it works on numpy arrays and plain dicts.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import shutil
import threading
import uuid
from typing import Any, Iterable

import numpy as np

from . import __version__
from .chunk_files import FrameChunks, chunk_file, chunk_separator, replace_file, writable_directly
from .errors import StoreError

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "FIELD_NAMES",
    "STRESS_FIELDS",
    "CELL_NAMES",
    "CELL_PREFIX",
    "TrajectoryWriter",
    "Trajectory",
    "open_trajectory",
]

FORMAT = "warpcell-trajectory"
FORMAT_VERSION = 2  # 2: chunk keys c.<frame>.0.0 (chunk_files.SEPARATORS); 1 (c/<frame>/0/0) is read and appended too
FIELD_NAMES = ("phi_sum", "Qxx", "Qxy", "vx", "vy", "pressure", "sigma_xx", "sigma_xy", "sigma_yy")
STRESS_FIELDS = ("sigma_xx", "sigma_xy", "sigma_yy")  # -P - zeta Qxx, -zeta Qxy, -P + zeta Qxx (scene: output.stress)
CELL_NAMES = ("x", "y", "area", "theta", "vx", "vy", "Fx", "Fy", "tau", "omega")
CELL_PREFIX = "cell_"
_RESERVED = {"format", "format_version", "warpcell_version", "Lx", "Ly", "N", "dtype",
             "field_names", "cell_names", "frames_complete"}
_CKE = {"name": "default", "configuration": {"separator": "."}}


def sync(coroutine):
    """Run a coroutine on zarr's event loop. zarr is imported on first use: a simulation whose stores
    are created and written by a writer process (``warpcell.output``) never imports it."""
    from zarr.core.sync import sync as run

    return run(coroutine)


async def _write_frame(arrays_and_values, i: int) -> None:
    """Write frame i of every array given, all at once on zarr's event loop (for arrays that
    ``FrameChunks`` cannot write directly)."""
    await asyncio.gather(*(a.async_array.setitem(i, value) for a, value in arrays_and_values))


async def _resize_all(arrays, frames: int) -> None:
    """Resize the time dimension of every array to ``frames`` (fill frames past the end go)."""
    await asyncio.gather(*(a.async_array.resize((frames, *a.shape[1:])) for a in arrays))


def _fsync(path: str) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return x


def _time_arrays(field_names: Iterable[str], cell_names: Iterable[str]) -> list[str]:
    return ["time", "step", *field_names, *(CELL_PREFIX + c for c in cell_names)]


def _remove_partials(root: str) -> None:
    """Delete ``*.partial`` files left by a writer killed inside zarr's atomic write."""
    for dirpath, _d, files in os.walk(root):
        for f in files:
            if f.endswith(".partial"):
                try:
                    os.remove(os.path.join(dirpath, f))
                except OSError:
                    pass


def _check_root(path: str, mode: str):
    """Open and check the root group; returns (group, attrs). StoreError on any problem."""
    import zarr
    from zarr.storage import LocalStore

    if not os.path.exists(path):
        raise StoreError(f"{path}: trajectory store does not exist")
    if not os.path.isdir(path):
        raise StoreError(f"{path}: is a file, not a trajectory store (a directory)")
    if not os.path.isfile(os.path.join(path, "zarr.json")):
        raise StoreError(f"{path}: not a zarr v3 store (no zarr.json)")
    try:
        store = LocalStore(path, read_only=(mode == "r"))
        g = zarr.open_group(store=store, mode="r" if mode == "r" else "r+", zarr_format=3)
        attrs = dict(g.attrs)
    except Exception as e:
        raise StoreError(f"{path}: corrupt or unreadable store metadata ({type(e).__name__})") from None
    fmt = attrs.get("format")
    if fmt != FORMAT:
        what = "a warpcell checkpoint" if fmt == "warpcell-checkpoint" else f"format = {fmt!r}"
        raise StoreError(f"{path}: not a warpcell trajectory ({what})")
    ver = attrs.get("format_version")
    if isinstance(ver, bool) or not isinstance(ver, int) or ver < 1:
        raise StoreError(f"{path}: invalid trajectory format_version {ver!r}")
    if ver > FORMAT_VERSION:
        raise StoreError(f"{path}: trajectory format version {ver} is newer than this warpcell "
                         f"reads ({FORMAT_VERSION}); upgrade warpcell")
    try:
        Lx, Ly, N = int(attrs["Lx"]), int(attrs["Ly"]), int(attrs["N"])
        fc = attrs["frames_complete"]
        fields, cells = list(attrs["field_names"]), list(attrs["cell_names"])
        np.dtype(attrs["dtype"])
        assert isinstance(fc, int) and not isinstance(fc, bool) and fc >= 0
        assert all(isinstance(n, str) for n in fields + cells)
    except Exception:
        raise StoreError(f"{path}: corrupt trajectory attributes (Lx, Ly, N, dtype, names or frames_complete)") from None
    arrays = {}
    shapes = {"time": (), "step": ()}
    shapes.update({f: (Ly, Lx) for f in fields})
    shapes.update({CELL_PREFIX + c: (N,) for c in cells})
    for name in _time_arrays(fields, cells):
        try:
            a = g[name]
        except KeyError:
            raise StoreError(f"{path}: array '{name}' is missing") from None
        except Exception as e:
            raise StoreError(f"{path}: array '{name}' has corrupt metadata ({type(e).__name__})") from None
        if not isinstance(a, zarr.Array) or a.ndim != 1 + len(shapes[name]) or tuple(a.shape[1:]) != shapes[name]:
            raise StoreError(f"{path}: array '{name}' has shape {getattr(a, 'shape', None)}; expected (frames, {', '.join(map(str, shapes[name]))})")
        if a.shape[0] < fc:
            raise StoreError(f"{path}: array '{name}' holds {a.shape[0]} frames but frames_complete = {fc}")
        arrays[name] = a
    return g, attrs, arrays


_DISCARDS: list[threading.Thread] = []


def _discard(path: str) -> None:
    """Remove an old store without making its replacement wait: renamed at once to a hidden sibling and
    deleted on a thread (a paper-scene store of 1.6 GB took 0.45-0.7 s to delete, at the start of every
    ``--overwrite`` run). Siblings that a killed process left half-deleted go with it."""
    if os.path.islink(path):  # renaming would move the link, not the store behind it
        raise StoreError(f"{path}: is a symbolic link; give the store's own path to overwrite it")
    parent, name = os.path.split(os.path.abspath(path))
    prefix = f".{name}.discarded-"
    os.rename(path, os.path.join(parent, prefix + uuid.uuid4().hex[:8]))
    doomed = [os.path.join(parent, n) for n in os.listdir(parent) if n.startswith(prefix)]
    thread = threading.Thread(target=lambda: [shutil.rmtree(d, ignore_errors=True) for d in doomed],
                              name="warpcell-discard")  # not a daemon: the interpreter's exit waits for it
    thread.start()
    _DISCARDS.append(thread)


def wait_for_discards() -> None:
    """Wait until every store discarded by this process is deleted (a process leaving by ``os._exit``)."""
    while _DISCARDS:
        _DISCARDS.pop().join()


class TrajectoryWriter:
    """Appends frames to a trajectory store. Use :meth:`create` or :meth:`open`."""

    GROW_FRAMES = 16  # arrays grow by at least this many frames at once, and by as many as they hold: a run of
    # n frames rewrites each array's metadata about log2(n / 16) times (a resize of a paper frame's 21 arrays
    # costs zarr ~10 ms)

    def __init__(self, path: str, arrays: dict, fsync: bool):
        self.path = path
        self._arrays = arrays
        self._fsync = fsync
        with open(os.path.join(path, "zarr.json"), "rb") as f:
            self._root = json.load(f)  # the root's metadata as zarr wrote it: its attributes, and the base of _commit
        attrs = self._root["attributes"]
        self.Lx, self.Ly, self.N = int(attrs["Lx"]), int(attrs["Ly"]), int(attrs["N"])
        self.dtype = np.dtype(attrs["dtype"])
        self.field_names = tuple(attrs["field_names"])
        self.cell_names = tuple(attrs["cell_names"])
        self._fc = int(attrs["frames_complete"])
        self._capacity = int(arrays["step"].shape[0])  # frames the arrays are grown to (>= frames_complete)
        self._last_step = int(arrays["step"][self._fc - 1]) if self._fc else None
        self._closed = False
        direct = {name: a for name, a in arrays.items() if writable_directly(a)}
        self._chunks = FrameChunks(path, direct) if direct else None

    # ------------------------------------------------------------------ construction
    @classmethod
    def create(cls, path: str | os.PathLike, Lx: int, Ly: int, N: int, attrs: dict | None = None, *,
               dtype: Any = "float32", field_names: Iterable[str] = FIELD_NAMES,
               cell_names: Iterable[str] = CELL_NAMES, overwrite: bool = False,
               fsync: bool = False, frames: int = 0) -> "TrajectoryWriter":
        """Create a new store at ``path`` (must not exist or be an empty directory, unless
        ``overwrite``). ``attrs`` (JSON-serialisable; normally ``{"scene": scene}``) go into the
        root attributes. ``fsync=True`` fsyncs each frame's files before committing it. ``frames``: room
        made at once (a run's frame count: its arrays are then never resized while it runs)."""
        import zarr
        from zarr.codecs import ZstdCodec
        from zarr.storage import LocalStore

        p = os.fspath(path)
        for v, n in ((Lx, "Lx"), (Ly, "Ly"), (N, "N")):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{n} must be a positive int, got {v!r}")
        if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 0:
            raise ValueError(f"frames must be an int >= 0, got {frames!r}")
        frames = int(frames)
        dt = np.dtype(dtype)
        if dt.kind != "f":
            raise ValueError(f"trajectory dtype must be a float type, got {dt}")
        field_names, cell_names = tuple(field_names), tuple(cell_names)
        names = _time_arrays(field_names, cell_names) + ["x", "y", "cell"]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate or reserved array names in {names}")
        attrs = dict(attrs or {})
        bad = _RESERVED.intersection(attrs)
        if bad:
            raise ValueError(f"attrs may not set reserved keys {sorted(bad)}")
        if os.path.exists(p):
            if not os.path.isdir(p):
                raise StoreError(f"{p}: exists and is a file; cannot create a trajectory store there")
            if os.listdir(p):
                if not overwrite:
                    raise StoreError(f"{p}: exists and is not empty; refusing to overwrite (pass overwrite)")
                _discard(p)
        root_attrs = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "warpcell_version": __version__,
            "Lx": int(Lx), "Ly": int(Ly), "N": int(N),
            "dtype": dt.name,
            "field_names": list(field_names),
            "cell_names": list(cell_names),
            "frames_complete": 0,
            **_jsonable(attrs),
        }
        store = LocalStore(p)
        g = zarr.open_group(store=store, mode="w-", zarr_format=3)
        common = dict(compressors=ZstdCodec(level=1, checksum=True), chunk_key_encoding=_CKE,
                      config={"write_empty_chunks": True})
        arrays = {}
        co = {"coordinates": "step"}
        arrays["time"] = g.create_array("time", shape=(frames,), chunks=(1,), dtype="float64",
                                        fill_value=float("nan"), dimension_names=["time"],
                                        attributes={"long_name": "simulation time (time units)"}, **common)
        arrays["step"] = g.create_array("step", shape=(frames,), chunks=(1,), dtype="int64", fill_value=-1,
                                        dimension_names=["time"],
                                        attributes={"long_name": "integration step"}, **common)
        for f in field_names:
            arrays[f] = g.create_array(f, shape=(frames, Ly, Lx), chunks=(1, Ly, Lx), dtype=dt,
                                       fill_value=float("nan"), dimension_names=["time", "y", "x"],
                                       attributes=co, **common)
        for c in cell_names:
            arrays[CELL_PREFIX + c] = g.create_array(CELL_PREFIX + c, shape=(frames, N), chunks=(1, N), dtype=dt,
                                                     fill_value=float("nan"), dimension_names=["time", "cell"],
                                                     attributes=co, **common)
        for name, n in (("x", Lx), ("y", Ly), ("cell", N)):
            a = g.create_array(name, shape=(n,), chunks=(n,), dtype="int32", fill_value=0,
                               dimension_names=[name], **common)
            a[:] = np.arange(n, dtype=np.int32)
        g.attrs.update(root_attrs)  # root attributes last: a store without them is not warpcell's
        return cls(p, arrays, fsync)

    @classmethod
    def open(cls, path: str | os.PathLike, *, truncate_after_step: int | None = None,
             fsync: bool = False) -> "TrajectoryWriter":
        """Open an existing store for appending. Frames beyond ``frames_complete`` (left by a
        crash) are removed first; with ``truncate_after_step=S`` (resume from a checkpoint at
        step S) so are complete frames whose step is > S."""
        p = os.fspath(path)
        g, attrs, arrays = _check_root(p, "r+")
        _remove_partials(p)
        fc = int(attrs["frames_complete"])
        if truncate_after_step is not None and fc:
            try:
                steps = np.asarray(arrays["step"][:fc])
            except Exception as e:
                raise StoreError(f"{p}: array 'step' is unreadable, corrupt chunk ({type(e).__name__})") from None
            keep = int(np.searchsorted(steps, truncate_after_step, side="right"))
            if keep < fc:
                fc = keep
                g.attrs["frames_complete"] = fc  # shrink the commit mark before the data
        sync(_resize_all([a for a in arrays.values() if a.shape[0] > fc], fc))
        return cls(p, arrays, fsync)

    # ------------------------------------------------------------------ writing
    @property
    def fsync(self) -> bool:
        """Whether every frame is fsynced before it is committed."""
        return self._fsync

    @property
    def last_step(self) -> int | None:
        """Step of the last complete frame (None if there is none)."""
        return self._last_step

    @property
    def frames_complete(self) -> int:
        return self._fc

    def append(self, time: float, step: int, fields: dict[str, np.ndarray],
               cells: dict[str, np.ndarray]) -> int:
        """Write one frame; returns its index. ``fields``: name -> (Ly, Lx) array for exactly
        the store's field names; ``cells``: name -> (N,) array for exactly its cell names."""
        if self._closed:
            raise ValueError("TrajectoryWriter is closed")
        time = float(time)
        if not math.isfinite(time):
            raise ValueError(f"frame time {time!r} is not finite")
        if isinstance(step, bool) or not isinstance(step, (int, np.integer)):
            raise ValueError(f"frame step must be an int, got {step!r}")
        step = int(step)
        if self._last_step is not None and step <= self._last_step:
            raise ValueError(f"frame step {step} is not after the last stored step {self._last_step}")
        if set(fields) != set(self.field_names):
            raise ValueError(f"fields must be exactly {sorted(self.field_names)}, got {sorted(fields)}")
        if set(cells) != set(self.cell_names):
            raise ValueError(f"cells must be exactly {sorted(self.cell_names)}, got {sorted(cells)}")
        data = {}
        for n, v in fields.items():
            v = np.asarray(v)
            if v.shape != (self.Ly, self.Lx):
                raise ValueError(f"field {n!r} has shape {v.shape}; expected (Ly, Lx) = {(self.Ly, self.Lx)}")
            data[n] = v.astype(self.dtype, copy=False)
        for n, v in cells.items():
            v = np.asarray(v)
            if v.shape != (self.N,):
                raise ValueError(f"cell array {n!r} has shape {v.shape}; expected (N,) = ({self.N},)")
            data[CELL_PREFIX + n] = v.astype(self.dtype, copy=False)
        data["time"] = np.array(time, dtype=np.float64)
        data["step"] = np.array(step, dtype=np.int64)
        i = self._fc
        if i >= self._capacity:
            grown = i + max(self.GROW_FRAMES, i)
            sync(_resize_all(list(self._arrays.values()), grown))
            self._capacity = grown
        direct = self._chunks.dtypes if self._chunks else {}
        if direct:
            self._chunks.write(i, {name: v for name, v in data.items() if name in direct})
        rest = [(self._arrays[name], v) for name, v in data.items() if name not in direct]
        if rest:
            sync(_write_frame(rest, i))
        if self._fsync:
            for name, a in self._arrays.items():
                if name in data:
                    chunk = chunk_file(self.path, name, i, a.ndim, chunk_separator(a) or "/")
                    _fsync(os.path.join(self.path, name, "zarr.json"))
                    _fsync(chunk)
                    _fsync(os.path.dirname(chunk))
        self._commit(i + 1)
        if self._fsync:
            _fsync(os.path.join(self.path, "zarr.json"))
        self._fc = i + 1
        self._last_step = step
        return i

    def _commit(self, frames: int) -> None:
        """Set ``frames_complete`` in the root's ``zarr.json``: the file zarr's ``attrs`` would write, written
        and renamed here without zarr's coroutine (0.5 ms of a paper frame's writer time on a 2-core machine)."""
        self._root["attributes"]["frames_complete"] = frames
        replace_file(os.path.join(self.path, "zarr.json"), json.dumps(self._root, indent=2).encode())

    def trim(self) -> None:
        """Shrink the arrays to the complete frames (they have room ahead of them): a store left between trims
        holds fill frames past ``frames_complete``, which readers ignore."""
        if self._capacity > self._fc:
            sync(_resize_all(list(self._arrays.values()), self._fc))
            self._capacity = self._fc

    def close(self) -> None:
        if not self._closed:
            self.trim()
            if self._chunks is not None:
                self._chunks.close()
        self._closed = True

    def __enter__(self) -> "TrajectoryWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Trajectory:
    """Read-only view of the complete frames of a store (from :func:`open_trajectory`).

    Attributes: ``path, attrs, scene, Lx, Ly, N, dtype, field_names, cell_names, n_frames``,
    ``time`` (n_frames,) float64, ``step`` (n_frames,) int64.
    """

    def __init__(self, path: str, attrs: dict, arrays: dict):
        self.path = path
        self._arrays = arrays
        self.attrs = attrs
        self.scene = attrs.get("scene")
        self.Lx, self.Ly, self.N = int(attrs["Lx"]), int(attrs["Ly"]), int(attrs["N"])
        self.dtype = np.dtype(attrs["dtype"])
        self.field_names = tuple(attrs["field_names"])
        self.cell_names = tuple(attrs["cell_names"])
        self.n_frames = int(attrs["frames_complete"])
        self.time = self._read("time", slice(None))
        self.step = self._read("step", slice(None))

    def __len__(self) -> int:
        return self.n_frames

    def _read(self, name: str, frames) -> np.ndarray:
        idx = np.arange(self.n_frames)[frames]
        a = self._arrays[name]
        separator = chunk_separator(a) or "/"
        for i in np.atleast_1d(idx):
            chunk = chunk_file(self.path, name, int(i), a.ndim, separator)
            if not os.path.isfile(chunk):
                raise StoreError(f"{self.path}: frame {int(i)} of '{name}' is missing (chunk file deleted)")
        try:
            if isinstance(frames, slice):
                s = slice(*frames.indices(self.n_frames))
                return np.asarray(a[s])
            return np.asarray(a.oindex[(idx,)] if np.ndim(idx) else a[int(idx)])
        except Exception as e:
            raise StoreError(f"{self.path}: array '{name}' is unreadable, corrupt chunk ({type(e).__name__})") from None

    def field(self, name: str, frames=slice(None)) -> np.ndarray:
        """Lattice field ``name`` for the given frames (int, slice or index array): (n, Ly, Lx). A store
        written with ``output.stress = false`` gives the stress too, rebuilt from what it holds."""
        if name in self.field_names:
            return self._read(name, frames)
        zeta = self._stress_zeta()
        if name in STRESS_FIELDS and zeta is not None:
            return _rebuilt_stress(name, zeta, lambda n: self._read(n, frames))
        raise KeyError(f"no field {name!r}; fields are {list(self.field_names)}")

    def _stress_zeta(self):
        """zeta in the store's dtype where the stress can be rebuilt from the store (else None)."""
        zeta = ((self.scene or {}).get("model") or {}).get("zeta")
        if isinstance(zeta, bool) or not isinstance(zeta, (int, float)):
            return None
        return self.dtype.type(zeta) if {"pressure", "Qxx", "Qxy"} <= set(self.field_names) else None

    def cell(self, name: str, frames=slice(None)) -> np.ndarray:
        """Per-cell quantity ``name`` (without the ``cell_`` prefix) for the frames: (n, N)."""
        if name not in self.cell_names:
            raise KeyError(f"no cell quantity {name!r}; cell quantities are {list(self.cell_names)}")
        return self._read(CELL_PREFIX + name, frames)

    def frame(self, i: int) -> dict:
        """One frame: {"time", "step", "fields": {name: (Ly, Lx)}, "cells": {name: (N,)}}."""
        i = range(self.n_frames)[i]
        return {
            "time": float(self.time[i]),
            "step": int(self.step[i]),
            "fields": {n: self.field(n, i) for n in self.field_names},
            "cells": {n: self.cell(n, i) for n in self.cell_names},
        }

    def verify(self) -> None:
        """Read every complete frame of every array; StoreError on a missing/corrupt chunk."""
        for name in self._arrays:
            for i in range(self.n_frames):
                self._read(name, i)

    def to_xarray(self):
        """The complete frames as an ``xarray.Dataset`` (needs xarray).

        Lazy (``xarray.open_zarr``) when all arrays have the same length; a store cut short
        mid-append (arrays of unequal length, which ``xarray.open_zarr`` refuses) is loaded
        eagerly instead. ``TrajectoryWriter.open(path).close()`` repairs such a store.
        """
        import xarray as xr

        if len({a.shape[0] for a in self._arrays.values()}) == 1:
            ds = xr.open_zarr(self.path, consolidated=False)
            return self._with_stress(ds.isel(time=slice(0, self.n_frames)))
        data = {}
        for name, a in self._arrays.items():
            if name == "time":
                continue
            dims = ("time", "y", "x") if a.ndim == 3 else ("time", "cell")
            if name == "step":
                dims = ("time",)
            attrs = {k: v for k, v in a.attrs.items() if k != "coordinates"}
            data[name] = xr.Variable(dims, self._read(name, slice(None)), attrs)
        coords = {"time": ("time", self.time), "step": data.pop("step"),
                  "x": ("x", np.arange(self.Lx, dtype=np.int32)),
                  "y": ("y", np.arange(self.Ly, dtype=np.int32)),
                  "cell": ("cell", np.arange(self.N, dtype=np.int32))}
        return self._with_stress(xr.Dataset(data, coords=coords, attrs=dict(self.attrs)))

    def _with_stress(self, ds):
        """``ds`` with the stress rebuilt (lazily, as ``field`` does) where the store left it out."""
        zeta = self._stress_zeta()
        if zeta is None:
            return ds
        return ds.assign({n: _rebuilt_stress(n, zeta, ds.__getitem__) for n in STRESS_FIELDS if n not in ds})


def _rebuilt_stress(name: str, zeta, get):
    """sigma = -P I - zeta Q (MODEL.md section 2) in the order ``kernels/tissue.py`` computes it, from ``get(field)``
    (numpy or xarray); ``zeta`` in the store's dtype."""
    if name == "sigma_xy":
        return -zeta * get("Qxy")
    p, zq = get("pressure"), zeta * get("Qxx")
    return -p - zq if name == "sigma_xx" else -p + zq


def open_trajectory(path: str | os.PathLike, *, verify: bool = False) -> Trajectory:
    """Open a store read-only; the result shows the complete frames only.

    Raises :class:`StoreError` (one line) for a missing path, a file, a directory that is not
    a zarr v3 store, another program's zarr, a newer format version, corrupt metadata, or an
    unreadable ``time``/``step`` chunk; with ``verify=True`` every chunk of every complete frame
    is read and checked at open (otherwise field and cell chunks are checked when read).
    """
    p = os.fspath(path)
    _, attrs, arrays = _check_root(p, "r")
    t = Trajectory(p, attrs, arrays)
    if verify:
        t.verify()
    return t
