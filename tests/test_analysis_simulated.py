"""The analysis of a short simulated run is consistent with the engine's own per-cell numbers."""

import numpy as np
import pytest

import warpcell
from conftest import ACTIVE
from warpcell import analysis


@pytest.fixture(scope="module")
def run():
    sim = warpcell.Simulation.seeded(36, 48, 48, {**ACTIVE, "R": 5.0, "zeta": 0.03}, seed=4, random_angles=True,
                                     device="cpu")
    sim.relax(10.0)
    sim.step(100)
    return sim.tissue_fields(), sim.cell_series(), sim.cell_fields()


@pytest.mark.parametrize("width", [1, 4, 8])
def test_defect_charges_sum_to_zero_on_the_periodic_box(run, width):
    fields, _, _ = run
    found = analysis.defects(fields["Qxx"], fields["Qxy"], width=width)
    assert len(found.charge) > 0  # random directors: there are defects to count
    assert found.charge.sum() == 0


def test_v_rms_matches_the_per_cell_velocities(run):
    fields, cells, phi = run
    # the tissue velocity is sum_i phi_i v_i of the cells' own velocities ...
    np.testing.assert_allclose(np.einsum("i,iyx->yx", cells["vx"], phi), fields["vx"], atol=1e-6)
    np.testing.assert_allclose(np.einsum("i,iyx->yx", cells["vy"], phi), fields["vy"], atol=1e-6)
    # ... so in a confluent tissue its rms is the area-weighted rms of the cell speeds (within 10 %)
    weights = cells["area"]
    cell_rms = np.sqrt(np.sum(weights * (cells["vx"] ** 2 + cells["vy"] ** 2)) / fields["vx"].size)
    assert abs(analysis.v_rms(fields["vx"], fields["vy"]) / cell_rms - 1) < 0.1
