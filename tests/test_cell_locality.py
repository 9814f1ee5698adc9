"""scripts/cell_locality.py's model of option (d), several cells per block: the sites under a group's patches and
its bounding box on the periodic lattice."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import cell_locality  # noqa: E402


def footprint(origins, L, P):
    origin = np.array([[x, y, 0] for x, y in origins])
    union, box = cell_locality.group_footprints(origin, np.arange(len(origin)), L, P, len(origin))
    return int(union[0]), int(box[0])


def test_two_overlapping_patches_share_their_overlap():
    P = 9
    assert footprint([(10, 20), (13, 22)], 64, P) == (2 * P * P - (P - 3) * (P - 2), (P + 3) * (P + 2))


def test_a_group_across_the_periodic_edge_takes_the_nearest_image():
    P = 9
    assert footprint([(2, 30), (60, 30)], 64, P) == (P * P + 6 * P, (P + 6) * P)  # 60 is 6 to the left of 2 on 64


def test_disjoint_patches_save_nothing():
    P = 7
    union, _ = footprint([(0, 0), (20, 0), (0, 20), (20, 20)], 64, P)
    assert union == 4 * P * P
