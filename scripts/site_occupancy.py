"""How many cells a lattice site holds, against how many patches cover it: the bound on a per-site sparse layout.

Issue 7's third option for the roofline (after restating the target, (a), and the site-by-site data flow of
``scripts/gather_probe.py``, (b)) would store, per site, only the cells whose |phi| there exceeds a threshold eps (a
short list of (cell, phi) pairs, as multi-phase-field codes with "active parameter tracking" do), instead of
every cell's P x P patch. Its bytes per site scale with the cells held above eps, the patches' with the cells whose
patch covers the site (N P^2 / L^2, 13.45 at the paper's density and P = 49). This script seeds a scene at the
paper's density, relaxes it, runs it, and counts the first from the cells' fields at each eps.

    python scripts/site_occupancy.py --cells 89 --t-run 1000     # a 126 x 126 lattice, the CPU, about 75 s

A count, not a timing: it says how much a sparse layout could save at most, before the cost of finding a
neighbour's slot by its cell's id. The truncation error of dropping |phi| <= eps (MODEL.md has no such truncation) is
``scripts/sparse_truncation.py``'s.
"""

from __future__ import annotations

import argparse

import numpy as np

from bench import PAPER, paper_side  # the paper preset's model, dt and patch, and the lattice side at its density
from warpcell import Simulation

EPS = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5)
SLOT_BYTES = 8  # a float32 phi and an int32 cell id per held cell


def occupancy(phi: np.ndarray, eps: float, halo: bool = False) -> np.ndarray:
    """Cells with |phi| > eps at each site, from phi of shape (N, Ly, Lx) on the periodic lattice; with ``halo``
    also the cells above eps at one of the site's four neighbours: the slots a 5-point stencil reads."""
    held = np.abs(phi) > eps
    if halo:
        held = held | np.roll(held, 1, -1) | np.roll(held, -1, -1) | np.roll(held, 1, -2) | np.roll(held, -1, -2)
    return held.sum(axis=0)


def measure(cells: int, t_relax: float, t_run: float, seed: int, device):
    """Seed ``cells`` at the paper's density, relax and run them; the simulation, the patches covering a site,
    and the cells held per site at each of ``EPS``, bare and with the stencil's halo."""
    L = paper_side(cells)
    sim = Simulation.seeded(cells, L, L, PAPER, seed=seed, device=device)
    sim.relax(t_relax)
    sim.step(round(t_run / sim.numerics.dt))
    phi = sim.cell_fields()
    held = {(eps, halo): occupancy(phi, eps, halo) for eps in EPS for halo in (False, True)}
    return sim, cells * sim.state.patch ** 2 / (L * L), held


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=23)
    ap.add_argument("--t-relax", type=float, default=200.0)
    ap.add_argument("--t-run", type=float, default=100.0, help="active time after the relaxation")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--device", default="cpu")
    args = ap.parse_args(argv)
    sim, cover, held = measure(args.cells, args.t_relax, args.t_run, args.seed, args.device)
    print(f"{args.cells} cells on {sim.state.Lx} x {sim.state.Ly}, P = {sim.state.patch}, t = {sim.time:g} after "
          f"{args.t_relax:g} of relaxation: "
          f"{cover:.2f} patches cover a site ({4 * cover:.1f} B of float32 phi)")
    print(f"{'eps':>8} {'form':>5} {'mean':>6} {'max':>4} {'>=3':>6} {'B/site':>7} {'patches/held':>13}")
    for (eps, halo), n in held.items():
        print(f"{eps:8.0e} {'halo' if halo else 'bare':>5} {n.mean():6.2f} {n.max():4d} {(n >= 3).mean():6.3f} "
              f"{SLOT_BYTES * n.mean():7.1f} {cover / n.mean():13.2f}")


if __name__ == "__main__":
    main()
