"""Speed vs accuracy of the explicit methods on a fixed active scene.

Scenes (``--scene``):
  small - 16 cells of the paper's shape parameters (R = 8, lambda = 4, gamma = 0.05, mu = 3, kappa = 0.2, xi = 1)
          seeded at random (seed 2, random directors) on a 54 x 54 periodic lattice (packing 1.10), relaxed
          passively for 20 time units, then run actively (zeta = 0.05, K = 0.02, J = 0.05: every term of the model
          on).  Too small to fill a GPU: there a step costs its launches.
  paper - the paper preset (warpcell/scenes/paper.toml: 896 cells on 400 x 400, mu = 10, zeta = 0.01, patch 49,
          directors along x, seed 1), relaxed passively for 200 time units; ``--cells N`` scales it at the same
          density (L = 400 sqrt(N / 896)).  It fills an H100, so there a step costs its work.
Every method runs T time units from the same relaxed start (relaxation: float64, Heun, dt = 0.05).

Reference: float64, Heun, 5-point stencil, the scene's patch, dt = dt_ref (default 0.005); its own error is
estimated by the run at 2 dt_ref (Richardson: |ref(2h) - ref(h)| / 3 for a 2nd-order method) and printed.
The 9-point stencil changes the discrete equations, so its runs are measured twice: against a 9-point
reference (same recipe: float64, Heun, dt_ref, 9pt) -- its *time-integration* error -- and against the
5-point reference -- its total difference from the default discretisation.  Patch sizes other than the
scene's (41 small, 49 paper; 45 until session 22) are measured against the scene's-patch reference (the
patch truncation is part of their error).

Errors at t = T over every cell and the full lattice (each phi_i zero outside its patch, compared in a window
that holds both runs' patches): max |phi - phi_ref| and the relative L2 norm ||phi - phi_ref||_2 / ||phi_ref||_2;
also max |theta - theta_ref|.  Cost: wall seconds per simulated time
unit of ``Simulation.step`` (kernels compiled beforehand; health checks every 10 steps included).

    python scripts/speed_accuracy.py                     # CPU, ~40 s on 2 cores
    python scripts/speed_accuracy.py --device cuda --csv docs/figures/speed_accuracy_gpu.csv \
        --plot docs/figures/speed_accuracy_gpu.png
    python scripts/speed_accuracy.py --device cuda --scene paper --csv docs/figures/speed_accuracy_paper_gpu.csv \
        --plot docs/figures/speed_accuracy_paper_gpu.png
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time

import numpy as np
import warp as wp

wp.config.log_level = 30

import warpcell  # noqa: E402
from warpcell.parameters import from_mapping  # noqa: E402
from warpcell.scene import load_preset  # noqa: E402

SMALL = {"R": 8.0, "lambda": 4.0, "gamma": 0.05, "mu": 3.0, "kappa": 0.2, "xi": 1.0,
         "zeta": 0.05, "K": 0.02, "J": 0.05}
MODEL_KEYS = tuple(SMALL)


def scene(name: str, cells: int | None = None) -> dict:
    """The scene's model parameters, lattice, seeding, relaxation and patch (the patch sweep's centre)."""
    if name == "small":
        return dict(params=SMALL, cells=16, L=54, seed=2, random_angles=True, t_relax=20.0, patch=0, patches=[37, 51])
    preset = load_preset("paper")
    n = cells or preset["cells"]["N"]
    L = round(preset["lattice"]["Lx"] * math.sqrt(n / preset["cells"]["N"]))
    return dict(params={k: preset["model"][k] for k in MODEL_KEYS}, cells=n, L=L, seed=preset["run"]["seed"],
                random_angles=preset["cells"]["random_angles"], t_relax=preset["run"]["t_relax"],
                patch=preset["cells"]["patch"], patches=[41, 51])


def start_state(sc: dict, device: str):
    """(patches (N, P, P), origins (N, 3), theta) after the passive relaxation, in float64."""
    sim = warpcell.Simulation.seeded(sc["cells"], sc["L"], sc["L"], {**sc["params"], "dt": 0.05, "integrator": "heun",
                                     "patch": sc["patch"]}, seed=sc["seed"], random_angles=sc["random_angles"],
                                     device=device, dtype="float64")
    sim.relax(sc["t_relax"])
    c = sim.checkpoint_arrays()
    return c["phi"].astype(np.float64), c["origin"], c["theta"].astype(np.float64)


def resized(phi, origin, P: int, L: int):
    """The patches padded with zeros (or cropped) about their centre to side P, their origins moved to match."""
    d = (P - phi.shape[1]) // 2
    if d >= 0:
        phi = np.pad(phi, ((0, 0), (d, d), (d, d)))
    else:
        phi = phi[:, -d:d, -d:d]
    origin = origin.copy()
    origin[:, :2] = (origin[:, :2] - d) % L
    return phi, origin


def restart(sim, phi, origin, theta):
    """Put ``sim`` back at the start (patches, origins, angles; step and time 0) in its own arrays, which its
    CUDA graphs read, and let its stepper sum the lattice afresh."""
    state = sim.state
    state.phi.assign(phi.astype(state.phi.numpy().dtype))
    state.origin.assign(np.ascontiguousarray(origin, dtype=np.int32))
    state.theta.assign(theta.astype(state.theta.numpy().dtype))
    state.step, state.time = 0, 0.0
    sim.stepper.invalidate()


def simulation(sc, start, dt, integrator="heun", stencil="5pt", dtype="float64", patch=None, device="cpu"):
    """A Simulation of the scene from ``start`` with this method; its patches resized to ``patch`` (default the
    start's). Returns it and the start as it was laid into it: (patches, origins, theta)."""
    phi0, origin0, theta0 = start
    P = patch or phi0.shape[1]
    phi0, origin0 = resized(phi0, origin0, P, sc["L"])
    integrator, _, stages = integrator.partition("-")  # "rkl2-5": RKL2 with 5 stages
    model, numerics = from_mapping({**sc["params"], "dt": dt, "integrator": integrator, "stencil": stencil,
                                    "patch": P, "stages": int(stages or 5), "precision": dtype})
    sim = warpcell.Simulation.from_patches(phi0, origin0, theta0, model, numerics, sc["L"], sc["L"], device=device)
    return sim, (phi0, origin0, theta0)


def run(sc, start, T, dt, integrator="heun", stencil="5pt", dtype="float64", patch=None, device="cpu", repeats=1):
    """((patches, origins), theta, seconds per simulated time unit); the fastest of ``repeats`` timed runs."""
    steps = round(T / dt)
    assert abs(steps * dt - T) < 1e-9 * T, f"T = {T} is not a whole number of steps of {dt}"
    sim, (phi0, origin0, theta0) = simulation(sc, start, dt, integrator, stencil, dtype, patch, device)
    # compile (module load) outside the timing, and on a GPU record the CUDA graphs too (a short run on a GPU
    # otherwise times mostly its graph captures): a throw-away run (one step on the CPU), then the same start again
    sim.step(steps if sim.device.is_cuda else 1)
    best, out = math.inf, None
    for _ in range(repeats):
        restart(sim, phi0, origin0, theta0)
        wp.synchronize_device(sim.device)
        t = time.perf_counter()
        sim.step(steps)
        wp.synchronize_device(sim.device)
        best = min(best, time.perf_counter() - t)
        c = sim.checkpoint_arrays()
        out = ((c["phi"].astype(np.float64), c["origin"]), c["theta"].astype(np.float64))
    return out[0], out[1], best / T


def difference(run, ref, L: int):
    """(max |phi - phi_ref|, ||phi - phi_ref||_2, ||phi_ref||_2) of cells given as patches and origins: each cell's
    two patches are laid into one window that holds both (zero elsewhere, as on the full lattice)."""
    (a, oa), (b, ob) = run, ref
    worst, sq, ref_sq = 0.0, 0.0, float(np.sum(b * b))
    for i in range(len(a)):
        s = (oa[i, :2] - ob[i, :2] + L // 2) % L - L // 2  # (dx, dy) of run's patch from the reference's
        lo = np.minimum(0, s)
        hi = np.maximum(b.shape[1], s + a.shape[1])
        w = np.zeros((hi[1] - lo[1], hi[0] - lo[0]))
        w[s[1] - lo[1]:s[1] - lo[1] + a.shape[1], s[0] - lo[0]:s[0] - lo[0] + a.shape[2]] += a[i]
        w[-lo[1]:-lo[1] + b.shape[1], -lo[0]:-lo[0] + b.shape[2]] -= b[i]
        worst = max(worst, float(np.max(np.abs(w))))
        sq += float(np.sum(w * w))
    return worst, math.sqrt(sq), math.sqrt(ref_sq)


def errors(phi, theta, ref, L):
    worst, d2, r2 = difference(phi, ref[0], L)
    return worst, d2 / r2, float(np.max(np.abs(theta - ref[1])))


def plot(rows, path, device_name):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 5))
    for ax in axes:
        ax.set_prop_cycle(color=plt.cm.tab20.colors)
    for ax, key, label in ((axes[0], "err_max", "max |Δφ| at t = T"), (axes[1], "err_l2", "relative L2 error of φ")):
        for m in sorted({r["method"] for r in rows}, key=lambda s: (("9pt" in s), ("P=" in s), s)):
            for refname, ls in (("own", "-"), ("5pt", ":")):
                sel = sorted((r for r in rows if r["method"] == m and r["reference"] == refname), key=lambda r: r["s_per_time"])
                if not sel or (refname == "5pt" and "9pt" not in m):
                    continue
                lab = m + (" vs 9pt ref" if "9pt" in m and refname == "own" else " vs 5pt ref" if refname == "5pt" else "")
                ax.plot([r["s_per_time"] for r in sel], [max(r[key], 1e-17) for r in sel], ls, marker="o", ms=3.5, label=lab)
                if refname == "own" and (m in ("heun 5pt float64", "euler 5pt float64") or m.startswith("rkl2")):
                    for r in sel:
                        ax.annotate(f"{r['dt']:g}", (r["s_per_time"], r[key]), fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.set(xscale="log", yscale="log", xlabel=f"wall seconds per simulated time unit ({device_name})", ylabel=label)
        ax.grid(True, which="major", alpha=0.3)
    axes[0].set_title("error vs time to solution (labels: Δt)")
    axes[1].legend(fontsize=6.5, loc="lower left")
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=130)
    print(f"wrote {path}")


FIELDS = ["method", "integrator", "stencil", "dtype", "patch", "dt", "reference", "err_max", "err_l2", "err_theta",
          "s_per_time", "steps"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--scene", choices=["small", "paper"], default="small")
    ap.add_argument("--cells", type=int, default=None, help="paper scene only: this many cells at the paper's density")
    ap.add_argument("--T", type=float, default=20.0)
    ap.add_argument("--dt-ref", type=float, default=0.005)
    ap.add_argument("--dts", type=float, nargs="+", default=[0.5, 0.4, 0.2, 0.1, 0.05, 0.025])
    ap.add_argument("--patches", type=int, nargs="*", default=None, help="default: 37 51 (small), 41 51 (paper)")
    ap.add_argument("--rkl2-dts", type=float, nargs="+", default=[4.0, 2.0, 1.0, 0.5],
                    help="steps for the RKL2 super-time-steppers (5 and 8 stages)")
    ap.add_argument("--repeats", type=int, default=1, help="timed repeats per point (fastest kept)")
    ap.add_argument("--quick", action="store_true", help="T = 4, dts 0.4 0.1 0.025, dt_ref 0.0125, no patch sweep")
    ap.add_argument("--csv", default="docs/figures/speed_accuracy.csv")
    ap.add_argument("--plot", default="docs/figures/speed_accuracy.png")
    ap.add_argument("--replot", action="store_true", help="only redraw the chart from an existing --csv")
    a = ap.parse_args(argv)
    if a.replot:
        with open(a.csv) as f:
            rows = [{k: (float(v) if k in ("dt", "err_max", "err_l2", "err_theta", "s_per_time") else v) for k, v in r.items()}
                    for r in csv.DictReader(f)]
        dev = wp.get_device(a.device)
        plot(rows, a.plot, f"{dev.alias}: {dev.name}")
        return rows
    if a.quick:
        a.T, a.dts, a.dt_ref, a.patches, a.rkl2_dts = 4.0, [0.4, 0.1, 0.025], 0.0125, [], [2.0, 1.0]
    sc = scene(a.scene, a.cells)
    if a.patches is None:
        a.patches = sc["patches"]
    L = sc["L"]
    t0 = time.perf_counter()
    start = start_state(sc, a.device)
    print(f"start state relaxed ({time.perf_counter() - t0:.1f} s)", flush=True)

    refs = {}
    for st in ("5pt", "9pt"):
        phi, th, spt = run(sc, start, a.T, a.dt_ref, "heun", st, "float64", device=a.device)
        phi2, th2, _ = run(sc, start, a.T, 2 * a.dt_ref, "heun", st, "float64", device=a.device)
        refs[st] = (phi, th)
        e = errors(phi2, th2, refs[st], L)
        print(f"reference {st}: heun float64 dt={a.dt_ref:g} ({spt * a.T:.1f} s); |ref(2h)-ref(h)|: max {e[0]:.2e}, "
              f"L2 {e[1]:.2e} -> estimated reference error ~{e[0] / 3:.1e} (max)", flush=True)
    d = errors(refs["9pt"][0], refs["9pt"][1], refs["5pt"], L)
    print(f"9pt reference vs 5pt reference: max {d[0]:.3e}, L2 {d[1]:.3e}  (the discretisation difference)", flush=True)

    configs = []
    for integ in ("heun", "euler"):
        for dtype in ("float64", "float32"):
            configs.append((integ, "5pt", dtype, 0))
        configs.append((integ, "9pt", "float64", 0))
    configs.append(("heun", "9pt", "float32", 0))
    for P in a.patches:
        configs.append(("heun", "5pt", "float64", P))
    configs += [("rkl2-5", "5pt", "float64", 0), ("rkl2-5", "5pt", "float32", 0), ("rkl2-8", "5pt", "float64", 0)]
    rows = []
    for integ, st, dtype, P in configs:
        name = f"{integ} {st} {dtype}" + (f" P={P}" if P else "")
        for dt in (a.rkl2_dts if integ.startswith("rkl2") else a.dts):
            try:
                phi, th, spt = run(sc, start, a.T, dt, integ, st, dtype, P, a.device, a.repeats)
            except warpcell.StabilityError as err:
                print(f"{name:28s} dt={dt:<6g} UNSTABLE: {err}", flush=True)
                continue
            for refname in (("own", "5pt") if st == "9pt" else ("own",)):
                ref = refs[st] if refname == "own" else refs["5pt"]
                e = errors(phi, th, ref, L)
                rows.append(dict(method=name, integrator=integ, stencil=st, dtype=dtype, patch=P or start[0].shape[1], dt=dt,
                                 reference=refname, err_max=e[0], err_l2=e[1], err_theta=e[2], s_per_time=spt,
                                 steps=round(a.T / dt)))
                print(f"{name:28s} dt={dt:<6g} ref={refname:3s} max|dphi|={e[0]:.3e} L2={e[1]:.3e} "
                      f"|dtheta|={e[2]:.2e}  {spt * 1e3:.2f} ms/time-unit", flush=True)
    os.makedirs(os.path.dirname(a.csv) or ".", exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {a.csv}")
    # empirical orders of convergence (5pt, float64, own reference): slope of log err vs log dt
    for integ in ("heun", "euler"):
        sel = sorted((r for r in rows if r["method"] == f"{integ} 5pt float64" and r["reference"] == "own"), key=lambda r: r["dt"])
        if len(sel) >= 2:
            x, y = np.log([r["dt"] for r in sel]), np.log([r["err_max"] for r in sel])
            print(f"observed order {integ} 5pt float64 (max error, all dt): {np.polyfit(x, y, 1)[0]:.2f}")
    dev = wp.get_device(a.device)
    plot(rows, a.plot, f"{a.scene} scene, {sc['cells']} cells; {dev.alias}: {dev.name}")
    print(f"total {time.perf_counter() - t0:.0f} s")
    return rows


if __name__ == "__main__":
    sys.exit(0 if main() is not None else 1)
