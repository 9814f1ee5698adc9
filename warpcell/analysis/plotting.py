"""Snapshots of the tissue (Σφ, director and defects, flow) and movies of them, with matplotlib.

Axes show x to the right and y up (``origin="lower"``), matching the [y, x] arrays. The
``plot_*`` functions draw on any Axes; movies render off-screen on an Agg canvas, so importing
this module never switches the user's matplotlib backend.
"""

import shutil
from pathlib import Path

import numpy as np
from matplotlib import animation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .flow import vorticity
from .nematic import director


def _sparse_grid(shape, step):
    ly, lx = shape
    return np.meshgrid(np.arange(step // 2, lx, step), np.arange(step // 2, ly, step))


def plot_nematic(ax, Qxx, Qxy, defects=None, step=8):
    """Director as headless segments every ``step`` nodes; +½ green circles, -½ blue triangles."""
    theta = director(Qxx, Qxy)
    x, y = _sparse_grid(theta.shape, step)
    t = theta[y, x]
    ax.quiver(x, y, np.cos(t), np.sin(t), headwidth=0, headlength=0, headaxislength=0,
              pivot="middle", scale=1.4 / step, scale_units="xy", width=0.003, color="k")
    if defects is not None:
        plus, minus = defects.of_charge(0.5), defects.of_charge(-0.5)
        ax.plot(plus.x, plus.y, "o", color="tab:green", ms=6, label="+1/2")
        ax.plot(minus.x, minus.y, "^", color="tab:blue", ms=6, label="-1/2")
    _frame(ax, theta.shape)


def plot_phi(ax, phi_total, cell_fields=None):
    """Σφ as an image; with per-cell fields (full-lattice arrays), each cell's φ = ½ contour."""
    im = ax.imshow(phi_total, origin="lower", cmap="viridis", interpolation="nearest")
    if cell_fields is not None:
        for phi in cell_fields:
            ax.contour(phi, levels=[0.5], colors="w", linewidths=0.6)
    _frame(ax, np.shape(phi_total))
    return im


def plot_flow(ax, vx, vy, step=8):
    """Vorticity as a diverging image with velocity arrows every ``step`` nodes on top."""
    w = vorticity(vx, vy)
    lim = float(np.max(np.abs(w))) or 1.0
    im = ax.imshow(w, origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim, interpolation="nearest")
    x, y = _sparse_grid(w.shape, step)
    ax.quiver(x, y, vx[y, x], vy[y, x], color="k", pivot="middle")
    _frame(ax, w.shape)
    return im


def _frame(ax, shape):
    ax.set_xlim(-0.5, shape[1] - 0.5)
    ax.set_ylim(-0.5, shape[0] - 0.5)
    ax.set_aspect("equal")


def write_movie(frames_callback, n_frames, path, fps=10, figsize=(6, 6), dpi=100):
    """Write ``n_frames`` frames drawn by ``frames_callback(fig, i)`` to a movie; return its path.

    MP4 through ffmpeg when it is on PATH, otherwise a GIF through Pillow (the suffix of
    ``path`` is changed to .gif then). The callback draws on a cleared figure each time.
    """
    path = Path(path)
    if shutil.which("ffmpeg"):
        writer, path = animation.FFMpegWriter(fps=fps), path.with_suffix(".mp4")
    else:
        writer, path = animation.PillowWriter(fps=fps), path.with_suffix(".gif")
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    with writer.saving(fig, str(path), dpi):
        for i in range(n_frames):
            fig.clf()
            frames_callback(fig, i)
            writer.grab_frame()
    return path
