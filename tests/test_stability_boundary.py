"""The stability boundary of the default method (Heun, 5-point stencil) is where the map says it is, and the
blow-up detector fires -- with StabilityError, before garbage is returned -- just above it.

Scene: one passive cell of the paper's parameters (R = 8, lambda = 4, gamma = 0.05, mu = 3, kappa = 0.2, xi = 1)
started as a sharp disc of radius R at the centre of a 64 x 64 periodic lattice, automatic patch (41).
A run lasts max(ceil(100 / dt), 200) steps, as in the map.

Provenance of DT_C: ``python scripts/stability_map.py`` (2026-12-13, warp-lang 1.19.0, 2-core CPU, bisection to
1 %, row sweep=gamma_lambda, scene=lone, heun, 5pt, gamma=0.05, lambda=4) measured the largest stable step
0.6170 in float64 (first unstable step found: 0.6209); the float32 bisection (the engine's default precision)
gave 0.6170 as well (first unstable 0.6209).  MODEL.md §6's estimate 1/(8 gamma lambda) is 0.625; the
linearised limit with the double-well curvature, 1/(8 gamma lambda + 4 gamma / lambda), is 0.606.

A second scene pins the boundary in a confluent tissue: 16 cells of the same parameters seeded at random (seed 1)
on 54 x 54 (packing 1.10), sharp discs of radius 4 (MODEL.md §7); the map's row scene=tissue gave 0.6054 in
float64 and in float32 (first unstable 0.6092).

Tolerance: stable at 0.9 DT_C and unstable at 1.1 DT_C, i.e. the boundary is pinned to +-10 %.
"""

import math

import numpy as np
import pytest

import warpcell
from warpcell.errors import StabilityError

PAPER_PASSIVE = {"R": 8.0, "lambda": 4.0, "gamma": 0.05, "mu": 3.0, "kappa": 0.2, "xi": 1.0,
                 "zeta": 0.0, "K": 0.0, "J": 0.0, "integrator": "heun", "stencil": "5pt"}
DT_C = 0.6170  # measured by scripts/stability_map.py, see the module docstring
DT_C_TISSUE = 0.6054  # likewise, the 16-cell tissue
T_RUN, MIN_STEPS, L = 100.0, 200, 64


def lone_cell(dt, dtype, **numerics):
    X, Y = np.meshgrid(np.arange(L), np.arange(L))
    phi = (((X - L / 2) ** 2 + (Y - L / 2) ** 2) <= PAPER_PASSIVE["R"] ** 2).astype(float)[None]
    return warpcell.Simulation.from_fields(phi, [0.0], {**PAPER_PASSIVE, "dt": dt, **numerics}, device="cpu", dtype=dtype)


def n_steps(dt):
    return max(MIN_STEPS, math.ceil(T_RUN / dt - 1e-9))


def test_pinned_limit_is_near_the_model_estimate():
    """The measured limit sits just below 1/(8 gamma lambda), above the linearised value with the double well."""
    g, lam = PAPER_PASSIVE["gamma"], PAPER_PASSIVE["lambda"]
    assert 1 / (8 * g * lam + 4 * g / lam) < DT_C < 1 / (8 * g * lam)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_stable_below_boundary(dtype):
    dt = 0.9 * DT_C
    sim = lone_cell(dt, dtype)
    sim.step(n_steps(dt))  # raises StabilityError if the detector fires
    phi = sim.cell_fields()
    assert np.all(np.isfinite(phi))
    assert -0.05 < phi.min() and phi.max() < 1.05  # a smooth cell, nowhere near the detector's [-0.5, 1.5]
    area = sim.cell_series()["area"][0] / sim.model.A0
    assert 0.75 < area < 0.95  # the relaxed lone cell of MODEL.md §7 (~0.84 A0)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_blows_up_above_boundary_with_stability_error(dtype):
    dt = 1.1 * DT_C
    sim = lone_cell(dt, dtype)
    steps = n_steps(dt)
    with pytest.raises(StabilityError) as err:
        sim.step(steps)
    e = err.value
    assert e.cell == 0 and 0 < e.step <= steps
    assert e.step % sim.numerics.check_every == 0  # caught at a check, within one check interval
    assert f"dt = {dt:g}" in str(e) and "cell 0" in str(e)


def test_detector_fires_on_a_real_divergence_not_a_false_alarm():
    """With the periodic checks switched off (one check at the very end), the run above the boundary ends in
    garbage -- non-finite or far outside [0, 1] -- while the run below it ends smooth: the detector's verdict
    matches what the fields do."""
    for factor, diverges in ((1.1, True), (0.9, False)):
        dt = factor * DT_C
        sim = lone_cell(dt, "float64", check_every=10**6)
        steps = n_steps(dt)
        if diverges:
            with pytest.raises(StabilityError):
                sim.step(steps)
            phi = sim.cell_fields()
            assert not np.all(np.isfinite(phi)) or np.max(np.abs(phi - 0.5)) > 10, np.nanmax(np.abs(phi))
        else:
            sim.step(steps)
            phi = sim.cell_fields()
            assert np.all(np.isfinite(phi)) and np.max(np.abs(phi - 0.5)) < 0.55


def test_detector_fires_within_one_check_interval():
    """MODEL.md §6: a blow-up is detected within one check interval.  Checking every step gives the first step
    at which the run is unhealthy (s1); with the default interval (10) the error comes at the first check at or
    after s1.  Note: above the boundary the mode grows ~1.25x per step until phi leaves [-0.5, 1.5] and the cubic
    term then runs away to inf/NaN in ~8 steps, so with check_every = 10 the fields may already be non-finite when
    the error is raised (the error says so)."""
    dt = 1.1 * DT_C
    every_step = lone_cell(dt, "float64", check_every=1)
    with pytest.raises(StabilityError) as first:
        every_step.step(n_steps(dt))
    s1 = first.value.step
    default = lone_cell(dt, "float64")
    every = default.numerics.check_every
    assert every == 10
    with pytest.raises(StabilityError) as err:
        default.step(n_steps(dt))
    assert s1 <= err.value.step < s1 + every
    assert err.value.step == every * math.ceil(s1 / every)
    assert ("non-finite" in str(err.value)) or ("outside [-0.5, 1.5]" in str(err.value)) or ("patch edge" in str(err.value))


def tissue(dt, dtype, **changes):
    """The 16-cell tissue of the map (seed 1, 54 x 54) at the paper's passive parameters but ``changes``."""
    return warpcell.Simulation.seeded(16, 54, 54, {**PAPER_PASSIVE, "dt": dt, **changes}, seed=1, device="cpu",
                                      dtype=dtype)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_tissue_boundary(dtype):
    dt = 0.9 * DT_C_TISSUE
    sim = tissue(dt, dtype)
    sim.step(n_steps(dt))
    phi = sim.cell_fields()
    # compressed cells have phi up to ~1.11 (physical: the same at dt = 0.1, see test_tissue_near_boundary_is_accurate)
    assert np.all(np.isfinite(phi)) and -0.05 < phi.min() and phi.max() < 1.2
    dt = 1.1 * DT_C_TISSUE
    sim = tissue(dt, dtype)
    with pytest.raises(StabilityError) as err:
        sim.step(n_steps(dt))
    assert 0 < err.value.step <= n_steps(dt) and err.value.step % sim.numerics.check_every == 0


def test_tissue_near_boundary_is_accurate():
    """Stable is not enough: at 0.9 DT_C the tissue's fields stay close to a run at dt = 0.1 over the same time."""
    dt = 0.9 * DT_C_TISSUE
    steps = n_steps(dt)
    near = tissue(dt, "float64")
    near.step(steps)
    fine = tissue(0.1, "float64")
    fine.step(round(steps * dt / 0.1))
    assert abs(near.time - fine.time) < 0.1
    a, b = near.cell_fields(), fine.cell_fields()
    assert abs(a.max() - b.max()) < 0.01
    assert np.max(np.abs(a - b)) < 0.1  # the same cells in the same places (not a different state)


# RKL2 super-time-stepping (integrator = "rkl2"): the stability limit grows as (s^2 + s - 2)/4 times the
# explicit one. Measured 2026-12-13 (bisection to ~0.5 %, this lone cell, float64, the run length above):
# s = 3: 1.783, s = 5: 4.524, s = 8: 10.735, against 2.5, 7.0, 17.5 x 0.617 = 1.54, 4.32, 10.8 predicted.
RKL2_DT_C = {3: 1.783, 5: 4.524, 8: 10.735}


@pytest.mark.parametrize("stages", sorted(RKL2_DT_C))
def test_rkl2_boundary(stages):
    dt_c = RKL2_DT_C[stages]
    assert abs(dt_c / ((stages * stages + stages - 2) / 4 * DT_C) - 1) < 0.2  # the super-time-step law
    sim = lone_cell(0.9 * dt_c, "float64", integrator="rkl2", stages=stages)
    sim.step(n_steps(0.9 * dt_c))
    assert np.all(np.isfinite(sim.cell_fields()))
    assert 0.75 < sim.cell_series()["area"][0] / sim.model.A0 < 0.95
    sim = lone_cell(1.1 * dt_c, "float64", integrator="rkl2", stages=stages)
    with pytest.raises(StabilityError):
        sim.step(n_steps(1.1 * dt_c))


# Activity (K = 2e-5, J = 4e-3, mu = 10; scripts/stability_map.py's sweep=zeta rows, 2026-12-14, float64, the
# 16-cell tissue above). At zeta = 0.08, the top of the paper's range, Heun's limit stays where the passive tissue
# has it (0.6015; 0.5977 passive at mu = 10), but Euler's falls to 0.3836. RKL2 (5 stages) keeps its passive 4.4 up
# to |zeta| = 0.02 and falls to 1.823 at zeta = 0.05 (1.16 at 0.08). A likely reason (not checked): the active flow
# puts eigenvalues off the negative real axis, which is all that Euler's disc and RKL2's long strip cover well.
ACTIVE_LIMITS = {("heun", 0.08): 0.6015, ("euler", 0.08): 0.3836, ("rkl2", 0.05): 1.823}


def active_tissue(dt, integrator, zeta=0.08):
    return tissue(dt, "float64", mu=10.0, zeta=zeta, K=2e-5, J=4e-3, integrator=integrator)


@pytest.mark.parametrize("integrator,zeta", sorted(ACTIVE_LIMITS))
def test_active_tissue_boundary(integrator, zeta):
    dt_c = ACTIVE_LIMITS[integrator, zeta]
    sim = active_tissue(0.9 * dt_c, integrator, zeta)
    sim.step(n_steps(0.9 * dt_c))
    assert np.all(np.isfinite(sim.cell_fields()))
    sim = active_tissue(1.1 * dt_c, integrator, zeta)
    with pytest.raises(StabilityError):
        sim.step(n_steps(1.1 * dt_c))


def test_activity_costs_euler_stability_not_heun():
    """At 0.45, between the two active limits, Heun runs the active tissue and Euler blows up; the passive tissue
    runs with either (its Euler limit is Heun's, 0.5977 at mu = 10), so it is the activity that makes the difference."""
    active_tissue(0.45, "heun").step(n_steps(0.45))
    with pytest.raises(StabilityError):
        active_tissue(0.45, "euler").step(n_steps(0.45))
    tissue(0.45, "float64", mu=10.0, integrator="euler").step(n_steps(0.45))


# At gamma = 0.01 (Figs 5-7) the diffusive limit is 2.5 in this tissue, and the active flow's own limit shows:
# scripts/stability_map.py's sweep=zeta_gamma0.01 rows (2026-12-21, float64, phi_max = 2.5 as the figure scripts set
# it for gamma = 0.01) have Heun at 2.50 passive, 1.52-1.67 at |zeta| = 0.02 and 0.4433 at zeta = 0.08, below the
# 0.6015 that gamma = 0.05 keeps there.
LOW_GAMMA_ACTIVE_DT_C = 0.4433


def test_at_weak_tension_the_active_flow_sets_heun_s_limit():
    def run(dt, zeta):
        sim = tissue(dt, "float64", mu=10.0, gamma=0.01, phi_max=2.5, zeta=zeta, K=2e-5, J=4e-3)
        sim.step(n_steps(dt))
        return sim

    dt_c = LOW_GAMMA_ACTIVE_DT_C
    assert np.all(np.isfinite(run(0.9 * dt_c, 0.08).cell_fields()))
    with pytest.raises(StabilityError):
        run(1.1 * dt_c, 0.08)
    assert np.all(np.isfinite(run(1.1 * dt_c, 0.0).cell_fields()))  # without activity the same step runs
