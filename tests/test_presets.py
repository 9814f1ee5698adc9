"""The shipped presets keep cells intact (MODEL.md §7: the paper's listed mu cannot)."""

import numpy as np
import pytest

from warpcell import driver
from warpcell.scene import apply_overrides, load_preset


def _intact(sim):
    cells = sim.cell_series()
    phi_max = sim.state.phi.numpy().reshape(sim.n_cells, -1).max(axis=1)
    return cells["area"] / sim.model.A0, phi_max


@pytest.mark.parametrize("name,overrides,t_run", [
    ("bend", [], 400.0),  # past t = 288, where zeta = 0.02 dissolved a cell
    ("splay", ["run.t_relax=50"], 50.0),
    # The paper scene at its density (896 cells on 400^2 -> 56 on 100^2), shortened.
    ("paper", ["lattice.Lx=100", "lattice.Ly=100", "cells.N=56", "run.t_relax=50"], 50.0),
])
def test_preset_keeps_cells_intact(device, name, overrides, t_run):
    scene = apply_overrides(load_preset(name), overrides + [f"run.device={device}"])
    sim = driver.build_simulation(scene)
    sim.step(round(t_run / scene["numerics"]["dt"]))
    area, phi_max = _intact(sim)
    assert area.min() > 0.3, area.min()  # compressed cells sit at ~0.5-0.66 A0 (MODEL.md §7)
    assert area.max() < 1.2
    assert phi_max.min() > 0.9  # a bulk where phi ~ 1 in every cell: nothing dissolved


@pytest.mark.slow
def test_paper_preset_keeps_every_cell_past_the_mu3_extrusion(device):
    """The full paper scene past t = 632, where mu = 3 squeezed a cell out, t = 820, where mu = 6 let a
    cell reach its patch edge, and t = 1336, where the automatic 41 x 41 patch did (the monitor would
    stop the run; slow: ~40 min on the CPU, seconds on CUDA:
    WARPCELL_TEST_DEVICE=cuda pytest -m slow tests/test_presets.py)."""
    scene = apply_overrides(load_preset("paper"), [f"run.device={device}"])
    sim = driver.build_simulation(scene)
    sim.step(round(1500.0 / scene["numerics"]["dt"]))
    area, phi_max = _intact(sim)
    assert area.min() > 0.3 and phi_max.min() > 0.9, (area.min(), phi_max.min())
