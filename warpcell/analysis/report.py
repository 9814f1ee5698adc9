"""Whole-store analysis and snapshots: the ``warpcell analyze`` and ``warpcell plot`` commands.

:func:`analyze_store` reads a trajectory store frame by frame, computes the paper's per-frame
observables and writes them as 1-D arrays over ``time`` into a separate zarr v3 store
(default ``<STORE>.analysis.zarr``, a sibling of the trajectory; the trajectory is only read).
:func:`plot_store` writes PNG snapshots of one frame and optionally a movie of all frames.
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import ParameterError, StoreError
from ..trajectory import open_trajectory
from .flow import divergence, v_rms, vorticity_correlation, vorticity_length
from .gaps import empty_fraction
from .nematic import bend_splay
from .topology import defects

__all__ = ["ANALYSIS_FORMAT", "OBSERVABLES", "analyze_store", "plot_store", "default_out"]

ANALYSIS_FORMAT = "warpcell-analysis"
ANALYSIS_FORMAT_VERSION = 1

# name -> (long_name, fields / cell quantities it needs)
OBSERVABLES = {
    "bend": ("total bend of the coarse-grained director, sum (curl n)^2/2", ("Qxx", "Qxy")),
    "splay": ("total splay of the coarse-grained director, sum (div n)^2/2", ("Qxx", "Qxy")),
    "n_plus": ("number of +1/2 defects", ("Qxx", "Qxy")),
    "n_minus": ("number of -1/2 defects", ("Qxx", "Qxy")),
    "v_rms": ("root-mean-square tissue speed", ("vx", "vy")),
    "div_abs": ("mean |div v| of the tissue velocity", ("vx", "vy")),
    "vorticity_length": ("first minimum of the vorticity correlation C_w(r) (NaN if none)", ("vx", "vy")),
    "empty_fraction": ("fraction of the lattice with phi_sum < 0.2", ("phi_sum",)),
    "area_ratio": ("mean cell area / (pi R^2)", ("cell:area",)),
}


def default_out(store: str) -> str:
    """``<store>.analysis.zarr`` next to the trajectory store."""
    return os.path.normpath(os.fspath(store)).rstrip(os.sep) + ".analysis.zarr"


def _check_width(width, Lx: int, Ly: int) -> int:
    if isinstance(width, bool) or not isinstance(width, (int, np.integer)) or not 1 <= width <= min(Lx, Ly):
        raise ParameterError(f"coarse-graining width must be an integer in 1..{min(Lx, Ly)} "
                             f"(the shorter lattice side), got {width!r}")
    return int(width)


def _radius(traj) -> float:
    try:
        return float(traj.scene["model"]["R"])
    except (TypeError, KeyError, ValueError):
        return float("nan")


def _has(traj, need: str) -> bool:
    if need.startswith("cell:"):
        return need[5:] in traj.cell_names
    return need in traj.field_names


def _prepare_out(out: str, store: str) -> None:
    """Refuse an output inside (or equal to) the trajectory, or a foreign existing directory."""
    import shutil

    src, dst = os.path.realpath(store), os.path.realpath(out)
    if dst == src or dst.startswith(src + os.sep):
        raise ParameterError(f"{out}: the analysis store may not be inside the trajectory store {store}")
    if not os.path.exists(out):
        return
    if not os.path.isdir(out):
        raise StoreError(f"{out}: exists and is a file; pass another --out")
    if not os.listdir(out):
        return
    try:
        import json

        with open(os.path.join(out, "zarr.json")) as f:
            fmt = json.load(f).get("attributes", {}).get("format")
    except Exception:
        fmt = None
    if fmt != ANALYSIS_FORMAT:
        raise StoreError(f"{out}: exists and is not a warpcell analysis store; refusing to overwrite it")
    shutil.rmtree(out)  # an older analysis of this store: recomputed from scratch


def analyze_store(store, out=None, width=24) -> dict:
    """Per-frame observables of the trajectory ``store``; written to ``out`` and returned.

    Returns a dict of 1-D numpy arrays over the complete frames: ``time``, ``step``, ``bend``,
    ``splay`` (coarse-grained over ``width`` nodes), ``n_plus``, ``n_minus`` (defects of the
    ``width``-averaged Q), ``v_rms``, ``div_abs`` (mean |∇·v|), ``vorticity_length``,
    ``empty_fraction`` (Σφ < 0.2), ``area_ratio`` (mean cell area / πR², R from the scene).
    An observable whose inputs the store lacks is NaN. ``out`` (default
    ``<store>.analysis.zarr``) is a zarr v3 group with one array per observable,
    ``dimension_names=["time"]``, and the ``time`` and ``step`` coordinates; an earlier analysis
    there is replaced, anything else is refused. ``out=False`` writes nothing.
    """
    store = os.fspath(store)
    traj = open_trajectory(store)
    width = _check_width(width, traj.Lx, traj.Ly)
    R = _radius(traj)
    A0 = np.pi * R * R
    n = traj.n_frames
    res = {k: np.full(n, np.nan) for k in OBSERVABLES}
    ok = {k: all(_has(traj, need) for need in needs) for k, (_, needs) in OBSERVABLES.items()}
    for i in range(n):
        if ok["bend"]:
            qxx, qxy = traj.field("Qxx", i).astype(float), traj.field("Qxy", i).astype(float)
            res["bend"][i], res["splay"][i] = bend_splay(qxx, qxy, width)
            found = defects(qxx, qxy, width)
            res["n_plus"][i] = len(found.of_charge(0.5))
            res["n_minus"][i] = len(found.of_charge(-0.5))
        if ok["v_rms"]:
            vx, vy = traj.field("vx", i).astype(float), traj.field("vy", i).astype(float)
            res["v_rms"][i] = v_rms(vx, vy)
            res["div_abs"][i] = float(np.mean(np.abs(divergence(vx, vy))))
            with np.errstate(invalid="ignore", divide="ignore"):  # ω ≡ 0: C_ω undefined, length NaN
                res["vorticity_length"][i] = vorticity_length(*vorticity_correlation(vx, vy))
        if ok["empty_fraction"]:
            res["empty_fraction"][i] = empty_fraction(traj.field("phi_sum", i))
        if ok["area_ratio"]:
            res["area_ratio"][i] = float(np.mean(traj.cell("area", i))) / A0
    for k in ("n_plus", "n_minus"):
        if ok[k]:
            res[k] = res[k].astype(np.int64)
    result = {"time": np.asarray(traj.time, dtype=np.float64), "step": np.asarray(traj.step, dtype=np.int64), **res}
    if out is not False:
        _write(default_out(store) if out is None else os.fspath(out), store, traj, result, width, R)
    return result


def _write(out: str, store: str, traj, result: dict, width: int, R: float) -> None:
    import zarr
    from zarr.storage import LocalStore

    _prepare_out(out, store)
    g = zarr.open_group(store=LocalStore(out), mode="w", zarr_format=3)
    n = len(result["time"])
    chunks = (max(n, 1),)
    for name, values in result.items():
        if name == "time":
            attrs = {"long_name": "simulation time (time units)"}
        elif name == "step":
            attrs = {"long_name": "integration step"}
        else:
            attrs = {"long_name": OBSERVABLES[name][0], "coordinates": "step"}
        fill = -1 if values.dtype.kind == "i" else float("nan")
        a = g.create_array(name, shape=(n,), chunks=chunks, dtype=values.dtype, fill_value=fill,
                           dimension_names=["time"], attributes=attrs)
        if n:
            a[:] = values
    g.attrs.update({
        "format": ANALYSIS_FORMAT,
        "format_version": ANALYSIS_FORMAT_VERSION,
        "source": os.path.abspath(store),
        "source_frames": traj.n_frames,
        "width": width,
        "R": R,
        "empty_threshold": 0.2,
        "observables": list(OBSERVABLES),
    })


# ---------------------------------------------------------------------------- plotting

def plot_store(store, out_dir, frame=-1, movie=False, width=24, step=None) -> list:
    """PNG snapshots of frame ``frame`` of ``store`` in ``out_dir``; returns the paths written.

    ``nematic_<i>.png``: director of the ``width``-averaged Q with its defects (+½ green
    circles, −½ blue triangles); ``phi_<i>.png``: Σφ; ``flow_<i>.png``: vorticity with
    velocity arrows (``i`` = frame index), on an Agg canvas (the pyplot backend is untouched). With ``movie=True`` also ``movie.mp4`` (ffmpeg on
    PATH) or ``movie.gif`` over all frames, one row of the three panels per frame.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .coarse import coarse_grain
    from .plotting import plot_flow, plot_nematic, plot_phi, write_movie

    store = os.fspath(store)
    traj = open_trajectory(store)
    if traj.n_frames == 0:
        raise StoreError(f"{store}: has no complete frames to plot")
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or not -traj.n_frames <= frame < traj.n_frames:
        raise ParameterError(f"frame must be an integer in {-traj.n_frames}..{traj.n_frames - 1}, got {frame!r}")
    width = _check_width(min(int(width), traj.Lx, traj.Ly), traj.Lx, traj.Ly)  # clamped to the lattice
    missing = [f for f in ("phi_sum", "Qxx", "Qxy", "vx", "vy") if f not in traj.field_names]
    if missing:
        raise StoreError(f"{store}: lacks the field(s) {', '.join(missing)} needed for plotting")
    arrow = step or max(2, min(traj.Lx, traj.Ly) // 16)
    os.makedirs(out_dir, exist_ok=True)

    def load(i):
        f = {n: traj.field(n, i).astype(float) for n in ("phi_sum", "Qxx", "Qxy", "vx", "vy")}
        f["Qxx_cg"], f["Qxy_cg"] = coarse_grain(f["Qxx"], width), coarse_grain(f["Qxy"], width)
        return f

    def draw_nematic(ax, f, t):
        plot_nematic(ax, f["Qxx_cg"], f["Qxy_cg"], defects(f["Qxx"], f["Qxy"], width), step=arrow)
        ax.set_title(f"director (width {width}) and defects, t = {t:g}")

    def draw_phi(ax, f, t):
        im = plot_phi(ax, f["phi_sum"])
        ax.figure.colorbar(im, ax=ax, shrink=0.8)
        ax.set_title(f"Σφ, t = {t:g}")

    def draw_flow(ax, f, t):
        im = plot_flow(ax, f["vx"], f["vy"], step=arrow)
        ax.figure.colorbar(im, ax=ax, shrink=0.8, label="vorticity")
        ax.set_title(f"velocity over vorticity, t = {t:g}")

    i = int(range(traj.n_frames)[frame])
    f, t = load(i), float(traj.time[i])
    aspect = traj.Ly / traj.Lx
    paths = []
    for name, draw in (("nematic", draw_nematic), ("phi", draw_phi), ("flow", draw_flow)):
        fig = Figure(figsize=(6, 6 * aspect + 0.6), dpi=100)
        FigureCanvasAgg(fig)
        draw(fig.add_subplot(), f, t)
        path = os.path.join(out_dir, f"{name}_{i:06d}.png")
        fig.savefig(path)
        paths.append(path)
    if movie:
        def callback(fig, j):
            fj, tj = load(j), float(traj.time[j])
            for k, draw in enumerate((draw_nematic, draw_phi, draw_flow)):
                draw(fig.add_subplot(1, 3, k + 1), fj, tj)

        paths.append(str(write_movie(callback, traj.n_frames, os.path.join(out_dir, "movie.mp4"),
                                     figsize=(18, 6 * aspect + 0.6), dpi=60)))
    return paths
