"""Plotting smoke tests: the right artists appear and files are written (Agg, no display)."""

import shutil
import subprocess

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from warpcell.analysis import defects  # noqa: E402
from warpcell.analysis import plot_flow, plot_nematic, plot_phi, write_movie  # noqa: E402

from _planted import planted_director, q_of  # noqa: E402

SHAPE = (48, 64)


def test_plot_nematic_marks_each_defect_with_its_symbol(tmp_path):
    theta, _ = planted_director(SHAPE, [(16.5, 20.5, 0.5), (48.5, 30.5, -0.5)], 0.2)
    qxx, qxy = q_of(theta)
    found = defects(qxx, qxy)
    fig, ax = plt.subplots()
    plot_nematic(ax, qxx, qxy, found, step=4)
    lines = {ln.get_marker(): ln for ln in ax.get_lines()}
    assert np.allclose(lines["o"].get_xydata(), [[16.5, 20.5]])
    assert np.allclose(lines["^"].get_xydata(), [[48.5, 30.5]])
    fig.savefig(tmp_path / "n.png")
    plt.close(fig)
    assert (tmp_path / "n.png").stat().st_size > 0


def test_plot_phi_draws_one_contour_set_per_cell_and_plot_flow(tmp_path):
    y, x = np.mgrid[0:SHAPE[0], 0:SHAPE[1]]
    cells = [np.exp(-((x - cx) ** 2 + (y - 24) ** 2) / 50.0) for cx in (16, 40)]
    fig, (a, b) = plt.subplots(1, 2)
    plot_phi(a, sum(cells), cells)
    assert len(a.collections) == 2
    plot_flow(b, np.sin(2 * np.pi * y / SHAPE[0]), np.zeros(SHAPE))
    assert len(b.images) == 1
    fig.savefig(tmp_path / "p.png")
    plt.close(fig)


def test_write_movie_writes_all_frames(tmp_path, monkeypatch):
    monkeypatch.setattr("shutil.which", lambda name: None)  # force the Pillow path
    seen = []

    def draw(fig, i):
        seen.append(i)
        ax = fig.add_subplot()
        plot_phi(ax, np.roll(np.eye(16), i, axis=1))

    path = write_movie(draw, 3, tmp_path / "m.mp4", figsize=(2, 2), dpi=40)
    assert path.suffix == ".gif" and seen == [0, 1, 2]
    with Image.open(path) as im:
        assert im.n_frames == 3


@pytest.mark.skipif(shutil.which("ffmpeg") is None or shutil.which("ffprobe") is None, reason="needs ffmpeg")
def test_write_movie_writes_mp4_with_ffmpeg(tmp_path):
    def draw(fig, i):
        plot_phi(fig.add_subplot(), np.roll(np.eye(16), i, axis=1))

    path = write_movie(draw, 4, tmp_path / "m.mp4", figsize=(2, 2), dpi=40)
    assert path.suffix == ".mp4"
    probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-show_entries", "stream=nb_read_frames",
                            "-of", "csv=p=0", str(path)], capture_output=True, text=True, check=True)
    assert int(probe.stdout.strip()) == 4
