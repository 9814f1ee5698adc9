"""Defect trajectories across frames and the statistics the paper draws from them (Fig. 5a-d).

Defects are linked frame to frame by the periodic minimum image, same charge only; a defect
that appears after the first frame was created, one that vanishes before the last annihilated.
Positions along a track are unwrapped, so displacements count the crossings of the box.
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .lattice import minimum_image


@dataclass(frozen=True)
class Track:
    """One defect's life: frame indices, times, unwrapped (x, y) and whether it was born/died."""

    charge: float
    frames: np.ndarray
    t: np.ndarray
    xy: np.ndarray
    created: bool
    annihilated: bool


def _link(prev, new, box, max_step):
    """Greedy closest-first one-to-one matching of prev to new positions within max_step."""
    if len(prev) == 0 or len(new) == 0:
        return []
    a = cKDTree(np.mod(prev, box), boxsize=box)
    b = cKDTree(np.mod(new, box), boxsize=box)
    pairs = a.sparse_distance_matrix(b, max_step, output_type="ndarray")
    pairs = pairs[np.argsort(pairs["v"], kind="stable")]
    used_a, used_b, out = set(), set(), []
    for i, j in zip(pairs["i"].tolist(), pairs["j"].tolist()):  # Python ints: the loop's sets hash them fast
        if i not in used_a and j not in used_b:
            used_a.add(i)
            used_b.add(j)
            out.append((i, j))
    return out


def track_defects(frames, box, max_step, times=None):
    """Link the defects of successive frames into a list of :class:`Track`.

    ``frames`` is a sequence of :class:`~warpcell.analysis.Defects` (anything with ``x``, ``y``,
    ``charge``); ``box`` is (Lx, Ly); a defect moves at most ``max_step`` nodes between frames.
    """
    box = np.asarray(box, dtype=float)
    n_frames = len(frames)
    times = np.arange(n_frames, dtype=float) if times is None else np.asarray(times, float)
    open_tracks, done = [], []  # each: dict(charge, frames, xy, last)

    for f, frame in enumerate(frames):
        xy = np.column_stack([np.asarray(frame.x, float), np.asarray(frame.y, float)])
        charge = np.asarray(frame.charge, float)
        still_open = []
        for q in np.unique(np.concatenate([charge, [t["charge"] for t in open_tracks]])):
            mine = [t for t in open_tracks if t["charge"] == q]
            idx = np.flatnonzero(charge == q)
            last = np.array([t["last"] for t in mine]).reshape(-1, 2)
            links = dict(_link(last, xy[idx], box, max_step))
            taken = set(links.values())
            linked = sorted(links)
            new_xy = xy[idx[[links[i] for i in linked]]].reshape(-1, 2)
            steps = minimum_image(new_xy - last[linked], box)  # one call for the frame's links
            for i, p, d in zip(linked, new_xy, steps):
                t = mine[i]
                t["xy"].append(t["xy"][-1] + d)
                t["frames"].append(f)
                t["last"] = p
                still_open.append(t)
            done.extend(t for i, t in enumerate(mine) if i not in links)
            for j in range(idx.size):
                if j not in taken:
                    p = xy[idx[j]]
                    still_open.append(dict(charge=q, frames=[f], xy=[p], last=p))
        open_tracks = still_open
    done.extend(open_tracks)

    tracks = []
    for t in sorted(done, key=lambda t: (t["frames"][0], t["xy"][0][1], t["xy"][0][0])):
        fr = np.array(t["frames"])
        tracks.append(Track(charge=float(t["charge"]), frames=fr, t=times[fr],
                            xy=np.array(t["xy"]), created=bool(fr[0] > 0),
                            annihilated=bool(fr[-1] < n_frames - 1)))
    return tracks


def pair_creation_rate(tracks, duration, area):
    """Defect pairs created per unit time and unit area (created tracks / 2)."""
    created = sum(t.created for t in tracks)
    return created / 2.0 / (duration * area)


def defect_density(frames, area):
    """Number of defects per unit area in each frame."""
    return np.array([len(frame.x) for frame in frames], dtype=float) / area


def defect_speeds(tracks, lag=None):
    """Mean speed of each track; NaN where the track is too short to have one.

    Without ``lag``: the path length of the unwrapped positions over the lifetime (NaN for one frame). Positions
    sit on plaquette centres, so their jitter adds path at every frame and this speed grows as the sampling gets
    finer. With ``lag`` (a whole number of the tracks' frame intervals): the mean of |x(t + lag) - x(t)| / lag along
    the track, which does not grow with the sampling (NaN for a track shorter than ``lag``).
    """
    out = np.full(len(tracks), np.nan)
    for i, t in enumerate(tracks):
        if t.frames.size < 2:
            continue
        if lag is None:
            out[i] = np.sum(np.hypot(*np.diff(t.xy, axis=0).T)) / (t.t[-1] - t.t[0])
            continue
        interval = float(np.median(np.diff(t.t)))  # a run's last interval may be shorter
        k = round(lag / interval)
        if k < 1 or abs(k * interval - lag) > 1e-6 * lag:
            raise ValueError(f"speed lag {lag:g} is not a whole number of the frame interval {interval:g}")
        if t.frames.size > k:
            out[i] = float(np.mean(np.hypot(*(t.xy[k:] - t.xy[:-k]).T) / (t.t[k:] - t.t[:-k])))
    return out


def msd_from_creation(tracks, created_only=False):
    """Mean squared displacement from each track's first position, against time since it.

    Returns (lag, msd, count): lag is the time since the first frame of the track (grouped by
    frame count, so frames must be evenly spaced), count the number of tracks at each lag.
    ``created_only`` keeps the tracks born during the run (the paper's "from its creation").
    """
    use = [t for t in tracks if t.created or not created_only]
    if not use:
        return np.zeros(0), np.zeros(0), np.zeros(0, dtype=int)
    n = np.concatenate([t.frames - t.frames[0] for t in use])
    dt = np.concatenate([t.t - t.t[0] for t in use])
    d2 = np.concatenate([np.sum((t.xy - t.xy[0]) ** 2, axis=1) for t in use])
    count = np.bincount(n)
    seen = count > 0
    lag = np.bincount(n, weights=dt)[seen] / count[seen]
    msd = np.bincount(n, weights=d2)[seen] / count[seen]
    return lag, msd, count[seen]


def diffusion_exponent(lag, msd, lag_range=None):
    """Slope α of log MSD against log lag (MSD ∝ lag^α): 1 diffusive, 2 ballistic.

    ``lag_range`` = (lo, hi) restricts the fit (the paper fits the long-time part); lag 0 is
    always left out.
    """
    lag, msd = np.asarray(lag, float), np.asarray(msd, float)
    keep = (lag > 0) & (msd > 0)
    if lag_range is not None:
        keep &= (lag >= lag_range[0]) & (lag <= lag_range[1])
    if np.count_nonzero(keep) < 2:
        raise ValueError("need at least two positive lags to fit a diffusion exponent")
    return float(np.polyfit(np.log(lag[keep]), np.log(msd[keep]), 1)[0])
