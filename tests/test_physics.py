"""Physics the discrete model must show (MODEL.md §2 sign checks, symmetries, equilibria, convergence)."""

import numpy as np
import pytest
from scipy.optimize import curve_fit

import warpcell
from warpcell.kernels.rates import Update
from conftest import ACTIVE

PASSIVE = {"R": 8.0, "lambda": 4.0, "gamma": 0.05, "mu": 3.0, "kappa": 0.2, "xi": 1.0,
           "zeta": 0.0, "K": 0.0, "J": 0.0, "dt": 0.2}


def disc(L, centre, radius, Ly=None):
    Ly = Ly or L
    X, Y = np.meshgrid(np.arange(L), np.arange(Ly))
    dx = (X - centre[0] + L / 2) % L - L / 2
    dy = (Y - centre[1] + Ly / 2) % Ly - Ly / 2
    return (dx * dx + dy * dy <= radius * radius).astype(float)


@pytest.mark.parametrize("lam", [2.0, 4.0])
def test_lone_cell_relaxes_to_round_tanh_profile(device, lam):
    L = 64
    params = {**PASSIVE, "lambda": lam}
    sim = warpcell.Simulation.from_fields(disc(L, (31.3, 32.6), 8)[None], [0.0], params, device=device, dtype="float64")
    sim.step(750)
    a150 = sim.cell_series()["area"][0]
    sim.step(250)
    cells = sim.cell_series()
    a200 = cells["area"][0]
    A0 = sim.model.A0
    assert 0.75 < a200 / A0 < 0.95  # the area constraint holds the cell (MODEL.md §7: ~0.84 A0 for mu = 3)
    assert abs(a200 - a150) < 2e-3 * a200  # and the area is stable
    phi = sim.cell_fields()[0]
    X, Y = np.meshgrid(np.arange(L), np.arange(L))
    dx, dy = X - cells["x"][0], Y - cells["y"][0]
    r = np.hypot(dx, dy)
    (amp, R0, w), _ = curve_fit(lambda r, a, R0, w: 0.5 * a * (1 - np.tanh((r - R0) / w)), r.ravel(), phi.ravel(), p0=[1, 8, lam])
    assert abs(w / lam - 1) < 0.1, f"interface width {w:.3f} vs lambda {lam}"
    assert 0.95 < amp < 1.1
    m = phi / phi.sum()
    xx, yy, xy = (m * dx * dx).sum(), (m * dy * dy).sum(), (m * dx * dy).sum()
    assert abs(xx - yy) / (xx + yy) < 5e-3 and abs(xy) / (xx + yy) < 5e-3  # round


def test_two_overlapping_cells_pushed_apart_symmetrically(device):
    L = 50
    phi = np.stack([disc(L, (20, 25), 7), disc(L, (30, 25), 7)])  # mirror images about x = 25
    sim = warpcell.Simulation.from_fields(phi, [0.0, 0.0], {**PASSIVE, "R": 7.0, "lambda": 2.0}, device=device, dtype="float64")
    v = sim.velocity
    assert v[0, 0] < 0 < v[1, 0]  # repulsion pushes them apart along x
    np.testing.assert_allclose(v[0, 0], -v[1, 0], rtol=1e-12)
    assert np.all(np.abs(v[:, 1]) < 1e-12 * np.abs(v[0, 0]))
    x0 = sim.cell_series()["x"]
    sim.step(100)
    x1 = sim.cell_series()["x"]
    assert x1[1] - x1[0] > x0[1] - x0[0] + 0.5
    np.testing.assert_allclose(x1[0] - 25, 25 - x1[1], atol=1e-9)  # still mirror images


@pytest.fixture(scope="module")
def confluent(device):
    """A relaxed compressed tissue (36 cells of R = 5 on 48 x 48, packing 1.23), float64, with random directors."""
    sim = warpcell.Simulation.seeded(36, 48, 48, {**ACTIVE, "R": 5.0}, seed=5, random_angles=True, device=device, dtype="float64")
    sim.relax(20.0)
    return sim.cell_fields(), sim.theta


@pytest.mark.parametrize("zeta,tol", [(0.0, 0.01), (0.08, 0.05)])
def test_total_force_nearly_vanishes_on_periodic_box(device, confluent, zeta, tol):
    """sum_i F_i = -sum_x (sum phi) div(sigma) is not zero exactly (the model does not conserve momentum), only
    where the tissue is confluent (sum phi ~ 1): a few per cent of sum |F_i| here, less without activity."""
    phi, theta = confluent
    sim = warpcell.Simulation.from_fields(phi, theta, {**ACTIVE, "R": 5.0, "zeta": zeta}, device=device, dtype="float64")
    sim.step(20)
    c = sim.cell_series()
    total = np.hypot(c["Fx"].sum(), c["Fy"].sum())
    scale = np.hypot(c["Fx"], c["Fy"]).sum()
    assert total < tol * scale, (total, scale)


def _advance(phi, theta, params, device, steps):
    sim = warpcell.Simulation.from_fields(phi, theta, params, device=device, dtype="float64")
    sim.step(steps)
    return sim


def test_invariant_under_periodic_shift(device, confluent):
    phi, theta = confluent
    params = {**ACTIVE, "R": 5.0}
    a = _advance(phi, theta, params, device, 20)
    shifted = np.roll(phi, (17, -29), axis=(1, 2))  # moves cells across both edges
    b = _advance(shifted, theta, params, device, 20)
    np.testing.assert_allclose(b.cell_fields(), np.roll(a.cell_fields(), (17, -29), axis=(1, 2)), atol=1e-11)
    np.testing.assert_allclose(b.theta, a.theta, atol=1e-11)
    np.testing.assert_allclose(b.velocity, a.velocity, atol=1e-11)


def test_invariant_under_90_degree_rotation(device, confluent):
    """np.rot90 maps (x, y) -> (y, L-1-x): a -90 degree turn, so theta -> theta - pi/2, (vx, vy) -> (vy, -vx)."""
    phi, theta = confluent
    params = {**ACTIVE, "R": 5.0}
    a = _advance(phi, theta, params, device, 20)
    b = _advance(np.rot90(phi, axes=(1, 2)).copy(), theta - np.pi / 2, params, device, 20)
    np.testing.assert_allclose(b.cell_fields(), np.rot90(a.cell_fields(), axes=(1, 2)), atol=1e-11)
    np.testing.assert_allclose(b.theta, a.theta - np.pi / 2, atol=1e-11)
    va, vb = a.velocity, b.velocity
    np.testing.assert_allclose(vb[:, 0], va[:, 1], atol=1e-11)
    np.testing.assert_allclose(vb[:, 1], -va[:, 0], atol=1e-11)


def test_alignment_torque_aligns_directors(device):
    L = 50
    phi = np.stack([disc(L, (20, 25), 7), disc(L, (30, 25), 7)])
    params = {**PASSIVE, "R": 7.0, "lambda": 2.0, "K": 0.05}
    sim = warpcell.Simulation.from_fields(phi, [0.0, 0.6], params, device=device, dtype="float64")
    tau = sim.cell_series()["tau"]
    assert tau[0] > 0 > tau[1]  # each rotates toward the other
    np.testing.assert_allclose(tau[0], -tau[1], rtol=1e-12)
    gap0 = np.diff(sim.theta)[0]
    sim.step(100)
    gap1 = np.diff(sim.theta)[0]
    assert 0 < gap1 < 0.8 * gap0


def test_vorticity_torque_has_sign_of_vorticity(device):
    """omega_i = sum(v_x d_y phi - v_y d_x phi) = sum phi_i (curl v): for a solid rotation, 2 Omega sum phi_i."""
    L = 40
    sim = warpcell.Simulation.from_fields(disc(L, (20, 20), 6)[None], [0.0], {**PASSIVE, "R": 6.0, "lambda": 2.0},
                                          device=device, dtype="float64")
    st, ws = sim.stepper, sim.stepper.ws
    X, Y = np.meshgrid(np.arange(L), np.arange(L))
    for Omega in (0.01, -0.02):
        # a prescribed flow, read by the last kernel of an evaluation
        ws.tissue.velocity.assign(np.stack([-Omega * (Y - 20.0), Omega * (X - 20.0)], axis=-1))
        st.launch_rate(st.diagnostic_kernels, sim.state.phi, sim.state.theta, sim.state.origin, Update.OMEGA)
        omega = ws.omega.numpy()[0]
        assert np.sign(omega) == np.sign(Omega)
        np.testing.assert_allclose(omega, 2 * Omega * sim.cell_fields()[0].sum(), rtol=1e-10)


def _bend_splay(sim):
    from warpcell.analysis import bend_splay, coarse_grain

    f = sim.tissue_fields()
    return bend_splay(coarse_grain(f["Qxx"], 8), coarse_grain(f["Qxy"], 8))


@pytest.mark.parametrize("zeta", [0.01, -0.01])
def test_activity_grows_bend_if_extensile_splay_if_contractile(device, zeta):
    """Aligned directors (theta = 0): zeta > 0 grows bend first, zeta < 0 splay first (paper Fig. 2)."""
    params = {"R": 5.0, "lambda": 2.0, "gamma": 0.05, "mu": 3.0, "kappa": 0.2, "zeta": zeta, "K": 2e-5, "J": 0.05, "dt": 0.2}
    ratios = []
    for seed in (2, 7):
        sim = warpcell.Simulation.seeded(64, 64, 64, params, seed=seed, device=device)
        sim.relax(50.0)
        sim.step(250)
        b, s = _bend_splay(sim)
        ratios.append(b / s)
    if zeta > 0:
        assert min(ratios) > 2, ratios
    else:
        assert max(ratios) < 0.5, ratios


@pytest.mark.parametrize("integrator,order", [("heun", 2), ("euler", 1), ("rkl2", 2)])
def test_convergence_order_in_dt(device, confluent, integrator, order):
    phi, theta = confluent
    T = 2.0
    params = {**ACTIVE, "R": 5.0, "integrator": "heun", "dt": 0.0125}
    ref = _advance(phi, theta, params, device, round(T / 0.0125)).cell_fields()
    errs = []
    for dt in (0.2, 0.1, 0.05):
        out = _advance(phi, theta, {**params, "integrator": integrator, "dt": dt}, device, round(T / dt)).cell_fields()
        errs.append(np.max(np.abs(out - ref)))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - order) < 0.25), (errs, rates)


def test_results_do_not_depend_on_patch_size(device, confluent):
    """Enlarging the patch from the default (23) to 31 changes phi by < 1e-3 and the cell velocities by < 0.2 %
    of the largest after 5 time units of a strongly active tissue."""
    phi, theta = confluent
    params = {**ACTIVE, "R": 5.0}
    a = _advance(phi, theta, params, device, 50)
    b = _advance(phi, theta, {**params, "patch": 31}, device, 50)
    assert a.state.patch == 23
    assert np.max(np.abs(a.cell_fields() - b.cell_fields())) < 1e-3
    np.testing.assert_allclose(a.velocity, b.velocity, atol=2e-3 * np.abs(b.velocity).max())
