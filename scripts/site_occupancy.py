"""How many cells a lattice site holds, against how many patches cover it: the bound on a per-site sparse layout.

Issue 7's third option for the roofline (after restating the target, (a), and the site-by-site data flow of
``scripts/gather_probe.py``, (b)) would store, per site, only the cells whose phi there exceeds a threshold eps (a
short list of (cell, phi) pairs, as multi-phase-field codes with "active parameter tracking" do), instead of
every cell's P x P patch. Its bytes per site scale with the cells held above eps, the patches' with the cells whose
patch covers the site (N P^2 / L^2, 13.4 at the paper's density and P = 49). This script seeds a scene at the
paper's density, relaxes it, runs it, and counts both from the cells' fields, at each eps.

    python scripts/site_occupancy.py --cells 23 --t-run 100      # a 64 x 64 lattice, the CPU, about a minute

A count, not a timing: it says how much a sparse layout could save at most, before the cost of finding a
neighbour's slot by its cell's id and the truncation error of dropping phi < eps (MODEL.md has no such truncation).
"""

from __future__ import annotations

import argparse

import numpy as np

from bench import PAPER, paper_side  # the paper preset's model, dt and patch, and the lattice side at its density
from warpcell import Simulation

EPS = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5)
SLOT_BYTES = 8  # a float32 phi and an int32 cell id per held cell


def occupancy(phi: np.ndarray, eps: float) -> np.ndarray:
    """Cells with phi > eps at each site, from phi of shape (N, Ly, Lx)."""
    return (phi > eps).sum(axis=0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=23)
    ap.add_argument("--t-relax", type=float, default=200.0)
    ap.add_argument("--t-run", type=float, default=100.0, help="active time after the relaxation")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--device", default="cpu")
    args = ap.parse_args(argv)
    L = paper_side(args.cells)
    sim = Simulation.seeded(args.cells, L, L, PAPER, seed=args.seed, device=args.device)
    sim.relax(args.t_relax)
    sim.step(round(args.t_run / sim.numerics.dt))
    phi = sim.cell_fields()
    P = sim.state.patch
    cover = args.cells * P * P / (L * L)
    print(f"{args.cells} cells on {L} x {L}, P = {P}, t = {sim.time:g} after {args.t_relax:g} of relaxation: "
          f"{cover:.2f} patches cover a site ({4 * cover:.1f} B of float32 phi)")
    print(f"{'eps':>8} {'mean':>6} {'max':>4} {'>=3':>6} {'B/site':>7} {'patches/held':>13}")
    for eps in EPS:
        n = occupancy(phi, eps)
        print(f"{eps:8.0e} {n.mean():6.2f} {n.max():4d} {(n >= 3).mean():6.3f} {SLOT_BYTES * n.mean():7.1f} "
              f"{cover / n.mean():13.2f}")


if __name__ == "__main__":
    main()
