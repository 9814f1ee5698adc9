"""``warpcell analyze`` and ``warpcell plot`` on a small store of planted fields with known answers."""

import hashlib
import os
import subprocess
import sys

import numpy as np
import pytest

from warpcell.trajectory import CELL_NAMES, FIELD_NAMES, TrajectoryWriter

from _planted import planted_director, q_of

LX, LY, N, R = 96, 64, 4, 5.0
A0 = np.pi * R**2
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Known answers, frame by frame.
GAPS = [(10, 8), (20, 16)]                    # planted empty rectangles (w, h) in Σφ
AREA_FACTORS = [(0.8, 1.0, 1.2, 1.0), (0.9, 0.9, 0.9, 0.9)]
V_AMP = 0.3                                   # frame 0: shear wave vx = a sin(2πy/Ly): v_rms = a/√2
V_UNIFORM = (0.3, 0.4)                        # frame 1: uniform flow: v_rms = 0.5
EXPECT = {
    "n_plus": [1, 0], "n_minus": [1, 0],
    "v_rms": [V_AMP / np.sqrt(2), 0.5], "div_abs": [0.0, 0.0],
    "empty_fraction": [w * h / (LX * LY) for w, h in GAPS],
    "area_ratio": [np.mean(f) for f in AREA_FACTORS],
}


def _frame(i):
    y, x = np.mgrid[0:LY, 0:LX].astype(float)
    f = {n: np.zeros((LY, LX)) for n in FIELD_NAMES}
    if i == 0:
        theta, _ = planted_director((LY, LX), [(24.5, 32.5, 0.5), (72.5, 32.5, -0.5)], 0.3)
        f["vx"] = V_AMP * np.sin(2 * np.pi * y / LY)
    else:
        theta = np.full((LY, LX), 0.4)
        f["vx"], f["vy"] = np.full((LY, LX), V_UNIFORM[0]), np.full((LY, LX), V_UNIFORM[1])
    f["Qxx"], f["Qxy"] = q_of(theta, 0.7)
    f["phi_sum"] = np.ones((LY, LX))
    w, h = GAPS[i]
    f["phi_sum"][:h, :w] = 0.05
    cells = {n: np.zeros(N) for n in CELL_NAMES}
    cells["area"] = A0 * np.array(AREA_FACTORS[i])
    return f, cells


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("an") / "run.zarr")
    w = TrajectoryWriter.create(path, LX, LY, N, {"scene": {"model": {"R": R}}}, dtype="float64")
    for i in range(2):
        fields, cells = _frame(i)
        w.append(10.0 * (i + 1), 100 * (i + 1), fields, cells)
    w.close()
    return path


def _cli(*args):
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "warpcell", *args], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=120)


def _digest(path):
    h = hashlib.sha256()
    for d, _dirs, files in sorted(os.walk(path)):
        for name in sorted(files):
            p = os.path.join(d, name)
            h.update(p.encode())
            with open(p, "rb") as fh:
                h.update(fh.read())
    return h.hexdigest()


def test_analyze_cli_writes_the_planted_answers(store):
    import zarr

    before = _digest(store)
    r = _cli("analyze", store)
    assert r.returncode == 0, r.stderr
    assert "2 frames analysed" in r.stdout and "+1/2" in r.stdout
    assert _digest(store) == before  # the trajectory is only read
    out = store + ".analysis.zarr"
    g = zarr.open_group(out, mode="r", zarr_format=3)
    assert g.attrs["format"] == "warpcell-analysis" and g.attrs["width"] == 24
    assert np.array_equal(g["time"][:], [10.0, 20.0]) and np.array_equal(g["step"][:], [100, 200])
    for name, want in EXPECT.items():
        a = g[name]
        assert a.metadata.dimension_names == ("time",), name
        assert np.allclose(a[:], want, atol=1e-9), (name, a[:], want)
    assert g["bend"][1] < 1e-12 and g["splay"][1] < 1e-12  # uniform director
    assert g["bend"][0] > 0 and g["splay"][0] > 0


def test_analyze_store_api_and_out_and_xarray(store, tmp_path):
    from warpcell.analysis import analyze_store

    out = str(tmp_path / "mine.zarr")
    res = analyze_store(store, out=out, width=1)
    assert res["n_plus"].tolist() == [1, 0] and res["n_minus"].tolist() == [1, 0]
    assert np.allclose(res["v_rms"], EXPECT["v_rms"])
    analyze_store(store, out=out, width=1)  # an earlier analysis is replaced
    xr = pytest.importorskip("xarray")
    ds = xr.open_zarr(out, consolidated=False)
    assert ds["v_rms"].dims == ("time",) and np.array_equal(ds["time"].values, [10.0, 20.0])


def test_plot_cli_writes_pngs(store, tmp_path):
    out = tmp_path / "plots"
    r = _cli("plot", store, "--out", str(out))
    assert r.returncode == 0, r.stderr
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["flow_000001.png", "nematic_000001.png", "phi_000001.png"]
    assert all((out / p).stat().st_size > 0 for p in pngs)


def test_plot_movie(store, tmp_path):
    from warpcell.analysis import plot_store

    paths = plot_store(store, tmp_path, frame=0, movie=True)
    assert len(paths) == 4 and all(os.path.getsize(p) > 0 for p in paths)
    assert paths[-1].endswith((".gif", ".mp4")) and "nematic_000000.png" in paths[0]


@pytest.mark.parametrize("kind", ["missing", "foreign", "file"])
def test_analyze_bad_store_is_one_line_exit_2(tmp_path, kind):
    path = tmp_path / "x.zarr"
    if kind == "foreign":
        import zarr

        zarr.open_group(str(path), mode="w", zarr_format=3).attrs["format"] = "something-else"
    elif kind == "file":
        path.write_text("not a store")
    r = _cli("analyze", str(path))
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("warpcell: ") and "Traceback" not in r.stderr
    assert not os.path.exists(str(path) + ".analysis.zarr")


def test_bad_arguments_exit_2(store, tmp_path):
    r = _cli("analyze", store, "--width", "500", "--out", str(tmp_path / "a.zarr"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "width" in r.stderr
    r = _cli("plot", store, "--frame", "7", "--out", str(tmp_path / "p"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "frame" in r.stderr
    r = _cli("analyze", store, "--out", os.path.join(store, "inside.zarr"))
    assert r.returncode == 2 and "inside" in r.stderr
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "keep.txt").write_text("x")
    r = _cli("analyze", store, "--out", str(tmp_path / "other"))
    assert r.returncode == 2 and (tmp_path / "other" / "keep.txt").exists()
