"""scripts/bench.py's byte counts: the data flow's passes over the patch buffers follow the updates the stepper
really launches (``warpcell.stepper.step_updates``, which also picks the kernels it builds), and never fall below
the floor's."""

import sys
from pathlib import Path

import pytest

import warpcell
from warpcell.stepper import Stepper, step_updates

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import bench  # noqa: E402


@pytest.mark.parametrize("integrator, stages", [("heun", 5), ("euler", 5), ("rkl2", 3), ("rkl2", 5)])
def test_step_updates_are_the_steppers(integrator, stages, monkeypatch):
    sim = warpcell.Simulation.seeded(4, 48, 48, {**bench.PAPER, "patch": 25, "R": 6.0, "integrator": integrator,
                                                 "stages": stages}, seed=1, device="cpu")
    launched = []
    monkeypatch.setattr(Stepper, "evaluate", lambda self, *args, **kw: launched.append(args[3]))
    sim.stepper._launch_step(sim.state)
    assert launched == step_updates(integrator, stages)


def test_heun_passes_the_patches_seven_times():
    """Predictor: forces and rate read phi, the rate writes y*; corrector: forces and rate read y*, the rate reads
    y0 and writes the new phi (docs/BENCHMARKS.md: 1.06 GB a step at 14 336 cells)."""
    assert sum(bench.patch_passes(u) for u in step_updates("heun", 5)) == 7
    assert bench.dataflow_bytes_per_step(14336, 45, 1600, 4, "heun", 5) == pytest.approx(1.06e9, rel=0.01)
    assert sum(bench.patch_passes(u) for u in step_updates("rkl2", 5)) == 4 + 4 * 6


@pytest.mark.parametrize("integrator, stages, evals", [("heun", 5, 2), ("euler", 5, 1), ("rkl2", 5, 5), ("rkl2", 2, 2)])
def test_dataflow_bytes_are_at_least_the_floor(integrator, stages, evals):
    for N, P, L in [(896, 45, 400), (14336, 45, 1600), (56, 41, 100)]:
        assert bench.dataflow_bytes_per_step(N, P, L, 4, integrator, stages) > bench.min_bytes_per_step(N, P, L, 4, evals)
