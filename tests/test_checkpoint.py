"""Checkpoints: round trip, bad stores (one-line StoreError, files untouched), fallback, kill -9."""

import hashlib
import json
import os
import random
import shutil

import numpy as np
import pytest

from ckpt_kill import check, content, run_trial
from warpcell.checkpoint import (
    CheckpointFallbackWarning,
    array_sha256,
    list_checkpoints,
    load_checkpoint,
    save_checkpoint,
)
from warpcell.errors import StoreError


def tree_hash(root) -> str:
    """Hash of every path, file content and mode under root (or of root itself)."""
    h = hashlib.sha256()
    root = str(root)
    if os.path.isfile(root):
        h.update(open(root, "rb").read())
        return h.hexdigest()
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames.sort()
        for n in sorted(filenames) + dirnames:
            p = os.path.join(dirpath, n)
            h.update(os.path.relpath(p, root).encode() + b"\0")
            if os.path.isfile(p):
                h.update(open(p, "rb").read())
    return h.hexdigest()


def saved(tmp_path, steps=(1, 2)):
    d = tmp_path / "checkpoints"
    for k in steps:
        save_checkpoint(d, *content(k))
    return d


def latest_dir(d):
    return d / json.loads((d / "LATEST").read_text())["checkpoint"]


def chunk(d, name="phi"):
    c = latest_dir(d) / name / "c"
    files = [os.path.join(p, f) for p, _, fs in os.walk(c) for f in fs]
    assert len(files) == 1
    return files[0]


# ---------------------------------------------------------------------- good paths


def test_round_trip_bit_exact(tmp_path):
    d = tmp_path / "ck"
    arrays = {
        "phi": np.random.default_rng(0).random((5, 11, 11), dtype=np.float32),
        "phi64": np.random.default_rng(1).random((3, 7, 7)),
        "origins": np.array([[1, 2], [3, -4]], dtype=np.int32),
        "theta": np.array([0.1, np.pi, -2.0]),
        "flags": np.array([True, False]),
        "scalar": np.array(7, dtype=np.int64),
        "empty": np.zeros((0, 4), dtype=np.float32),
        "nan": np.array([np.nan, np.inf, -0.0]),
    }
    meta = {"step": 42, "time": 4.2000000000000001, "scene": {"model": {"zeta": 0.02}},
            "warpcell_version": "0.1.0", "dtype": "float32", "np": np.float64(1.5)}
    path = save_checkpoint(d, arrays, meta)
    assert os.path.basename(path) == "ckpt-000000000042"
    got, gmeta = load_checkpoint(d)
    assert gmeta == dict(meta, np=1.5)
    assert set(got) == set(arrays)
    for k, a in arrays.items():
        assert got[k].dtype == a.dtype and got[k].shape == a.shape
        assert array_sha256(got[k]) == array_sha256(a)


def test_keeps_last_two_and_pointer(tmp_path):
    d = saved(tmp_path, steps=range(5))
    assert list_checkpoints(d) == ["ckpt-000000000003", "ckpt-000000000004"]
    ptr = json.loads((d / "LATEST").read_text())
    assert ptr["checkpoint"] == "ckpt-000000000004" and ptr["previous"] == "ckpt-000000000003"
    assert check(*load_checkpoint(d)) == 4


def test_keep_parameter(tmp_path):
    d = tmp_path / "c"
    for k in range(6):
        save_checkpoint(d, *content(k), keep=3)
    assert list_checkpoints(d) == ["ckpt-000000000003", "ckpt-000000000004", "ckpt-000000000005"]
    save_checkpoint(d, *content(6), keep=1)
    assert list_checkpoints(d) == ["ckpt-000000000006"]
    assert check(*load_checkpoint(d)) == 6


def test_resave_same_step(tmp_path):
    d = saved(tmp_path, steps=(1, 2))
    arrays, meta = content(2)
    save_checkpoint(d, arrays, meta)
    assert list_checkpoints(d) == ["ckpt-000000000002", "ckpt-000000000002-r1"]
    assert check(*load_checkpoint(d)) == 2


def test_stale_tmp_is_cleaned(tmp_path):
    d = saved(tmp_path, steps=(1,))
    (d / "ckpt-000000000002.tmp").mkdir()
    (d / "ckpt-000000000002.tmp" / "junk").write_text("x")
    assert check(*load_checkpoint(d)) == 1  # a leftover tmp does not disturb a load
    save_checkpoint(d, *content(2))
    assert not (d / "ckpt-000000000002.tmp").exists()
    assert check(*load_checkpoint(d)) == 2


def test_bad_meta_rejected(tmp_path):
    with pytest.raises(ValueError):
        save_checkpoint(tmp_path / "c", {"a": np.zeros(2)}, {"time": 1.0})
    with pytest.raises(TypeError):
        save_checkpoint(tmp_path / "c", {"a": np.zeros(2)}, {"step": 1, "x": object()})
    with pytest.raises(ValueError):
        save_checkpoint(tmp_path / "c", {"a/b": np.zeros(2)}, {"step": 1})


# ---------------------------------------------------------------------- bad stores


def _truncate_chunk(d):
    p = chunk(d)
    size = os.path.getsize(p)
    with open(p, "r+b") as f:
        f.truncate(size // 2)


def _flip_chunk(d):
    p = chunk(d)
    b = bytearray(open(p, "rb").read())
    for i in range(len(b) // 3, len(b) // 3 + 8):
        b[i] ^= 0x5A
    open(p, "wb").write(bytes(b))


def _delete_chunk(d):
    os.remove(chunk(d))


def _foreign(d):
    import zarr

    target = latest_dir(d)
    shutil.rmtree(target)
    g = zarr.open_group(str(target), mode="w", zarr_format=3)
    g.attrs["creator"] = "someone else"
    g.create_array("phi", data=np.zeros((2, 2)))


def _edit_attrs(d, fn):
    p = latest_dir(d) / "zarr.json"
    j = json.loads(p.read_text())
    fn(j["attributes"])
    p.write_text(json.dumps(j))


def _newer(d):
    _edit_attrs(d, lambda a: a.__setitem__("format_version", 99))


def _bad_sha(d):
    _edit_attrs(d, lambda a: a["arrays"]["theta"].__setitem__("sha256", "0" * 64))


def _manifest_extra(d):
    _edit_attrs(d, lambda a: a["arrays"].__setitem__("ghost", {"dtype": "<f4", "shape": [1], "sha256": "0"}))


def _missing_array(d):
    shutil.rmtree(latest_dir(d) / "origins")


def _garble_root_meta(d):
    p = latest_dir(d) / "zarr.json"
    p.write_bytes(p.read_bytes()[:40])


def _garble_array_meta(d):
    (latest_dir(d) / "phi" / "zarr.json").write_bytes(b"\x00\xff{garbage")


def _delete_latest(d):
    os.remove(d / "LATEST")


def _garble_latest(d):
    (d / "LATEST").write_bytes(os.urandom(64))


def _latest_wrong_json(d):
    (d / "LATEST").write_text('["ckpt-000000000002"]')


def _latest_dangling(d):
    (d / "LATEST").write_text(json.dumps({"format": "warpcell-checkpoint-pointer",
                                          "checkpoint": "ckpt-000000000099", "step": 99}))


def _latest_step_mismatch(d):
    (d / "LATEST").write_text(json.dumps({"format": "warpcell-checkpoint-pointer",
                                          "checkpoint": "ckpt-000000000002", "step": 7}))


def _empty_ckpt_dir(d):
    shutil.rmtree(latest_dir(d))
    latest_dir(d).mkdir()


BAD = {
    "truncated_chunk": (_truncate_chunk, "phi"),
    "corrupted_chunk": (_flip_chunk, "phi"),
    "deleted_chunk": (_delete_chunk, "SHA-256"),
    "foreign_zarr": (_foreign, "not a warpcell checkpoint"),
    "newer_format": (_newer, "newer"),
    "bad_checksum": (_bad_sha, "SHA-256"),
    "manifest_names_missing_array": (_manifest_extra, "ghost"),
    "missing_array": (_missing_array, "origins"),
    "garbled_group_metadata": (_garble_root_meta, "corrupt"),
    "garbled_array_metadata": (_garble_array_meta, "phi"),
    "deleted_LATEST": (_delete_latest, "LATEST"),
    "garbled_LATEST": (_garble_latest, "LATEST"),
    "LATEST_wrong_json": (_latest_wrong_json, "LATEST"),
    "LATEST_dangling": (_latest_dangling, "missing"),
    "LATEST_step_mismatch": (_latest_step_mismatch, "step"),
    "empty_checkpoint_dir": (_empty_ckpt_dir, "not a zarr"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_store(tmp_path, name):
    d = saved(tmp_path)
    damage, needle = BAD[name]
    damage(d)
    before = tree_hash(d)
    with pytest.raises(StoreError) as ei:
        load_checkpoint(d)
    msg = str(ei.value)
    assert "\n" not in msg and needle in msg, msg
    assert tree_hash(d) == before


@pytest.mark.parametrize("name", list(BAD))
def test_bad_store_fallback(tmp_path, name):
    """With fallback=True every damage to the latest checkpoint loads the older one, read-only."""
    d = saved(tmp_path)
    damage, _ = BAD[name]
    damage(d)
    before = tree_hash(d)
    # a broken LATEST pointer leaves both checkpoints intact: the newest valid is step 2
    want = 2 if name in ("deleted_LATEST", "garbled_LATEST", "LATEST_wrong_json", "LATEST_dangling") else 1
    with pytest.warns(CheckpointFallbackWarning, match=f"ckpt-00000000000{want}"):
        arrays, meta = load_checkpoint(d, fallback=True)
    assert check(arrays, meta) == want
    assert tree_hash(d) == before


def test_fallback_none_valid(tmp_path):
    d = saved(tmp_path, steps=(1,))
    _flip_chunk(d)
    with pytest.raises(StoreError, match="no valid checkpoint"):
        load_checkpoint(d, fallback=True)


def test_strict_message_mentions_fallback(tmp_path):
    d = saved(tmp_path)
    _flip_chunk(d)
    with pytest.raises(StoreError, match="fallback=True would try ckpt-000000000001"):
        load_checkpoint(d)


@pytest.mark.parametrize("kind", ["plain_dir", "file", "missing"])
def test_not_a_checkpoint_dir(tmp_path, kind):
    p = tmp_path / "x"
    if kind == "plain_dir":
        p.mkdir()
        (p / "notes.txt").write_text("hello")
    elif kind == "file":
        p.write_bytes(b"\x00" * 100)
    before = tree_hash(p) if p.exists() else None
    with pytest.raises(StoreError) as ei:
        load_checkpoint(p)
    assert "\n" not in str(ei.value) and str(p) in str(ei.value)
    if before is not None:
        assert tree_hash(p) == before


# ---------------------------------------------------------------------- kill -9


def test_kill_during_checkpoint_writes(tmp_path):
    rng = random.Random(2024)
    records = [run_trial(str(tmp_path / f"t{i}"), rng) for i in range(20)]
    # the trials must actually exercise kills after some saves completed
    assert sum(r["last"] is not None for r in records) >= 10
