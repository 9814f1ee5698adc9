"""The device's defect finder against the host's ``topology.defects``: the same defects, in the same order."""

import numpy as np
import pytest

from warpcell.analysis import defects
from warpcell.analysis.defect_finder import DefectFinder

from _planted import angle_diff, planted_director, q_of


def same_defects(got, ref):
    """Positions and charges exactly; orientations to rounding, modulo the symmetry of each charge."""
    assert len(got) == len(ref)
    assert np.array_equal(got.x, ref.x) and np.array_equal(got.y, ref.y)
    assert np.array_equal(got.charge, ref.charge)
    period = np.where(ref.charge > 0, 2 * np.pi, 2 * np.pi / 3)
    assert np.all(np.abs(angle_diff(got.psi, ref.psi, period)) < 1e-9)


@pytest.mark.parametrize("shape,width", [((48, 56), 1), ((48, 56), 5), ((48, 56), 8), ((40, 40), 39), ((40, 40), 40)])
def test_noisy_fields_give_the_host_s_defects(device, shape, width):
    """Noise makes hundreds of defects at width 1 (more than the finder's first list holds) and few when averaged;
    even widths take the half-weight ends; a width of the whole box wraps offsets onto the same nodes."""
    rng = np.random.default_rng(width)
    qxx, qxy = rng.normal(size=(2, *shape))
    ref = defects(qxx, qxy, width)
    if width == 1:
        assert len(ref) > 64  # the finder's first list: it must grow
    same_defects(DefectFinder(shape, width, device)(qxx, qxy), ref)


def test_planted_defects_are_found_where_they_were_planted(device):
    shape, planted = (64, 80), [(20.5, 30.5, 0.5), (60.5, 34.5, -0.5), (40.5, 10.5, 0.5), (8.5, 50.5, -0.5)]
    theta, psi = planted_director(shape, planted, 0.4)
    qxx, qxy = q_of(theta)
    found = DefectFinder(shape, 3, device)(qxx, qxy)
    same_defects(found, defects(qxx, qxy, 3))
    assert sorted(zip(found.x, found.y, found.charge)) == sorted(planted)
    for x0, y0, k in planted:
        j = np.flatnonzero((found.x == x0) & (found.y == y0))[0]
        expect = psi[planted.index((x0, y0, k))]
        assert abs(angle_diff(found.psi[j], expect, 2 * np.pi if k > 0 else 2 * np.pi / 3)) < 0.05


def test_one_finder_serves_frame_after_frame(device):
    """The list and the counter are reused: a frame with no defects after one with many finds none."""
    rng = np.random.default_rng(1)
    finder = DefectFinder((32, 36), 1, device)
    qxx, qxy = rng.normal(size=(2, 32, 36))
    same_defects(finder(qxx, qxy), defects(qxx, qxy))
    assert len(finder(np.ones((32, 36)), np.zeros((32, 36)))) == 0
    same_defects(finder(qxy, qxx), defects(qxy, qxx))


def test_a_wrong_shape_or_width_is_refused(device):
    with pytest.raises(ValueError, match="width must be in 1..32"):
        DefectFinder((32, 36), 33, device)
    with pytest.raises(ValueError, match=r"this finder is for \(32, 36\)"):
        DefectFinder((32, 36), 3, device)(np.zeros((36, 32)), np.zeros((36, 32)))
