"""Crash-safe checkpoints: one zarr v3 group per checkpoint plus a ``LATEST`` pointer.

Layout of a checkpoint directory (normally ``STORE/checkpoints``)::

    LATEST                    JSON: {"format": "warpcell-checkpoint-pointer", "checkpoint": name,
                                     "step": int, "previous": name | null}
    ckpt-000000001000/        zarr v3 group, one array per saved array (one chunk each)
    ckpt-000000002000/        the newest; LATEST names it

Write protocol (:func:`save_checkpoint`): write everything into ``ckpt-<step>.tmp``, fsync every
file and directory in it, rename it to ``ckpt-<step>``, fsync the parent, then atomically
replace ``LATEST`` (write ``LATEST.tmp``, fsync, ``os.replace``, fsync the parent). Only then are
checkpoints other than the new one and the previous one (``LATEST.previous``) deleted (first
renamed to ``.trash-*``, then removed). A crash at any moment leaves ``LATEST`` naming a
complete checkpoint (or no ``LATEST`` before the first save completes).

Load (:func:`load_checkpoint`) verifies the format, the format version and a SHA-256 per array
(over dtype, shape and bytes). Any problem raises :class:`StoreError` with one line; nothing is
written. With ``fallback=True``, a missing/garbled ``LATEST`` or a broken latest checkpoint
falls back to the newest valid checkpoint (by step, then re-save number) and emits a
:class:`CheckpointFallbackWarning` that names it.

This module does not import Warp: it works on numpy arrays and plain dicts.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shutil
import uuid
import warnings
from typing import Any

import numpy as np

from . import __version__
from .errors import StoreError

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "CheckpointFallbackWarning",
    "save_checkpoint",
    "load_checkpoint",
    "list_checkpoints",
    "array_sha256",
]

FORMAT = "warpcell-checkpoint"
POINTER_FORMAT = "warpcell-checkpoint-pointer"
FORMAT_VERSION = 1
LATEST = "LATEST"

_NAME_RE = re.compile(r"^ckpt-(\d{12,})(?:-r(\d+))?$")
_ARRAY_NAME_RE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")


class CheckpointFallbackWarning(UserWarning):
    """load_checkpoint(fallback=True) loaded an older checkpoint than LATEST names."""


def array_sha256(a: np.ndarray) -> str:
    """SHA-256 over ``dtype.str``, the shape and the C-order bytes of ``a``."""
    a = np.asarray(a, order="C")
    h = hashlib.sha256()
    h.update(f"{a.dtype.str}|{list(a.shape)}|".encode())
    h.update(a.tobytes())
    return h.hexdigest()


def _jsonable(x: Any, where: str) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v, f"{where}.{k}") for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v, where) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        raise ValueError(f"checkpoint meta {where} = {x!r} is not finite")
    if x is None or isinstance(x, (bool, int, float, str)):
        return x
    if isinstance(x, np.ndarray):
        raise TypeError(f"checkpoint meta {where} is an array; pass it in `arrays`")
    raise TypeError(f"checkpoint meta {where} has type {type(x).__name__}; not JSON-serialisable")


def _fsync_path(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_tree(root: str) -> None:
    for dirpath, _dirnames, filenames in os.walk(root, topdown=False):
        for f in filenames:
            _fsync_path(os.path.join(dirpath, f))
        _fsync_path(dirpath)


def _sort_key(name: str) -> tuple[int, int] | None:
    m = _NAME_RE.match(name)
    if not m:
        return None
    return int(m.group(1)), int(m.group(2) or 0)


def list_checkpoints(directory: str | os.PathLike) -> list[str]:
    """Names of the completed-looking checkpoint directories, oldest first (not verified)."""
    d = os.fspath(directory)
    try:
        names = os.listdir(d)
    except OSError:
        return []
    names = [n for n in names if _sort_key(n) is not None and os.path.isdir(os.path.join(d, n))]
    return sorted(names, key=_sort_key)


def _read_pointer(d: str) -> dict:
    """Parse LATEST; raises StoreError (one line) when missing or garbled."""
    p = os.path.join(d, LATEST)
    if not os.path.exists(p):
        raise StoreError(f"{d}: no {LATEST} pointer (no checkpoint was completed here)")
    try:
        with open(p, "rb") as f:
            raw = f.read(4096)
        ptr = json.loads(raw.decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        raise StoreError(f"{p}: garbled {LATEST} pointer (not warpcell JSON)") from None
    if (
        not isinstance(ptr, dict)
        or ptr.get("format") != POINTER_FORMAT
        or not isinstance(ptr.get("checkpoint"), str)
        or _sort_key(ptr["checkpoint"]) is None
        or not isinstance(ptr.get("step"), int)
    ):
        raise StoreError(f"{p}: garbled {LATEST} pointer (fields missing or invalid)")
    return ptr


def _mark_group(d: str) -> None:
    """Make the checkpoint directory an (empty) zarr v3 group, so that a trajectory store that
    contains it (``STORE/checkpoints``) stays a clean zarr hierarchy for zarr and xarray."""
    p = os.path.join(d, "zarr.json")
    if os.path.exists(p):
        return
    tmp = p + f".{uuid.uuid4().hex}.partial"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump({"zarr_format": 3, "node_type": "group",
                   "attributes": {"format": "warpcell-checkpoints", "format_version": FORMAT_VERSION}}, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, p)


def save_checkpoint(directory: str | os.PathLike, arrays: dict[str, np.ndarray], meta: dict, *,
                    keep: int = 2) -> str:
    """Save a checkpoint crash-safely and return its path.

    ``arrays``: name -> numpy array (any numeric/bool dtype, any shape; stored bit-exactly).
    ``meta``: JSON-serialisable dict; must hold ``step`` (int >= 0); normally also ``time``,
    ``scene``, ``warpcell_version``, ``dtype``. Keeps the newest ``keep`` (>= 1) checkpoints:
    the new one, the previous one (``LATEST.previous``) and older ones by step.
    """
    import zarr
    from zarr.codecs import ZstdCodec
    from zarr.storage import LocalStore

    d = os.fspath(directory)
    step = meta.get("step") if isinstance(meta, dict) else None
    if isinstance(step, np.integer):
        step = int(step)
    if isinstance(step, bool) or not isinstance(step, int) or step < 0:
        raise ValueError(f"checkpoint meta['step'] must be an int >= 0, got {step!r}")
    if isinstance(keep, bool) or not isinstance(keep, int) or keep < 1:
        raise ValueError(f"keep must be an int >= 1, got {keep!r}")
    meta_json = _jsonable(meta, "meta")
    manifest = {}
    clean: dict[str, np.ndarray] = {}
    for name, a in arrays.items():
        if not isinstance(name, str) or not _ARRAY_NAME_RE.match(name) or name.startswith("__"):
            raise ValueError(f"checkpoint array name {name!r} is not a valid name")
        a = np.asarray(a, order="C")
        if a.dtype.kind not in "biufc":
            raise TypeError(f"checkpoint array {name!r} has dtype {a.dtype}; only numeric/bool arrays")
        clean[name] = a
        manifest[name] = {"dtype": a.dtype.str, "shape": list(a.shape), "sha256": array_sha256(a)}

    os.makedirs(d, exist_ok=True)
    if not os.path.isdir(d):
        raise StoreError(f"{d}: not a directory")
    _mark_group(d)
    base = f"ckpt-{step:012d}"
    # leftovers of crashed writes and prunes
    for n in os.listdir(d):
        if (n.startswith("ckpt-") and n.endswith(".tmp")) or n.startswith(".trash-"):
            shutil.rmtree(os.path.join(d, n), ignore_errors=True)
    name, k = base, 0
    while os.path.exists(os.path.join(d, name)):
        k += 1
        name = f"{base}-r{k}"
    tmp = os.path.join(d, name + ".tmp")
    final = os.path.join(d, name)

    store = LocalStore(tmp)
    root = zarr.open_group(store=store, mode="w-", zarr_format=3)
    for n, a in clean.items():
        chunks = tuple(max(1, s) for s in a.shape)
        arr = root.create_array(
            name=n, shape=a.shape, dtype=a.dtype, chunks=chunks,
            compressors=ZstdCodec(level=1, checksum=True), fill_value=0,
        )
        if a.size:
            arr[...] = a
    root.attrs.update({
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "warpcell_version": __version__,
        "step": step,
        "arrays": manifest,
        "meta": meta_json,
    })
    store.close()
    _fsync_tree(tmp)
    os.rename(tmp, final)
    _fsync_path(d)

    previous = None
    try:
        previous = _read_pointer(d)["checkpoint"]
    except StoreError:
        pass
    ptr = {"format": POINTER_FORMAT, "checkpoint": name, "step": step, "previous": previous}
    ptmp = os.path.join(d, LATEST + ".tmp")
    with open(ptmp, "w", encoding="utf-8") as f:
        f.write(json.dumps(ptr) + "\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(ptmp, os.path.join(d, LATEST))
    _fsync_path(d)

    kept = [name] + ([previous] if previous and keep >= 2 else [])
    others = [n for n in reversed(list_checkpoints(d)) if n not in kept]
    kept += others[: max(0, keep - len(kept))]
    for n in list_checkpoints(d):
        if n not in kept:
            trash = os.path.join(d, f".trash-{n}-{uuid.uuid4().hex[:8]}")
            try:
                os.rename(os.path.join(d, n), trash)
            except OSError:
                continue
            shutil.rmtree(trash, ignore_errors=True)
    return final


def _load_one(path: str) -> tuple[dict[str, np.ndarray], dict]:
    """Load and verify one checkpoint directory; StoreError (one line) on any problem."""
    import zarr
    from zarr.storage import LocalStore

    if not os.path.isdir(path):
        raise StoreError(f"{path}: checkpoint is missing")
    if not os.path.isfile(os.path.join(path, "zarr.json")):
        raise StoreError(f"{path}: not a zarr store (no zarr.json)")
    try:
        root = zarr.open_group(store=LocalStore(path, read_only=True), mode="r", zarr_format=3)
        attrs = dict(root.attrs)
    except Exception as e:
        raise StoreError(f"{path}: corrupt checkpoint metadata ({type(e).__name__})") from None
    fmt = attrs.get("format")
    if fmt != FORMAT:
        raise StoreError(f"{path}: not a warpcell checkpoint (format = {fmt!r})")
    ver = attrs.get("format_version")
    if isinstance(ver, bool) or not isinstance(ver, int) or ver < 1:
        raise StoreError(f"{path}: invalid checkpoint format_version {ver!r}")
    if ver > FORMAT_VERSION:
        raise StoreError(
            f"{path}: checkpoint format version {ver} is newer than this warpcell reads "
            f"({FORMAT_VERSION}); upgrade warpcell"
        )
    manifest, meta = attrs.get("arrays"), attrs.get("meta")
    if not isinstance(manifest, dict) or not isinstance(meta, dict):
        raise StoreError(f"{path}: corrupt checkpoint metadata (no array manifest or meta)")
    out: dict[str, np.ndarray] = {}
    for name, info in manifest.items():
        try:
            dtype, shape, sha = np.dtype(info["dtype"]), tuple(info["shape"]), info["sha256"]
        except Exception:
            raise StoreError(f"{path}: corrupt manifest entry for array '{name}'") from None
        try:
            arr = root[name]
        except Exception:
            raise StoreError(f"{path}: array '{name}' is missing or its metadata is corrupt") from None
        if not isinstance(arr, zarr.Array):
            raise StoreError(f"{path}: '{name}' is not an array")
        if tuple(arr.shape) != shape or np.dtype(arr.dtype) != dtype:
            raise StoreError(f"{path}: array '{name}' has shape/dtype {arr.shape}/{arr.dtype}, manifest says {shape}/{dtype}")
        try:
            a = np.asarray(arr[...]) if arr.size else np.zeros(shape, dtype)
        except Exception as e:
            raise StoreError(f"{path}: array '{name}' is unreadable, corrupt chunk ({type(e).__name__})") from None
        a = np.asarray(a.astype(dtype, copy=False).reshape(shape), order="C")
        if array_sha256(a) != sha:
            raise StoreError(f"{path}: array '{name}' fails its SHA-256 check (corrupt data)")
        out[name] = a
    return out, meta


def load_checkpoint(directory: str | os.PathLike, *, fallback: bool = False) -> tuple[dict[str, np.ndarray], dict]:
    """Load the checkpoint that ``LATEST`` names and verify it: returns ``(arrays, meta)``.

    Without ``fallback`` any problem raises :class:`StoreError` (one line). With
    ``fallback=True`` a missing/garbled ``LATEST`` or a broken latest checkpoint makes it load
    the newest checkpoint that verifies (highest step, then highest re-save number) and warn
    with :class:`CheckpointFallbackWarning`; :class:`StoreError` if none verifies.
    Nothing is written either way.
    """
    d = os.fspath(directory)
    if not os.path.exists(d):
        raise StoreError(f"{d}: checkpoint directory does not exist")
    if not os.path.isdir(d):
        raise StoreError(f"{d}: is a file, not a checkpoint directory")
    first_error: StoreError | None = None
    tried = None
    try:
        ptr = _read_pointer(d)
        tried = ptr["checkpoint"]
        arrays, meta = _load_one(os.path.join(d, tried))
        if meta.get("step") != ptr["step"]:
            raise StoreError(f"{d}: {LATEST} says step {ptr['step']} but {tried} holds step {meta.get('step')!r}")
        return arrays, meta
    except StoreError as e:
        first_error = e
    others = [n for n in reversed(list_checkpoints(d)) if n != tried]
    if not fallback:
        hint = f"; fallback=True would try {', '.join(others)}" if others else ""
        raise StoreError(f"{first_error}{hint}")
    for n in others:
        try:
            arrays, meta = _load_one(os.path.join(d, n))
        except StoreError:
            continue
        warnings.warn(
            CheckpointFallbackWarning(f"{d}: fell back to checkpoint {n} (step {meta.get('step')}) because: {first_error}"),
            stacklevel=2,
        )
        return arrays, meta
    raise StoreError(f"{first_error}; no valid checkpoint to fall back to")
