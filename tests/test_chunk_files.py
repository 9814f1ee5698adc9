"""Frames written as chunk files directly (``warpcell.chunk_files``) are the files zarr writes: the same
bytes under the same names, read back by zarr; arrays in other codecs go through zarr."""

import os

import numpy as np
import zarr

from warpcell import chunk_files, trajectory
from warpcell.trajectory import TrajectoryWriter, open_trajectory


def frames(Lx=12, Ly=10, N=5, count=20, seed=0):
    rng = np.random.default_rng(seed)
    for k in range(count):
        fields = {n: rng.standard_normal((Ly, Lx)).astype(np.float32) for n in trajectory.FIELD_NAMES}
        cells = {n: rng.standard_normal(N).astype(np.float32) for n in trajectory.CELL_NAMES}
        yield 0.5 * k, 10 * k, fields, cells


def chunk_bytes(root):
    out = {}
    for d, _, files in os.walk(root):
        for f in files:
            if f != "zarr.json":
                with open(os.path.join(d, f), "rb") as fh:
                    out[os.path.relpath(os.path.join(d, f), root)] = fh.read()
    return out


def test_direct_chunk_files_are_byte_identical_to_zarrs(tmp_path, monkeypatch):
    direct = TrajectoryWriter.create(tmp_path / "direct.zarr", 12, 10, 5)
    assert direct._chunks is not None and set(direct._chunks.dtypes) == set(direct._arrays)  # every frame array
    monkeypatch.setattr(trajectory, "writable_directly", lambda a: False)
    through_zarr = TrajectoryWriter.create(tmp_path / "zarr.zarr", 12, 10, 5)
    assert through_zarr._chunks is None
    for frame in frames():  # 20 frames: the arrays grow past GROW_FRAMES once
        direct.append(*frame)
        through_zarr.append(*frame)
    direct.close()
    through_zarr.close()
    a, b = chunk_bytes(tmp_path / "direct.zarr"), chunk_bytes(tmp_path / "zarr.zarr")
    assert len(a) == 21 * 20 + 3 and a == b  # 21 arrays x 20 frames + the three coordinate arrays
    t = open_trajectory(tmp_path / "direct.zarr", verify=True)
    last = list(frames())[-1]
    np.testing.assert_array_equal(t.field("Qxy", 19), last[2]["Qxy"])
    np.testing.assert_array_equal(t.cell("omega", 19), last[3]["omega"])
    np.testing.assert_array_equal(np.asarray(zarr.open_array(tmp_path / "direct.zarr" / "step")), 10 * np.arange(20))


def test_the_commit_writes_the_root_metadata_zarr_writes(tmp_path):
    """frames_complete goes into the root's zarr.json without zarr: the file is the one zarr's attrs write."""
    w = TrajectoryWriter.create(tmp_path / "s.zarr", 12, 10, 5)
    for frame in list(frames())[:2]:
        w.append(*frame)
    ours = (tmp_path / "s.zarr" / "zarr.json").read_bytes()
    zarr.open_group(tmp_path / "s.zarr", mode="r+").attrs["frames_complete"] = 2
    assert (tmp_path / "s.zarr" / "zarr.json").read_bytes() == ours
    assert open_trajectory(tmp_path / "s.zarr").attrs["frames_complete"] == 2


def test_arrays_in_other_codecs_are_written_through_zarr(tmp_path):
    g = zarr.open_group(tmp_path / "g.zarr", mode="w")
    zstd1 = zarr.codecs.ZstdCodec(level=1, checksum=True)
    slash = {"name": "default", "configuration": {"separator": "/"}}
    dot = {"name": "default", "configuration": {"separator": "."}}
    cases = {
        "ours": (True, dict(compressors=zstd1, chunks=(1, 4), chunk_key_encoding=dot)),
        "format_1": (True, dict(compressors=zstd1, chunks=(1, 4), chunk_key_encoding=slash)),
        "level3": (False, dict(compressors=zarr.codecs.ZstdCodec(level=3, checksum=True), chunks=(1, 4),
                               chunk_key_encoding=dot)),
        "blosc": (False, dict(compressors=zarr.codecs.BloscCodec(), chunks=(1, 4), chunk_key_encoding=dot)),
        "two_frames": (False, dict(compressors=zstd1, chunks=(2, 4), chunk_key_encoding=dot)),
        "v2_keys": (False, dict(compressors=zstd1, chunks=(1, 4),
                                chunk_key_encoding={"name": "v2", "configuration": {"separator": "."}})),
        "big_endian": (False, dict(compressors=zstd1, chunks=(1, 4), chunk_key_encoding=dot,
                                   serializer=zarr.codecs.BytesCodec(endian="big"))),
    }
    for name, (expected, kw) in cases.items():
        a = g.create_array(name, shape=(0, 4), dtype="float32", **kw)
        assert chunk_files.writable_directly(a) is expected, name
