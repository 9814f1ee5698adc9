"""Blow-ups stop with a clear StabilityError; impossible parameters fail before anything runs."""

import numpy as np
import pytest

import warpcell
from warpcell.errors import ParameterError, StabilityError
from test_physics import PASSIVE, disc


@pytest.mark.parametrize("deterministic", [False, True], ids=["default", "deterministic"])
def test_dt_far_too_large_raises_stability_error(device, deterministic):
    """Also with fixed-point lattice sums, where a blown-up phi no longer reaches the sums as inf or NaN."""
    # 1/(8 gamma lambda) = 0.625 here; dt = 5 is 8x that.
    sim = warpcell.Simulation.from_fields(disc(64, (32, 32), 8)[None], [0.0],
                                          {**PASSIVE, "dt": 5.0, "deterministic": deterministic}, device=device)
    with pytest.raises(StabilityError) as err:
        sim.step(200)
    msg = str(err.value)
    assert "cell 0" in msg and "step" in msg and "dt" in msg and "\n" not in msg
    assert err.value.cell == 0 and 0 < err.value.step <= 200
    assert err.value.step % sim.numerics.check_every == 0  # caught within one check interval


def test_health_rows_match_numpy(device):
    """Stepper.health (one block per cell) against NumPy on patches with a NaN, an inf angle and edge values."""
    rng = np.random.default_rng(5)
    sim = warpcell.Simulation.seeded(5, 64, 64, PASSIVE, seed=2, device=device)
    N, P = sim.n_cells, sim.state.patch
    phi = rng.uniform(-0.2, 1.1, (N, P, P)).astype(np.float32)
    phi[1, 3, 4] = np.nan
    phi[2, 0, 7], phi[2, P - 1, P - 1] = -0.9, np.inf
    theta = np.zeros(N, np.float32)
    theta[3] = np.inf
    sim.state.phi.assign(phi)
    sim.state.theta.assign(theta)
    got = sim.stepper.health(sim.state)
    finite = np.where(np.isfinite(phi), phi, np.nan).reshape(N, -1)
    rim = np.ones((P, P), bool)
    rim[1:-1, 1:-1] = False
    edge = np.nanmax(np.abs(np.where(rim, np.where(np.isfinite(phi), phi, 0.0), 0.0)), axis=(1, 2))
    want = np.stack([(~np.isfinite(phi)).sum(axis=(1, 2)) + ~np.isfinite(theta), np.nanmin(finite, axis=1),
                     np.nanmax(finite, axis=1), edge, np.nansum(finite**2, axis=1)], axis=1)
    np.testing.assert_array_equal(got[:, :4], want[:, :4])
    np.testing.assert_allclose(got[:, 4], want[:, 4], rtol=1e-5)


def test_stable_dt_does_not_raise(device):
    sim = warpcell.Simulation.from_fields(disc(64, (32, 32), 8)[None], [0.0], {**PASSIVE, "dt": 0.4}, device=device)
    sim.step(200)
    assert np.all(np.isfinite(sim.cell_fields()))


def test_papers_mu_dissolves_a_cell_and_is_reported(device):
    """MODEL.md §7: with mu = 0.03 a lone passive cell dissolves within 100-200 time units."""
    sim = warpcell.Simulation.from_fields(disc(64, (32, 32), 8)[None], [0.0], {**PASSIVE, "mu": 0.03}, device=device)
    with pytest.raises(StabilityError, match="dissolved.*mu = 0.03"):
        sim.step(1500)
    assert sim.time <= 300


def test_cell_leaving_its_patch_is_reported(device):
    sim = warpcell.Simulation.from_fields(disc(64, (32, 32), 8)[None], [0.0], {**PASSIVE, "patch": 19}, device=device)
    with pytest.raises(StabilityError, match="patch edge"):
        sim.step(50)


@pytest.mark.parametrize(
    "params,match",
    [
        ({"R": -1.0}, "R = -1"),
        ({"lambda": 0.0}, "lambda = 0"),
        ({"dt": 0.0}, "dt = 0"),
        ({"dt": -0.1}, "dt = -0.1"),
        ({"xi": 0.0}, "xi"),
        ({"gamma": float("nan")}, "finite"),
        ({"integrator": "rk4"}, "integrator"),
        ({"patch": 20}, "odd"),
        ({"lamda": 2.0}, "did you mean 'lambda'"),
    ],
)
def test_bad_parameters_fail_before_running(params, match):
    with pytest.raises(ParameterError, match=match):
        warpcell.Simulation.seeded(4, 64, 64, {**PASSIVE, **params}, device="cpu")


def test_lattice_too_small_for_patch():
    with pytest.raises(ParameterError, match="too small"):
        warpcell.Simulation.seeded(1, 32, 32, PASSIVE, device="cpu")  # P = 41 > 32


def test_more_cells_than_fit():
    with pytest.raises(ParameterError, match="do not fit"):
        warpcell.Simulation.seeded(200, 64, 64, PASSIVE, device="cpu")


def test_cell_mask_larger_than_patch_is_rejected():
    phi = disc(100, (50, 50), 30)[None]
    with pytest.raises(ParameterError, match="does not fit in its"):
        warpcell.Simulation.from_fields(phi, [0.0], PASSIVE, device="cpu")


def test_weak_tension_overshoot_names_phi_max_not_dt(device):
    """At the paper's packing and gamma = 0.01 the relaxation lifts phi past 1.5 at any dt (docs/FIGURES.md): the
    message must point at numerics.phi_max, and raising it lets the same relaxation through."""
    params = {"R": 8.0, "lambda": 4.0, "gamma": 0.01, "mu": 10.0, "kappa": 0.2, "dt": 0.2, "patch": 41}
    sim = warpcell.Simulation.seeded(23, 64, 64, params, seed=1, device=device)
    with pytest.raises(StabilityError, match=r"outside \[-0.5, 1.5\].*maybe not dt.*raise numerics.phi_max"):
        sim.relax(20.0)
    warpcell.Simulation.seeded(23, 64, 64, {**params, "phi_max": 2.5}, seed=1, device=device).relax(20.0)


def test_an_active_overshoot_s_hint_warns_that_the_flow_lowers_the_limit():
    """The overshoot hint judges dt against the diffusive limit; with activity at weak tension the flow's limit is
    far below it (docs/ACCURACY.md §1), and the message must say so, for active scenes only."""
    from warpcell.monitor import diagnose_health
    from warpcell.parameters import ModelParameters, Numerics

    health = np.array([[0.0, 0.0, 1.7, 0.0, 200.0]])  # finite, phi above 1.5 only, area in bounds
    numerics = Numerics(dt=0.2)
    for zeta, clause in ((0.08, True), (0.0, False)):
        model = ModelParameters(R=8.0, lambda_=4.0, gamma=0.01, mu=10.0, kappa=0.2, zeta=zeta)
        with pytest.raises(StabilityError, match="maybe not dt") as err:
            diagnose_health(health, [model], [1], numerics, step=5, time=1.0)
        assert ("the flow can set a far lower limit" in str(err.value)) == clause

