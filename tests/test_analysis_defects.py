"""Defect charges, positions and orientations on planted, exactly periodic director fields."""

import numpy as np
import pytest

from warpcell.analysis import coarse_grain, defects, winding, director

from _planted import angle_diff, planted_director, q_of

SHAPE = (64, 80)  # (Ly, Lx): unequal sides catch swapped axes


def match(found, planted):
    """For each planted (x, y, k): index of the nearest found defect (periodic distance)."""
    ly, lx = SHAPE
    out = []
    for x0, y0, k in planted:
        dx = (found.x - x0 + lx / 2) % lx - lx / 2
        dy = (found.y - y0 + ly / 2) % ly - ly / 2
        out.append(int(np.argmin(dx**2 + dy**2)))
    return np.array(out)


@pytest.mark.parametrize("psi0", [0.0, 0.4, 2.0])
def test_lone_defects_at_plaquette_centres_exact_position_and_orientation(psi0):
    planted = [(20.5, 30.5, 0.5), (60.5, 34.5, -0.5)]
    theta, psi = planted_director(SHAPE, planted, psi0)
    found = defects(*q_of(theta))
    assert len(found) == 2
    idx = match(found, planted)
    assert np.array_equal(found.x[idx], [20.5, 60.5])
    assert np.array_equal(found.y[idx], [30.5, 34.5])
    assert np.array_equal(found.charge[idx], [0.5, -0.5])
    # 40 nodes apart, the other defect bends the field over the 4x4 box by ~(2/40)² rad.
    assert abs(angle_diff(found.psi[idx[0]], psi[0])) < 0.01
    assert abs(angle_diff(found.psi[idx[1]], psi[1], 2 * np.pi / 3)) < 0.01


def test_plus_half_orientation_follows_a_rotation_of_the_whole_field():
    planted = [(20.5, 30.5, 0.5), (60.5, 34.5, -0.5)]
    a = defects(*q_of(planted_director(SHAPE, planted, 0.0)[0])).of_charge(0.5)
    b = defects(*q_of(planted_director(SHAPE, planted, 0.6)[0])).of_charge(0.5)
    # A global rotation of the director by ψ0 turns e^{2iθ} by 2ψ0: the comet axis by 2ψ0.
    # MODEL.md's k-weighted formula is covariant only for the local form of the field; the
    # partner 40 nodes away distorts the 4x4 box by ~(2/40)² rad.
    assert angle_diff(b.psi[0] - a.psi[0], 1.2) == pytest.approx(0.0, abs=(2 / 40) ** 2)


def test_off_centre_defects_land_in_their_plaquette():
    planted = [(20.2, 30.9, 0.5), (61.7, 34.1, -0.5), (40.6, 10.4, -0.5), (44.1, 50.8, 0.5)]
    theta, psi = planted_director(SHAPE, planted, 0.3)
    found = defects(*q_of(theta))
    assert len(found) == 4
    idx = match(found, planted)
    for (x0, y0, k), i in zip(planted, idx):
        assert found.x[i] == np.floor(x0) + 0.5 and found.y[i] == np.floor(y0) + 0.5
        assert found.charge[i] == k
    plus = [j for j, p in enumerate(planted) if p[2] > 0]
    # Off-centre by up to half a node in a 4-node box: a few hundredths of a radian.
    assert np.all(np.abs(angle_diff(found.psi[idx[plus]], psi[plus])) < 0.05)


def test_close_pair_and_pair_straddling_the_periodic_edge():
    planted = [(36.5, 20.5, 0.5), (42.5, 20.5, -0.5),   # a close pair, 6 nodes apart
               (1.5, 45.5, 0.5), (77.5, 47.5, -0.5),    # across x = 0 | Lx
               (30.5, 0.5, -0.5), (33.5, 62.5, 0.5)]    # across y = 0 | Ly
    theta, psi = planted_director(SHAPE, planted, 0.8)
    found = defects(*q_of(theta))
    assert len(found) == len(planted)
    idx = match(found, planted)
    assert np.array_equal(found.x[idx], [p[0] for p in planted])
    assert np.array_equal(found.y[idx], [p[1] for p in planted])
    assert np.array_equal(found.charge[idx], [p[2] for p in planted])
    plus = [j for j, p in enumerate(planted) if p[2] > 0]
    # The close pair's partner, 6 nodes away, curves the field in the box by ~(2/6)²/2 rad.
    assert np.all(np.abs(angle_diff(found.psi[idx[plus]], psi[plus])) < 0.06)


def test_noisy_field_needs_and_survives_smoothing():
    planted = [(20.5, 20.5, 0.5), (60.5, 44.5, -0.5)]
    theta, _ = planted_director(SHAPE, planted, 0.5)
    rng = np.random.default_rng(3)
    noisy = theta + rng.normal(scale=0.6, size=theta.shape)
    assert len(defects(*q_of(noisy))) > 10  # raw noise makes many spurious pairs
    found = defects(*q_of(noisy), width=7)
    assert len(found) == 2
    idx = match(found, planted)
    assert np.array_equal(found.charge[idx], [0.5, -0.5])
    # Noise moves the zero of the smoothed field by up to one plaquette (diagonal √2).
    assert np.all(np.hypot(found.x[idx] - [20.5, 60.5], found.y[idx] - [20.5, 44.5]) <= 1.5)


def test_even_width_box_average_does_not_shift_symmetric_defects():
    # A checkerboard of ±½ defects half a box apart is point-symmetric about every defect, so a
    # centred box average keeps each zero in place; a plain 24-node box (centred half a node off)
    # would move them. (An asymmetric neighbourhood does move zeros of the averaged Q: that is
    # what coarse-graining does, not a bias.)
    planted = [(20.5, 16.5, 0.5), (60.5, 16.5, -0.5), (20.5, 48.5, -0.5), (60.5, 48.5, 0.5)]
    theta, _ = planted_director(SHAPE, planted, 0.5)
    found = defects(*q_of(theta), width=24)
    assert len(found) == 4
    idx = match(found, planted)
    assert np.array_equal(found.x[idx], [p[0] for p in planted])
    assert np.array_equal(found.y[idx], [p[1] for p in planted])
    assert np.array_equal(found.charge[idx], [p[2] for p in planted])


def test_uniform_director_has_no_defects():
    assert len(defects(*q_of(np.full(SHAPE, 1.1)))) == 0


@pytest.mark.parametrize("seed", range(4))
def test_charges_sum_to_zero_on_random_smooth_periodic_fields(seed):
    rng = np.random.default_rng(seed)
    qxx = coarse_grain(rng.normal(size=SHAPE), 5)
    qxy = coarse_grain(rng.normal(size=SHAPE), 5)
    found = defects(qxx, qxy)
    assert len(found) >= 10
    assert set(np.unique(found.charge)) <= {-0.5, 0.5}
    assert found.charge.sum() == 0.0



def test_each_edge_counts_once_so_charges_cancel_even_at_exact_quarter_turns():
    # Steps of exactly ±π/2 sit on the wrap's boundary; wrapped once per edge, the two plaquettes
    # either side of it see opposite steps, so this checkerboard has no defects at all (wrapping each
    # loop's four steps separately gave every plaquette +1 here).
    y, x = np.mgrid[0:8, 0:8]
    for theta in ((np.pi / 2) * ((x + y) % 2), (np.pi / 2) * (x % 2)):
        assert not winding(theta).any()

def test_winding_map_sign_convention():
    # θ = +½ atan2(y - y0, x - x0) winds counter-clockwise with x right, y up: charge +½.
    y, x = np.mgrid[0:16, 0:16].astype(float)
    w = winding(0.5 * np.arctan2(y - 7.5, x - 7.5))
    assert w[7, 7] == 0.5
    assert winding(-0.5 * np.arctan2(y - 7.5, x - 7.5))[7, 7] == -0.5
    assert np.count_nonzero(w[2:-2, 2:-2]) == 1
    assert np.allclose(director(*q_of(np.full((4, 4), 0.2))), 0.2)
