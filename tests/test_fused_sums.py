"""The tissue sums of each new state come from the rate kernel that writes it (``warpcell.stepper.Workspace``):
they must equal sums recomputed from the state, and a step must be right wherever they are not ready
(after an output evaluation, a change of state or of stepper)."""

import numpy as np
import pytest
import warp as wp

import warpcell
from conftest import ACTIVE
from warpcell.state import State
from warpcell.stepper import Stepper


class Resumming(Stepper):
    """Every evaluation sums its state with a standalone tissue_sums (over the fused kernel's sums)."""

    def evaluate(self, phi, theta, origin, update, *args, summed=True, **kwargs):
        if kwargs.get("kernels") is None:
            wp.launch(self.diagnostic_kernels.clear_tissue, self.rows * self.Lx, [], self.ws.tissue.arrays(),
                      device=self.device)
            self.launch_tissue_sums(self.kernels, phi, theta, origin)
            summed = True
        super().evaluate(phi, theta, origin, update, *args, summed=summed, **kwargs)


def _sim(phi, theta, device, integrator="heun", **extra):
    return warpcell.Simulation.from_fields(phi, theta, {**ACTIVE, "integrator": integrator, **extra}, device=device,
                                           dtype="float64")


def _copy(sim):
    return {name: a.copy() for name, a in sim.checkpoint_arrays().items()}


def _fresh(sim, arrays):
    """A new Simulation of the same scene from state arrays (as a restart makes one)."""
    return warpcell.Simulation.from_patches(arrays["phi"], arrays["origin"], arrays["theta"], sim.model, sim.numerics,
                                            sim.state.Lx, sim.state.Ly, device=sim.device, step=sim.state.step,
                                            time=sim.state.time)


def _assert_same(a, b, rtol=1e-12):
    for x, y in ((a.cell_fields(), b.cell_fields()), (a.theta, b.theta),
                 (a.state.origin.numpy(), b.state.origin.numpy())):
        np.testing.assert_allclose(x, y, rtol=rtol, atol=rtol * np.max(np.abs(y)))


@pytest.mark.parametrize("integrator", ["heun", "euler", "rkl2"])
def test_fused_sums_equal_standalone_sums(active_start, device, integrator):
    phi, theta = active_start
    fused, resummed = _sim(phi, theta, device, integrator), _sim(phi, theta, device, integrator)
    s = resummed.stepper
    resummed.stepper = Resumming(s.model, s.numerics, s.N, s.P, s.Lx, s.Ly, s.scalar, s.device)
    fused.step(20)
    resummed.step(20)
    _assert_same(fused, resummed)


@pytest.mark.parametrize("integrator", ["heun", "euler", "rkl2"])
def test_invariant_holds_after_steps(active_start, device, integrator):
    """After steps: the current set holds the state's sums (velocity zero), the areas are its A_i, the next
    set is zero; as ``prime`` recomputes them from the state."""
    phi, theta = active_start
    sim = _sim(phi, theta, device, integrator)
    sim.step(7)
    st, ws = sim.stepper, sim.stepper.ws
    assert ws.ready[0] is st and ws.ready[1] is sim.state
    sums, area = ws.tissue.sums.numpy().copy(), ws.area.numpy().copy()
    assert not np.any(ws.tissue.velocity.numpy()) and not np.any(ws.tissue.sum_phi.numpy())
    for name in ("sums", "sum_phi", "velocity"):
        assert not np.any(getattr(ws.following(1), name).numpy()), name
    st.invalidate()
    st.prime(sim.state)
    np.testing.assert_allclose(sums, ws.tissue.sums.numpy(), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(area, ws.area.numpy(), rtol=1e-12)


def test_step_after_output_equals_fresh_run(active_start, device):
    phi, theta = active_start
    sim = _sim(phi, theta, device)
    sim.step(5)
    sim.tissue_fields()  # an output evaluation: its lattice sums replace the step's
    start = _copy(sim)
    sim.step(5)
    fresh = _fresh(sim, start)
    fresh.step(5)
    _assert_same(sim, fresh)


def test_step_after_state_change_equals_fresh_run(active_start, device):
    phi, theta = active_start
    sim = _sim(phi, theta, device)
    sim.step(5)
    # in place, then announced
    changed = _copy(sim)
    changed["theta"] = changed["theta"] + 0.4
    changed["phi"] = np.roll(changed["phi"], 1, axis=2)
    sim.state.theta.assign(changed["theta"])
    sim.state.phi.assign(changed["phi"])
    sim.stepper.invalidate()
    sim.step(5)
    fresh = _fresh(sim, changed)
    fresh.step(5)
    _assert_same(sim, fresh)
    # a new State object is noticed by itself
    changed = _copy(sim)
    changed["origin"] = (changed["origin"] + [3, 2, 0]) % [sim.state.Lx, sim.state.Ly, 1]
    sim.state = State.from_numpy(changed["phi"], changed["theta"], changed["origin"], sim.state.Lx, sim.state.Ly,
                                 scalar=sim.scalar, device=sim.device, step=sim.state.step, time=sim.state.time)
    sim.step(5)
    fresh = _fresh(sim, changed)
    fresh.step(5)
    _assert_same(sim, fresh)


def test_step_after_relax_equals_fresh_run(device):
    """relax steps with a passive stepper on the same workspace; the active one then primes again."""
    sim = warpcell.Simulation.seeded(6, 40, 36, ACTIVE, seed=5, random_angles=True, device=device, dtype="float64")
    sim.step(3)
    sim.relax(1.0)
    start = _copy(sim)
    sim.step(5)
    fresh = _fresh(sim, start)
    fresh.step(5)
    _assert_same(sim, fresh)


def _lattice_sums(sim):
    """(sum phi^2, sum phi^4, Qxx, Qxy) per site from the cells' full-lattice fields: what the kernels scatter."""
    f = sim.cell_fields()
    c2, s2 = (g(2 * sim.theta)[:, None, None] for g in (np.cos, np.sin))
    return np.stack([(f ** 2).sum(0), (f ** 4).sum(0), (f * c2).sum(0), (f * s2).sum(0)], axis=-1)


def test_every_patch_node_reaches_the_lattice(device):
    """Random patches, their corners as large as their centres. In a relaxed tissue the nodes a lane walks last lie
    at a patch's edge, where phi ~ 0, so a walk that skipped them would pass the other tests. Here the tissue sums
    (an output evaluation's, and those the rate kernel scatters for the state a step writes) and the tissue velocity
    sum_i phi_i F_i / xi must equal NumPy's."""
    base = warpcell.Simulation.seeded(5, 40, 36, ACTIVE, seed=3, random_angles=True, device=device, dtype="float64")
    arrays = _copy(base)
    arrays["phi"] = np.random.default_rng(1).random(arrays["phi"].shape)
    sim = _fresh(base, arrays)
    ws = sim.stepper.diagnose(sim.state)
    np.testing.assert_allclose(ws.tissue.sums.numpy(), _lattice_sums(sim), rtol=1e-12, atol=1e-12)
    velocity = np.einsum("iyx,ic->yxc", sim.cell_fields(), ws.force.numpy()) / sim.model.xi
    assert np.abs(velocity).max() > 0
    np.testing.assert_allclose(ws.tissue.velocity.numpy(), velocity, rtol=1e-12, atol=1e-12 * np.abs(velocity).max())
    sim.stepper.step(sim.state)  # the stepper alone: random patches are no cells, and the run's health check says so
    np.testing.assert_allclose(ws.tissue.sums.numpy(), _lattice_sums(sim), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ws.area.numpy(), (sim.cell_fields() ** 2).sum(axis=(1, 2)), rtol=1e-12)
