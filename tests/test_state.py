"""Patch buffers: the guard elements that let the stencil read a node's neighbours unconditionally."""

import numpy as np
import pytest
import warp as wp

import warpcell
from warpcell.state import guarded, patch_buffer
from conftest import ACTIVE


def _with_guards(a: wp.array) -> wp.array:
    """The whole allocation behind ``patch_buffer`` ``a``: its P + 1 guard elements on either side included."""
    guard = a.shape[1] + 1
    return wp.array(ptr=a.ptr - guard * wp.types.type_size_in_bytes(a.dtype), shape=(a.size + 2 * guard,),
                    dtype=a.dtype, device=a.device)


def test_patch_buffer_holds_its_values_between_zero_guards(device):
    values = np.arange(3 * 4 * 4, dtype=np.float32).reshape(3, 4, 4) + 1
    a = patch_buffer(3, 4, wp.float32, device, values)
    np.testing.assert_array_equal(a.numpy(), values)
    whole = _with_guards(a).numpy()
    np.testing.assert_array_equal(whole[5:-5], values.ravel())
    assert not whole[:5].any() and not whole[-5:].any()
    assert guarded(a) and guarded(a.flatten())
    assert not guarded(wp.array(values, dtype=wp.float32, device=device))


def test_a_stepper_refuses_patches_without_guards(device):
    sim = warpcell.Simulation.seeded(2, 32, 32, ACTIVE, seed=1, device=device, dtype="float64")
    plain = wp.clone(sim.state.phi)  # a copy without guards
    with pytest.raises(AssertionError, match="patch_buffer"):
        sim.stepper.evaluate(plain, sim.state.theta, sim.state.origin, warpcell.kernels.rates.Update.OMEGA,
                             kernels=sim.stepper.diagnostic_kernels, summed=False)


@pytest.mark.parametrize("integrator", ["heun", "rkl2"])
def test_the_stencil_never_uses_what_it_reads_past_the_patches(device, integrator):
    """Guards full of NaN change nothing: the first and last cells' edge nodes read them, masked to 0."""
    params = {**ACTIVE, "integrator": integrator, **({"stages": 3, "dt": 0.3} if integrator == "rkl2" else {})}

    def run(poison):
        sim = warpcell.Simulation.seeded(5, 40, 36, params, seed=3, random_angles=True, device=device, dtype="float64")
        if poison:
            ws = sim.stepper.ws
            for a in (sim.state.phi, ws.phi_star, ws.phi_next, *((ws.phi_third, ws.k1_phi) if integrator == "rkl2" else ())):
                whole = _with_guards(a)
                guard = a.shape[1] + 1
                values = whole.numpy()
                values[:guard] = values[-guard:] = np.nan
                whole.assign(values)
        sim.step(20)
        return sim.state.phi.numpy(), sim.theta

    (phi, theta), (phi_poisoned, theta_poisoned) = run(False), run(True)
    assert np.isfinite(phi_poisoned).all()
    np.testing.assert_array_equal(phi_poisoned, phi)
    np.testing.assert_array_equal(theta_poisoned, theta)
