"""What a per-site sparse layout's truncation would cost in accuracy: the engine run with phi set to 0 below eps.

Option (c) for issue 7's roofline (docs/BENCHMARKS.md, "Where things stand") stores, per site, only the cells whose
|phi| there exceeds eps, so every other value of phi is 0. MODEL.md has no such truncation: this measures what it
would change. Each step of the engine is followed by that truncation, in one of two forms:
  - bare: a cell keeps the sites where |phi_i| > eps;
  - halo: it also keeps their four neighbours, the slots the 5-point stencil reads, so that a cell can grow into
    a site where it is below eps (without them, a site next to the last kept one gains dt * 2 gamma lambda * eps a
    step, below eps, and is dropped again: the front advances only once phi beside it is ~ eps / (2 gamma lambda dt)).
The error is max |phi - phi_full| (and the relative L2 norm, and max |theta - theta_full|) at t = T against the same
run untruncated, float64 and Heun at the same dt, so it is the truncation's alone. The yardstick is the truncation
today's layout already makes: the patch's, measured the same way as that run against one on patches wider by
``--wider`` nodes (docs/ACCURACY.md, "The paper preset", has the scene's other errors: RKL2-5 at dt = 2, 3.1e-5 at
T = 20). Beside each error, the slots a site then holds (``site_occupancy.occupancy``), 8 B each, against the
patches' 4 B per covering patch.

    python scripts/sparse_truncation.py                 # paper preset, 56 cells on 100 x 100, T = 20: CPU, ~1 min
"""

from __future__ import annotations

import argparse

import numpy as np

import site_occupancy
import speed_accuracy

EPS = (1e-2, 1e-3, 1e-4, 1e-5)


def truncate(phi: np.ndarray, eps: float, halo: bool) -> np.ndarray:
    """Patches (N, P, P) with 0 wherever a sparse layout at ``eps`` holds no slot (see the module docstring)."""
    keep = np.abs(phi) > eps
    if halo:
        grown = keep.copy()
        grown[:, 1:] |= keep[:, :-1]
        grown[:, :-1] |= keep[:, 1:]
        grown[:, :, 1:] |= keep[:, :, :-1]
        grown[:, :, :-1] |= keep[:, :, 1:]
        keep = grown
    return np.where(keep, phi, 0.0)


def run(sc, start, T: float, dt: float, eps: float | None, halo: bool, device: str):
    """((patches, origins), theta, slots per site at t = T) of Heun float64 from ``start``, truncated after every
    step unless ``eps`` is None (then no slots)."""
    sim, _ = speed_accuracy.simulation(sc, start, dt, device=device)  # Heun, 5-point, float64, the start's patch
    for _ in range(round(T / dt)):
        sim.step(1)
        if eps is not None:
            sim.state.phi.assign(truncate(sim.state.phi.numpy(), eps, halo))
            sim.stepper.invalidate()  # the lattice sums were of the untruncated state
    c = sim.checkpoint_arrays()
    slots = None if eps is None else site_occupancy.occupancy(sim.cell_fields(), eps, halo)
    return (c["phi"], c["origin"]), c["theta"], slots


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=56, help="the paper preset scaled to this many cells (its density)")
    ap.add_argument("--T", type=float, default=20.0, help="active time units after the relaxation")
    ap.add_argument("--dt", type=float, default=0.2)
    ap.add_argument("--eps", type=float, nargs="+", default=list(EPS))
    ap.add_argument("--wider", type=int, default=8, help="the yardstick's patch is the preset's plus this (even)")
    ap.add_argument("--device", default="cpu")
    args = ap.parse_args(argv)
    sc = speed_accuracy.scene("paper", args.cells)
    start = speed_accuracy.start_state(sc, args.device)
    full = run(sc, start, args.T, args.dt, None, False, args.device)
    P = start[0].shape[1]
    wide = speed_accuracy.run(sc, start, args.T, args.dt, patch=P + args.wider, device=args.device)
    cover = args.cells * P ** 2 / sc["L"] ** 2
    print(f"paper preset, {args.cells} cells on {sc['L']} x {sc['L']}, P = {P}, relaxed "
          f"{sc['t_relax']:g}, then T = {args.T:g} at dt = {args.dt:g} (Heun, float64): {cover:.2f} patches cover a "
          f"site, {4 * cover:.1f} B of float32 phi")
    print(f"{'eps':>7} {'form':>5} {'max |dphi|':>11} {'rel L2':>9} {'max |dtheta|':>13} {'slots/site':>11} "
          f"{'B/site':>7}")
    worst, rel, dtheta = speed_accuracy.errors(*full[:2], wide[:2], sc["L"])
    print(f"{'patch':>7} {P:5d} {worst:11.2e} {rel:9.2e} {dtheta:13.2e}   (against patch {P + args.wider})")
    for eps in args.eps:
        for halo in (False, True):
            phi, theta, slots = run(sc, start, args.T, args.dt, eps, halo, args.device)
            worst, rel, dtheta = speed_accuracy.errors(phi, theta, full[:2], sc["L"])
            print(f"{eps:7.0e} {'halo' if halo else 'bare':>5} {worst:11.2e} {rel:9.2e} {dtheta:13.2e} "
                  f"{slots.mean():11.2f} {site_occupancy.SLOT_BYTES * slots.mean():7.1f}", flush=True)


if __name__ == "__main__":
    main()
