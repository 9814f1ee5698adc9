"""Fields averaged in the frame of each defect (paper Fig. 5e) on planted defects and flows."""

import numpy as np

from warpcell.analysis import defect_averaged_fields, defects

from _planted import planted_director, q_of

SHAPE = (96, 128)
PLANTED = [(20.5, 20.5, 0.5), (84.5, 24.5, -0.5), (60.5, 70.5, 0.5), (2.5, 80.5, -0.5),
           (110.5, 50.5, 0.5), (40.5, 94.5, -0.5)]  # some windows wrap around the edges


def field_along_orientations(found, sigma=3.0):
    """v = Σ_j p_j exp(-r_j²/2σ²) with p_j = (cos ψ_j, sin ψ_j): in each defect's frame, (bump, 0)."""
    ly, lx = SHAPE
    y, x = np.mgrid[0:ly, 0:lx].astype(float)
    vx, vy = np.zeros(SHAPE), np.zeros(SHAPE)
    for xj, yj, pj in zip(found.x, found.y, found.psi):
        dx = (x - xj + lx / 2) % lx - lx / 2
        dy = (y - yj + ly / 2) % ly - ly / 2
        bump = np.exp(-(dx**2 + dy**2) / (2 * sigma**2))
        vx += np.cos(pj) * bump
        vy += np.sin(pj) * bump
    return vx, vy


def test_flow_is_rotated_into_each_defects_frame():
    theta, _ = planted_director(SHAPE, PLANTED, 0.7)
    qxx, qxy = q_of(theta)
    found = defects(qxx, qxy)
    assert len(found) == len(PLANTED) and len(set(np.round(found.psi, 1))) == len(PLANTED)
    vx, vy = field_along_orientations(found)
    for charge in (0.5, -0.5):
        avg = defect_averaged_fields(found, vx, vy, qxx, qxy, half_width=6, charge=charge)
        assert avg.count == 3 and avg.vx.shape == (13, 13)
        s = avg.s
        bump = np.exp(-(s[:, None] ** 2 + s[None, :] ** 2) / (2 * 3.0**2))
        # Rotated grid points fall between nodes: bilinear interpolation errs by at most
        # (max|f_xx| + max|f_yy|)/8 = 2/(8σ²) for a unit Gaussian of width σ.
        bound = 2 / (8 * 3.0**2)
        assert np.max(np.abs(avg.vx - bump)) < bound
        assert np.max(np.abs(avg.vy)) < bound


def test_nematic_average_is_the_canonical_defect():
    # In its own frame a +½ defect reads e^{2iθ'} = e^{iφ'}; a -½ defect e^{-iφ'}.
    theta, _ = planted_director(SHAPE, PLANTED, 0.7)
    qxx, qxy = q_of(theta)
    found = defects(qxx, qxy)
    zeros = np.zeros(SHAPE)
    for charge in (0.5, -0.5):
        avg = defect_averaged_fields(found, zeros, zeros, qxx, qxy, half_width=3, charge=charge)
        i0 = 3  # index of offset 0
        sign = 1 if charge > 0 else -1
        # (η, ξ) = (0, ±3) and (±3, 0): φ' = 0, π, ±π/2. Neighbours ≥ 40 nodes away turn the
        # field by < 3·(1/40)·3 rad over the window: cos of that > 0.9.
        assert avg.Qxx[i0, i0 + 3] > 0.9 and avg.Qxx[i0, i0 - 3] < -0.9
        assert sign * avg.Qxy[i0 + 3, i0] > 0.9 and sign * avg.Qxy[i0 - 3, i0] < -0.9


def test_no_defect_of_that_charge_gives_nan_and_zero_count():
    theta = np.full(SHAPE, 0.3)
    qxx, qxy = q_of(theta)
    avg = defect_averaged_fields(defects(qxx, qxy), qxx, qxy, qxx, qxy, half_width=2)
    assert avg.count == 0 and np.all(np.isnan(avg.vx))
