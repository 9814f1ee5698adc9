"""Director, bend and splay on fields with analytic answers; coarse-graining conventions."""

import numpy as np
import pytest

from warpcell.analysis import bend_splay, bend_splay_density, coarse_grain, director

from _planted import q_of

L = 64


def grid(shape=(L, L)):
    y, x = np.mgrid[0:shape[0], 0:shape[1]].astype(float)
    return x, y


def test_director_recovers_angle_in_half_open_range():
    theta = np.linspace(-np.pi / 2 + 1e-9, np.pi / 2, 101)
    assert np.allclose(director(*q_of(theta, magnitude=0.7)), theta)


def test_uniform_director_has_no_bend_or_splay():
    theta = np.full((L, L), 0.37)
    assert bend_splay(*q_of(theta)) == (0.0, 0.0)


@pytest.mark.parametrize("m", [1, 3])
def test_director_rotating_along_y_matches_discrete_and_continuum_sums(m):
    # θ = a y with a L = mπ is periodic for a nematic. n = (cos ay, sin ay): curl n = a sin ay,
    # div n = a cos ay; central differences give the same with a -> sin a exactly.
    a = m * np.pi / L
    x, y = grid()
    b, s = bend_splay(*q_of(a * y))
    assert b == pytest.approx(0.5 * np.sum((np.sin(a) * np.sin(a * y)) ** 2), rel=1e-12)
    assert s == pytest.approx(0.5 * np.sum((np.sin(a) * np.cos(a * y)) ** 2), rel=1e-12)
    continuum = 0.5 * a**2 * np.sum(np.sin(a * y) ** 2)
    assert b == pytest.approx(continuum, rel=a**2 / 3 + 1e-12)  # (sin a / a)^2 >= 1 - a^2/3


def test_pure_splay_small_angles():
    # θ = ε sin ky: splay (cos θ θ')²/2 to O(ε²); bend (sin θ θ')²/2 is smaller by ε².
    eps, k = 0.05, 2 * np.pi / L
    x, y = grid()
    theta = eps * np.sin(k * y)
    b, s = bend_splay(*q_of(theta))
    dtheta = eps * k * np.cos(k * y)
    s_exact = 0.5 * np.sum((np.cos(theta) * dtheta) ** 2)
    assert s == pytest.approx(s_exact, rel=k**2 / 3)  # central-difference error, O(k²)
    assert b < eps**2 * s


def test_pure_bend_across_the_sign_jump_of_theta():
    # θ = π/2 + ε sin ky: ½atan2 returns θ jumping between +π/2 and -π/2 along every row
    # where sin ky changes sign; only sign-aligned differences see a smooth bend field.
    eps, k = 0.05, 2 * np.pi / L
    x, y = grid()
    theta = np.pi / 2 + eps * np.sin(k * y)
    qxx, qxy = q_of(theta)
    assert np.ptp(director(qxx, qxy)) > 3  # the jump is really there
    b, s = bend_splay(qxx, qxy)
    dtheta = eps * k * np.cos(k * y)
    b_exact = 0.5 * np.sum((np.cos(eps * np.sin(k * y)) * dtheta) ** 2)
    assert b == pytest.approx(b_exact, rel=k**2 / 3)
    assert s < eps**2 * b


def test_bend_splay_density_sums_to_totals_and_is_periodic():
    rng = np.random.default_rng(1)
    theta = coarse_grain(rng.normal(size=(L, L)), 9) * 20
    bend, splay = bend_splay_density(*q_of(theta))
    assert bend.shape == splay.shape == (L, L)
    assert np.sum(bend) == pytest.approx(bend_splay(*q_of(theta))[0])
    rolled = bend_splay(*q_of(np.roll(theta, (5, -7), axis=(0, 1))))
    assert rolled == pytest.approx((bend.sum(), splay.sum()))


def test_coarse_grain_matches_direct_box_sum_for_odd_and_even_widths():
    rng = np.random.default_rng(2)
    f = rng.normal(size=(20, 30))
    for width in (1, 3, 4, 24 - 4):
        h = width // 2
        w = np.ones(2 * h + 1)
        if width % 2 == 0:
            w[0] = w[-1] = 0.5
        direct = np.zeros_like(f)
        for i, wy in enumerate(w):
            for j, wx in enumerate(w):
                direct += wy * wx * np.roll(f, (h - i, h - j), axis=(0, 1))
        assert np.allclose(coarse_grain(f, width), direct / width**2)


def test_coarse_grain_keeps_a_centred_bump_centred():
    f = np.zeros((48, 48))
    f[20, 31] = 1.0
    g = coarse_grain(f, 24)
    x, y = grid(f.shape)
    assert np.sum(g * x) / np.sum(g) == pytest.approx(31.0)
    assert np.sum(g * y) / np.sum(g) == pytest.approx(20.0)
    assert g.sum() == pytest.approx(1.0)


def test_coarse_grain_rejects_widths_beyond_the_box():
    with pytest.raises(ValueError):
        coarse_grain(np.zeros((10, 12)), 11)
