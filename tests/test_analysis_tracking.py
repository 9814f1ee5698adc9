"""Defect tracking on synthetic trajectories with known paths, lifetimes and MSD exponents."""

import numpy as np
import pytest

from warpcell.analysis import (Defects, defect_density, defect_speeds, diffusion_exponent,
                               msd_from_creation, pair_creation_rate, track_defects)

BOX = (120.0, 90.0)  # (Lx, Ly)


def frames_from(paths, charges, rng=None):
    """Defects per frame from true unwrapped paths (n_defects, n_frames, 2), wrapped into the box
    and listed in a shuffled order, so linking cannot lean on the order."""
    out = []
    for f in range(paths.shape[1]):
        order = np.arange(paths.shape[0]) if rng is None else rng.permutation(paths.shape[0])
        p = np.mod(paths[order, f], BOX)
        out.append(Defects(p[:, 0], p[:, 1], np.asarray(charges, float)[order],
                           np.zeros(len(order))))
    return out


def grid_starts(n_side):
    gx, gy = np.meshgrid((np.arange(n_side) + 0.5) * BOX[0] / n_side,
                         (np.arange(n_side) + 0.5) * BOX[1] / n_side)
    return np.column_stack([gx.ravel(), gy.ravel()])


def test_random_walks_are_linked_exactly_and_diffuse():
    rng = np.random.default_rng(0)
    starts = grid_starts(6)  # 36 walkers, >= 15 nodes apart
    n, steps = len(starts), 400
    paths = starts[:, None, :] + np.cumsum(
        np.concatenate([np.zeros((n, 1, 2)), rng.normal(scale=0.15, size=(n, steps - 1, 2))],
                       axis=1), axis=1)
    charges = np.where(np.arange(n) % 2 == 0, 0.5, -0.5)
    tracks = track_defects(frames_from(paths, charges, rng), BOX, max_step=1.5)
    assert len(tracks) == n
    for t in tracks:
        assert t.frames.size == steps and not t.created and not t.annihilated
        i = np.argmin(np.sum((paths[:, 0] - t.xy[0]) ** 2, axis=1))
        assert t.charge == charges[i]
        assert np.allclose(t.xy, paths[i])  # unwrapped = the true path
    lag, msd, count = msd_from_creation(tracks)
    true = np.mean(np.sum((paths - paths[:, :1]) ** 2, axis=2), axis=0)
    assert np.allclose(msd, true) and np.all(count == n) and np.array_equal(lag, np.arange(steps))
    # 36 walkers give MSD to ~ ±1/√36 at the longest lags: the slope to within ~0.1.
    assert diffusion_exponent(lag, msd, (1, 100)) == pytest.approx(1.0, abs=0.1)


def test_ballistic_defects_have_exponent_two_and_known_speed():
    rng = np.random.default_rng(1)
    starts = grid_starts(4)
    angle = rng.uniform(0, 2 * np.pi, len(starts))
    v = 0.4 * np.column_stack([np.cos(angle), np.sin(angle)])
    t = np.arange(200) * 0.5
    paths = starts[:, None, :] + v[:, None, :] * t[None, :, None]  # crosses the box edges
    tracks = track_defects(frames_from(paths, [0.5] * len(starts), rng), BOX, max_step=1.0,
                           times=t)
    assert len(tracks) == len(starts)
    lag, msd, _ = msd_from_creation(tracks)
    assert np.allclose(lag, t)
    assert diffusion_exponent(lag, msd) == pytest.approx(2.0, abs=1e-9)
    assert np.allclose(defect_speeds(tracks), 0.4)
    assert np.allclose(defect_speeds(tracks, lag=2.0), 0.4)


def test_a_lagged_speed_does_not_grow_with_the_sampling_where_the_path_length_does():
    """Positions rounded to plaquette centres, as the finder reports them: the path length's speed grows as the
    sampling goes from every 2 to every 0.25, and the speed over a lag of 4 stays within the rounding's 0.5/4."""
    v, lag = 0.8, 4.0
    path, lagged = {}, {}
    for every in (2.0, 0.25):
        t = np.arange(0.0, 200.0, every)
        exact = np.column_stack([10.3 + v * t, 40.6 + 3.0 * np.sin(t / 7)])
        tracks = track_defects(frames_from((np.floor(exact) + 0.5)[None], [0.5]), BOX, max_step=3.0, times=t)
        assert len(tracks) == 1
        k = round(lag / every)
        true = np.mean(np.hypot(*(exact[k:] - exact[:-k]).T)) / lag
        path[every], lagged[every] = defect_speeds(tracks)[0], defect_speeds(tracks, lag=lag)[0]
        assert abs(lagged[every] - true) < 0.5 / lag
    assert path[0.25] > 1.15 * path[2.0]  # the rounding's steps add path (1.19 here)
    with pytest.raises(ValueError, match="not a whole number"):
        defect_speeds(tracks, lag=0.3)
    assert np.isnan(defect_speeds(tracks, lag=1000.0)[0])  # longer than the track
    t = np.append(np.arange(0.0, 20.0, 0.5), 19.7)  # a run cut short: its last interval is 0.2
    track = track_defects(frames_from((np.column_stack([v * t, 0 * t]) + 5.0)[None], [0.5]), BOX, 3.0, times=t)
    assert defect_speeds(track, lag=2.0)[0] == pytest.approx(v)


def test_tracking_across_both_periodic_edges():
    v = np.array([0.7, -0.45])
    paths = (np.array([100.0, 5.0]) + v * np.arange(400)[:, None])[None]
    (track,) = track_defects(frames_from(paths, [-0.5]), BOX, max_step=1.0)
    assert track.charge == -0.5
    assert np.allclose(track.xy - track.xy[0], v * np.arange(400)[:, None])
    wraps = np.floor(paths[0, -1] / BOX) - np.floor(paths[0, 0] / BOX)
    assert wraps[0] >= 2 and wraps[1] <= -1  # really went around the box


def test_pair_creation_annihilation_and_charge_separation():
    # A long-lived pair throughout; a second pair exists in frames 3..6; at frame 8 a +½
    # vanishes where a -½ appears: same place, other charge, so two tracks.
    frames = []
    for f in range(10):
        x, y, q = [10.0, 30.0], [10.0, 10.0], [0.5, -0.5]
        if 3 <= f <= 6:
            x += [20.0 + 0.2 * f, 24.0 - 0.2 * f]
            y += [30.0, 30.0]
            q += [0.5, -0.5]
        x.append(60.0)
        y.append(60.0)
        q.append(0.5 if f < 8 else -0.5)
        frames.append(Defects(np.array(x), np.array(y), np.array(q), np.zeros(len(q))))
    times = 0.5 * np.arange(10)
    tracks = track_defects(frames, BOX, max_step=2.0, times=times)
    assert len(tracks) == 6
    born = [t for t in tracks if t.created]
    died = [t for t in tracks if t.annihilated]
    assert sorted((t.t[0], t.t[-1], t.charge) for t in born) == [
        (1.5, 3.0, -0.5), (1.5, 3.0, 0.5), (4.0, 4.5, -0.5)]
    assert sorted((t.t[-1], t.charge) for t in died) == [(3.0, -0.5), (3.0, 0.5), (3.5, 0.5)]
    area = BOX[0] * BOX[1]
    assert pair_creation_rate(tracks, duration=4.5, area=area) == pytest.approx(1.5 / (4.5 * area))
    assert np.array_equal(defect_density(frames, area) * area,
                          [3, 3, 3, 5, 5, 5, 5, 3, 3, 3])
    lag, msd, count = msd_from_creation(tracks, created_only=True)
    # The moving pair (0.2 per frame, lags 0..3) and the resting -½ born at frame 8 (lags 0, 1).
    assert np.array_equal(count, [3, 3, 2, 2])
    assert np.allclose(msd, [0.0, 2 * 0.04 / 3, 0.16, 0.36])


def test_diffusion_exponent_needs_two_lags():
    with pytest.raises(ValueError):
        diffusion_exponent([0.0, 1.0], [0.0, 1.0])
