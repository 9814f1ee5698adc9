"""Trajectory store: round trip, kill -9 mid-append, truncation on reopen, bad stores, xarray."""

import json
import os
import random
import shutil
import subprocess
import sys
import threading
import time as _time

import numpy as np
import pytest

from test_checkpoint import tree_hash
from traj_kill import LX, LY, N, REPO, check_frames, frame
from warpcell import trajectory
from warpcell.errors import StoreError
from warpcell.trajectory import FORMAT_VERSION, TrajectoryWriter, open_trajectory


def array_lengths(store):
    """The time lengths of a store's arrays as zarr sees them (fill frames included), as a set."""
    import zarr

    raw = zarr.open_group(store, mode="r")
    return {raw[n].shape[0] for n in ("phi_sum", "cell_x", "time", "step")}


def make(path, n, **kw):
    w = TrajectoryWriter.create(path, LX, LY, N, {"scene": {"model": {"zeta": 0.02}}, "note": "x"}, **kw)
    for k in range(n):
        assert w.append(*frame(k)) == k
    return w


def test_chunk_files_lie_in_their_arrays_directory(tmp_path):
    """Format 2: frame i of an array is the file c.i.0... beside its zarr.json, so storing a frame makes no
    directory (format 1's directory per array and frame made its file writes 2.5 times slower, session 19)."""
    p = tmp_path / "store"
    make(p, 3)
    assert sorted(f.name for f in (p / "phi_sum").iterdir()) == ["c.0.0.0", "c.1.0.0", "c.2.0.0", "zarr.json"]
    assert sorted(f.name for f in (p / "cell_x").iterdir()) == ["c.0.0", "c.1.0", "c.2.0", "zarr.json"]
    assert sorted(f.name for f in (p / "time").iterdir()) == ["c.0", "c.1", "c.2", "zarr.json"]


@pytest.mark.parametrize("separator", [".", "/"])
def test_fsync_finds_every_frames_files(tmp_path, monkeypatch, separator):
    """``fsync=True`` syncs each frame's chunk files and their directory (format 2, and format 1's layout) before
    the commit: every path it syncs exists."""
    synced = []
    monkeypatch.setattr(trajectory, "_CKE", {"name": "default", "configuration": {"separator": separator}})
    monkeypatch.setattr(trajectory, "_fsync", synced.append)
    p = tmp_path / "store"
    make(p, 2, fsync=True).close()
    assert all(os.path.exists(s) for s in synced)
    chunks = {s for s in synced if os.path.isfile(s) and os.path.basename(s) != "zarr.json"}
    assert len(chunks) == 2 * 21  # every array's chunk of both frames
    assert {os.path.dirname(c) for c in chunks} <= set(synced)  # and the directories that name them
    check_frames(open_trajectory(p, verify=True))


def test_a_format_1_store_is_read_and_appended_to(tmp_path, monkeypatch):
    """A store from before format 2 (a directory per frame: c/i/0/0) is read, and a resumed run appends to it in
    its own layout."""
    p = tmp_path / "store"
    with monkeypatch.context() as m:
        m.setattr(trajectory, "_CKE", {"name": "default", "configuration": {"separator": "/"}})
        m.setattr(trajectory, "FORMAT_VERSION", 1)
        make(p, 2).close()
    assert (p / "phi_sum" / "c" / "1" / "0" / "0").is_file()
    w = TrajectoryWriter.open(p)
    for k in (2, 3):
        assert w.append(*frame(k)) == k
    w.close()
    assert (p / "phi_sum" / "c" / "3" / "0" / "0").is_file() and not list((p / "phi_sum").glob("c.*"))
    t = open_trajectory(p, verify=True)
    assert len(t) == 4 and t.attrs["format_version"] == 1
    check_frames(t)


def test_round_trip(tmp_path):
    p = tmp_path / "store"
    w = make(p, 4)
    assert w.frames_complete == 4
    t = open_trajectory(p, verify=True)
    assert len(t) == 4 and t.Lx == LX and t.Ly == LY and t.N == N
    assert t.scene == {"model": {"zeta": 0.02}} and t.attrs["note"] == "x"
    assert t.attrs["format"] == "warpcell-trajectory" and t.attrs["format_version"] == 2
    assert t.attrs["warpcell_version"]
    np.testing.assert_array_equal(t.time, [0.0, 2.5, 5.0, 7.5])
    np.testing.assert_array_equal(t.step, [3, 13, 23, 33])
    assert t.field("phi_sum").shape == (4, LY, LX) and t.field("phi_sum").dtype == np.float32
    assert t.cell("area").shape == (4, N)
    assert t.field("Qxx", [0, 2]).shape == (2, LY, LX)
    check_frames(t)


def test_float64_and_custom_names(tmp_path):
    w = TrajectoryWriter.create(tmp_path / "s", 8, 8, 2, dtype="float64",
                                field_names=["phi_sum"], cell_names=["x", "y"])
    w.append(0.0, 0, {"phi_sum": np.ones((8, 8))}, {"x": [1.0, 2.0], "y": [3.0, 4.0]})
    t = open_trajectory(tmp_path / "s")
    assert t.field("phi_sum").dtype == np.float64 and t.cell_names == ("x", "y")


def test_append_validation(tmp_path):
    w = make(tmp_path / "s", 1)
    _, _, f, c = frame(1)
    with pytest.raises(ValueError, match="not after"):
        w.append(1.0, 3, f, c)
    with pytest.raises(ValueError, match="fields must be exactly"):
        w.append(1.0, 20, {k: v for k, v in f.items() if k != "Qxx"}, c)
    with pytest.raises(ValueError, match="shape"):
        w.append(1.0, 20, dict(f, Qxx=np.zeros((LX, LY))), c)
    with pytest.raises(ValueError, match="shape"):
        w.append(1.0, 20, f, dict(c, area=np.zeros(N + 1)))
    assert open_trajectory(tmp_path / "s").n_frames == 1


def test_create_refuses_existing(tmp_path):
    make(tmp_path / "s", 1)
    with pytest.raises(StoreError, match="not empty"):
        TrajectoryWriter.create(tmp_path / "s", LX, LY, N)
    TrajectoryWriter.create(tmp_path / "s", LX, LY, N, overwrite=True)
    assert open_trajectory(tmp_path / "s").n_frames == 0


def test_overwrite_deletes_the_old_store_in_the_background_and_leftovers_of_killed_runs(tmp_path, monkeypatch):
    """The old store is renamed out of the way at once and deleted on a thread; a half-deleted one that a killed
    process left beside it goes too, and nothing of another store's name is touched."""
    make(tmp_path / "s", 3)
    left = tmp_path / ".s.discarded-0badcafe"  # as a process killed while deleting would leave it
    shutil.copytree(tmp_path / "s", left)
    make(tmp_path / "t", 1)
    other = tmp_path / ".t.discarded-feedbeef"
    other.mkdir()
    held, rmtree = threading.Event(), shutil.rmtree
    monkeypatch.setattr(trajectory.shutil, "rmtree", lambda d, **kw: (held.wait(30), rmtree(d, **kw)))
    TrajectoryWriter.create(tmp_path / "s", LX, LY, N, overwrite=True)  # returns while the deletion is held
    assert open_trajectory(tmp_path / "s").n_frames == 0
    assert len([n for n in os.listdir(tmp_path) if n.startswith(".s.discarded-")]) == 2
    held.set()
    trajectory.wait_for_discards()
    assert sorted(os.listdir(tmp_path)) == [".t.discarded-feedbeef", "s", "t"]
    assert open_trajectory(tmp_path / "t").n_frames == 1


def test_overwrite_refuses_a_link_and_leaves_the_store_behind_it(tmp_path):
    make(tmp_path / "real", 2)
    os.symlink(tmp_path / "real", tmp_path / "link")
    with pytest.raises(StoreError, match="symbolic link"):
        TrajectoryWriter.create(tmp_path / "link", LX, LY, N, overwrite=True)
    assert open_trajectory(tmp_path / "real").n_frames == 2


def _partial_append(path, k):
    """Simulate a crash inside append: some arrays grown and written, frames_complete unchanged."""
    w = TrajectoryWriter.open(path)
    time, step, fields, cells = frame(k)
    for name in ["phi_sum", "Qxx", "time", "cell_area"]:
        a = w._arrays[name]
        a.resize((k + 1, *a.shape[1:]))
        a[k] = time if name == "time" else (cells["area"] if name == "cell_area" else fields[name])
    w._arrays["vx"].resize((k + 1, LY, LX))  # announced but never written


def test_incomplete_frame_hidden_and_truncated(tmp_path):
    p = tmp_path / "s"
    make(p, 3)
    _partial_append(p, 3)
    (p / "zarr.deadbeef.partial").write_bytes(b"{")  # a torn temporary file of zarr
    t = open_trajectory(p, verify=True)
    assert t.n_frames == 3 and len(t.time) == 3
    check_frames(t)
    w = TrajectoryWriter.open(p)
    assert w.frames_complete == 3
    assert all(a.shape[0] == 3 for a in w._arrays.values())
    assert not (p / "zarr.deadbeef.partial").exists()
    w.append(*frame(3))
    w.append(*frame(4))
    t = open_trajectory(p, verify=True)
    assert t.n_frames == 5
    check_frames(t)


def test_truncate_after_step(tmp_path):
    p = tmp_path / "s"
    make(p, 5)  # steps 3, 13, 23, 33, 43
    w = TrajectoryWriter.open(p, truncate_after_step=23)
    assert w.frames_complete == 3
    assert open_trajectory(p).n_frames == 3
    w.append(*frame(3))
    t = open_trajectory(p, verify=True)
    assert t.n_frames == 4
    check_frames(t)


def _kill_trial(path, rng):
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, os.path.join(REPO, "tests", "traj_kill.py"), str(path)],
                            stdout=subprocess.PIPE, text=True, env=env, cwd=REPO)
    assert proc.stdout.readline().strip() == "ready"
    _time.sleep(rng.uniform(0.05, 0.5))
    proc.kill()
    out, _ = proc.communicate()
    done = [int(l.split()[1]) for l in out.splitlines() if l.startswith("frame ")]
    n_reported = done[-1] + 1 if done else 0
    t = open_trajectory(path, verify=True)
    # frames_complete is set before append returns: reported frames are all there, and at
    # most the one in flight more
    assert n_reported <= t.n_frames <= n_reported + 1, (n_reported, t.n_frames)
    check_frames(t)
    n = t.n_frames
    w = TrajectoryWriter.open(path)
    assert all(a.shape[0] == n for a in w._arrays.values())
    w.append(*frame(n))
    t = open_trajectory(path, verify=True)
    assert t.n_frames == n + 1
    check_frames(t, start=max(0, n - 1))
    return n_reported


def test_kill_during_appends(tmp_path):
    rng = random.Random(7)
    reported = [_kill_trial(tmp_path / f"s{i}", rng) for i in range(6)]
    assert sum(r > 0 for r in reported) >= 3


def test_xarray_open(tmp_path):
    xr = pytest.importorskip("xarray")
    p = tmp_path / "s"
    make(p, 3)
    ds = xr.open_zarr(p, consolidated=False)
    assert ds["phi_sum"].dims == ("time", "y", "x")
    assert ds["cell_area"].dims == ("time", "cell")
    assert dict(ds.sizes)["x"] == LX and dict(ds.sizes)["y"] == LY and dict(ds.sizes)["cell"] == N
    assert "step" in ds.coords and ds.attrs["format"] == "warpcell-trajectory"
    # a store cut short mid-append has arrays of unequal length: to_xarray shows complete frames
    _partial_append(p, 3)
    ds2 = open_trajectory(p).to_xarray()
    assert ds2.sizes["time"] == 3
    np.testing.assert_array_equal(ds2["step"].values, [3, 13, 23])
    np.testing.assert_array_equal(ds2["Qxy"].isel(time=2).values, frame(2)[2]["Qxy"])
    np.testing.assert_array_equal(ds2["cell_theta"].isel(time=1).values, frame(1)[3]["theta"])


# ---------------------------------------------------------------------- bad stores


def _chunk(p, name, i=1):
    """Frame i's chunk file of array ``name``: c.<i>.0... (format 2) or c/<i>/0... (format 1)."""
    flat = sorted([*(p / name).glob(f"c.{i}"), *(p / name).glob(f"c.{i}.*")])
    if flat:
        return str(flat[0])
    d = p / name / "c" / str(i)
    if d.is_file():
        return str(d)
    return next(os.path.join(a, f) for a, _, fs in os.walk(d) for f in fs)


def _root_attrs(p, fn):
    j = json.loads((p / "zarr.json").read_text())
    fn(j["attributes"])
    (p / "zarr.json").write_text(json.dumps(j))


def _foreign(p):
    import zarr

    shutil.rmtree(p)
    g = zarr.open_group(str(p), mode="w", zarr_format=3)
    g.attrs["program"] = "other"
    g.create_array("time", data=np.arange(3.0))


def _v2_zarr(p):
    shutil.rmtree(p)
    p.mkdir()
    (p / ".zgroup").write_text('{"zarr_format": 2}')


def _checkpoint_dir(p):
    from warpcell.checkpoint import save_checkpoint

    shutil.rmtree(p)
    save_checkpoint(p.parent / "ck", {"a": np.zeros(3)}, {"step": 1})
    shutil.copytree(p.parent / "ck" / "ckpt-000000000001", p)


def _flip(path):
    b = bytearray(open(path, "rb").read())
    for i in range(len(b) // 2, min(len(b), len(b) // 2 + 6)):
        b[i] ^= 0xFF
    open(path, "wb").write(bytes(b))


def _truncate(path):
    with open(path, "r+b") as f:
        f.truncate(os.path.getsize(path) // 2)


BAD_OPEN = {
    "foreign_zarr": (_foreign, "not a warpcell trajectory"),
    "zarr_v2_only": (_v2_zarr, "not a zarr v3"),
    "checkpoint_not_trajectory": (_checkpoint_dir, "warpcell checkpoint"),
    "newer_format": (lambda p: _root_attrs(p, lambda a: a.__setitem__("format_version", FORMAT_VERSION + 1)), "newer"),
    "frames_complete_garbled": (lambda p: _root_attrs(p, lambda a: a.__setitem__("frames_complete", "many")), "corrupt"),
    "frames_complete_too_big": (lambda p: _root_attrs(p, lambda a: a.__setitem__("frames_complete", 9)), "frames_complete"),
    "truncated_root_metadata": (lambda p: _truncate(p / "zarr.json"), "corrupt"),
    "garbage_root_metadata": (lambda p: (p / "zarr.json").write_bytes(os.urandom(200)), "corrupt"),
    "corrupt_array_metadata": (lambda p: _truncate(p / "Qxy" / "zarr.json"), "Qxy"),
    "missing_array": (lambda p: shutil.rmtree(p / "cell_tau"), "cell_tau"),
    "corrupt_time_chunk": (lambda p: _flip(_chunk(p, "time")), "time"),
    "truncated_step_chunk": (lambda p: _truncate(_chunk(p, "step")), "step"),
    "corrupt_field_chunk_verify": (lambda p: _flip(_chunk(p, "pressure")), "pressure"),
    "truncated_cell_chunk_verify": (lambda p: _truncate(_chunk(p, "cell_omega")), "cell_omega"),
    "deleted_field_chunk_verify": (lambda p: os.remove(_chunk(p, "vy")), "vy"),
}


@pytest.mark.parametrize("name", list(BAD_OPEN))
def test_bad_store(tmp_path, name):
    p = tmp_path / "s"
    make(p, 3)
    damage, needle = BAD_OPEN[name]
    damage(p)
    before = tree_hash(p)
    with pytest.raises(StoreError) as ei:
        open_trajectory(p, verify=True)
    msg = str(ei.value)
    assert "\n" not in msg and needle in msg, msg
    assert tree_hash(p) == before


@pytest.mark.parametrize("name", ["corrupt_field_chunk_verify", "truncated_cell_chunk_verify",
                                  "deleted_field_chunk_verify"])
def test_corrupt_chunk_found_on_read(tmp_path, name):
    p = tmp_path / "s"
    make(p, 3)
    damage, needle = BAD_OPEN[name]
    damage(p)
    before = tree_hash(p)
    t = open_trajectory(p)  # lazy: opens
    getter = t.cell if needle.startswith("cell_") else t.field
    key = needle[5:] if needle.startswith("cell_") else needle
    getter(key, 0)  # frame 0 is intact
    with pytest.raises(StoreError) as ei:
        getter(key)
    assert "\n" not in str(ei.value) and needle in str(ei.value)
    assert tree_hash(p) == before


@pytest.mark.parametrize("kind", ["missing", "file", "plain_dir"])
def test_not_a_store(tmp_path, kind):
    p = tmp_path / "x"
    if kind == "file":
        p.write_text("hello")
    elif kind == "plain_dir":
        p.mkdir()
        (p / "a.txt").write_text("hello")
    with pytest.raises(StoreError) as ei:
        open_trajectory(p)
    assert "\n" not in str(ei.value) and str(p) in str(ei.value)
    with pytest.raises(StoreError):
        TrajectoryWriter.open(p)


def test_store_with_checkpoints_subdir(tmp_path):
    """STORE/checkpoints (not a zarr node) does not disturb the trajectory or xarray."""
    from warpcell.checkpoint import load_checkpoint, save_checkpoint

    p = tmp_path / "s"
    make(p, 2).close()  # closing trims the arrays to the complete frames (they grow ahead of them)
    save_checkpoint(p / "checkpoints", {"a": np.arange(3)}, {"step": 5})
    t = open_trajectory(p, verify=True)
    assert t.n_frames == 2
    assert load_checkpoint(p / "checkpoints")[1]["step"] == 5
    xr = pytest.importorskip("xarray")
    ds = xr.open_zarr(p, consolidated=False)
    assert "a" not in ds and ds.sizes["time"] == 2


def test_arrays_grow_in_blocks_and_trim_to_the_complete_frames(tmp_path):
    """Arrays grow GROW_FRAMES at first, then by as many frames as they hold (a metadata write per array
    per doubling): between trims the fill frames past frames_complete are invisible to readers, and
    trim() / close() removes them."""
    g = TrajectoryWriter.GROW_FRAMES
    p = tmp_path / "s"
    w = make(p, 3)
    assert array_lengths(p) == {g}
    assert len(open_trajectory(p, verify=True)) == 3
    w.trim()
    assert array_lengths(p) == {3}
    w.append(*frame(3))  # grows again after a trim
    assert array_lengths(p) == {3 + g}
    for k in range(4, 3 + g + 1):
        w.append(*frame(k))
    assert array_lengths(p) == {2 * (3 + g)}  # frame 3 + g found the arrays full: they doubled
    assert len(open_trajectory(p, verify=True)) == 4 + g
    w.close()
    assert array_lengths(p) == {4 + g}
    np.testing.assert_array_equal(open_trajectory(p, verify=True).step, [frame(k)[1] for k in range(4 + g)])
    with pytest.raises(ValueError, match="frames must be an int >= 0"):
        TrajectoryWriter.create(tmp_path / "bad", LX, LY, N, frames=-1)


def test_io_modules_do_not_import_warp():
    code = ("import sys, warpcell.scene, warpcell.checkpoint, warpcell.trajectory; "
            "assert 'warp' not in sys.modules, 'warp imported'")
    env = dict(os.environ, PYTHONPATH=REPO)
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=REPO)
