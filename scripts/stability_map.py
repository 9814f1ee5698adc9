"""Stability map: the largest stable time step of each explicit method, by bisection with the blow-up detector.

For each method (integrator heun|euler x stencil 5pt|9pt; RKL2 with 5 stages in the activity sweep) and each point, a run of fixed simulated
time T (default 100 time units, but at least 200 steps) is either *stable* (it reaches T without ``StabilityError``) or *unstable*
(the detector fires).  Starting from a stable step (0.3 x the estimate 1/(8 gamma lambda) of MODEL.md §6,
which must pass; if it does not, the point is rerun at 0.05 x the estimate and reported as a
"physical" failure -- the parameters do not keep the cells intact -- if that fails too, and skipped; if the small
step runs, the limit is bisected between the two), dt grows by
1.5x until a run fails, then the bracket [stable, unstable] is bisected (geometric mean) to a relative
width ``--rtol``.  The result dt_c is the largest step *found* stable.  Monotonicity is then checked:
runs at 0.5, 0.7, 0.9 dt_c must be stable and at 1.1, 1.3, 2 dt_c unstable (column ``monotone``).

Sweeps: gamma_lambda, mu and kappa (passive); zeta (the tissue active, gamma = 0.05, mu = 10, the scenes' K and J);
zeta_gamma0.01 (the same with gamma = 0.01 and phi_max = 2.5, Heun only, where the flow sets the limit).

Scenes (both start from sharp discs, so every lattice mode is seeded at O(1), as in a real relaxation):
  lone   - one cell, a sharp disc of radius R on a 64 x 64 periodic lattice;
  tissue - 16 cells seeded at random (seed 1) on 54 x 54 (packing N pi R^2 / L^2 = 1.10, close to the
           paper's 1.126), sharp discs of radius max(R/2, 4) as in MODEL.md §7.

The linear estimate beside the measurement: the fastest mode is the lattice checkerboard, with
eigenvalue -(2 gamma lambda) * m - 8 gamma / lambda (m = 8 for the 5-point Laplacian, 16/3 for the
9-point one; 8 gamma/lambda is the double-well curvature at phi = 0 and 1); Euler and Heun are both stable
on the negative real axis for |z| <= 2, so dt_lin = 2 / (2 gamma lambda m + 8 gamma / lambda).

    python scripts/stability_map.py                 # full map (a few minutes on 2 CPU cores)
    python scripts/stability_map.py --quick         # Heun/Euler 5pt, lone cell, 4 grid points
    python scripts/stability_map.py --dtype float32 --csv docs/figures/stability_map_f32.csv --no-plot
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import multiprocessing as mp
import os
import sys
import time

import numpy as np

BASE = {"R": 8.0, "lambda": 4.0, "gamma": 0.05, "mu": 3.0, "kappa": 0.2, "xi": 1.0,
        "zeta": 0.0, "K": 0.0, "J": 0.0}
SCENES = {"lone": dict(N=1, L=64), "tissue": dict(N=16, L=54)}
METHODS = [("heun", "5pt"), ("euler", "5pt"), ("heun", "9pt"), ("euler", "9pt")]
GAMMAS = [0.01, 0.025, 0.05, 0.1]
LAMBDAS = [2.0, 4.0]
MUS = [1.0, 3.0, 10.0, 30.0, 100.0]
KAPPAS = [0.05, 0.2, 0.5, 1.0, 2.0]
# Activity: the paper's range of zeta is +-3e-4 to +-8e-2 (extensile > 0); K and J at the scene files' values, mu = 10
# as in the paper preset (mu = 3 dissolves active cells at zeta = 0.02, warpcell/scenes/bend.toml).
ZETAS = [-0.08, -0.05, -0.02, -0.01, 0.01, 0.02, 0.05, 0.08]
ACTIVE = {"mu": 10.0, "K": 2e-5, "J": 4e-3}
# gamma = 0.01 (Figs 5-7): its diffusive limit is 5 x gamma = 0.05's, so the active flow's own limit shows; phi may
# pass 1.5 there without a blow-up (docs/FIGURES.md), so the range check is widened as the figure scripts widen it
LOW_GAMMA = {"gamma": 0.01, "phi_max": 2.5}


def disc(L: int, centre, radius: float) -> np.ndarray:
    X, Y = np.meshgrid(np.arange(L), np.arange(L))
    dx = (X - centre[0] + L / 2) % L - L / 2
    dy = (Y - centre[1] + L / 2) % L - L / 2
    return (dx * dx + dy * dy <= radius * radius).astype(float)


def make_sim(scene: str, params: dict, dtype: str, device: str = "cpu"):
    import warpcell

    if scene == "lone":
        L = SCENES["lone"]["L"]
        return warpcell.Simulation.from_fields(disc(L, (L / 2, L / 2), params["R"])[None], [0.0], params,
                                               device=device, dtype=dtype)
    s = SCENES[scene]
    return warpcell.Simulation.seeded(s["N"], s["L"], s["L"], params, seed=1, device=device, dtype=dtype)


MIN_STEPS = 200


def run_once(scene: str, params: dict, dt: float, T: float, dtype: str, device: str = "cpu", min_steps: int | None = None):
    """(stable?, message): run max(ceil(T/dt), min_steps) steps at dt with the detector on (the step floor keeps
    a marginal instability at large dt, where T/dt is only a few steps, from passing unseen)."""
    from warpcell.errors import StabilityError

    p = {**params, "dt": float(dt)}
    sim = make_sim(scene, p, dtype, device)
    steps = max(MIN_STEPS if min_steps is None else min_steps, math.ceil(T / dt - 1e-9))
    try:
        sim.step(steps)
    except StabilityError as err:
        return False, str(err)
    return True, ""


def cause(msg: str) -> str:
    for key, short in (("non-finite", "nonfinite"), ("outside [", "phi_range"), ("patch edge", "patch_edge"),
                       ("dissolved", "dissolved"), ("> ", "area_max")):
        if key in msg:
            return short
    return "other" if msg else ""


def laplacian_eig(stencil: str) -> float:
    return 8.0 if stencil == "5pt" else 16.0 / 3.0


def find_limit(scene, params, integrator, stencil, dtype, T, rtol, device="cpu"):
    p = {**params, "integrator": integrator, "stencil": stencil}
    g, lam = p["gamma"], p["lambda"]
    est = 1.0 / (8.0 * g * lam)
    lin = 2.0 / (2.0 * g * lam * laplacian_eig(stencil) + 8.0 * g / lam)
    t0 = time.perf_counter()
    runs = 0
    row = dict(scene=scene, integrator=integrator, stencil=stencil, dtype=dtype, gamma=g, **{"lambda": lam},
               mu=p["mu"], kappa=p["kappa"], zeta=p["zeta"], gamma_lambda=g * lam, dt_est=est, dt_lin=lin, T=T)
    lo = 0.3 * est
    ok, msg = run_once(scene, p, lo, T, dtype, device)
    runs += 1
    hi, hi_msg = None, ""
    if not ok:
        # physical or numerical?  The same scene at a 6x smaller step: if it fails too, the parameters do not
        # keep the cells intact (MODEL.md §7) and there is no time-step limit to measure; if it runs, the limit
        # lies between the two (an active flow's, far below the diffusive estimate) and is bisected there.
        ok_small, _ = run_once(scene, p, 0.05 * est, T, dtype, device, min_steps=0)
        runs += 1
        if not ok_small:
            row.update(dt_c=float("nan"), dt_hi=float("nan"), ratio_est=float("nan"), ratio_lin=float("nan"),
                       cause_hi="baseline_failed(physical):" + cause(msg), monotone="", runs=runs,
                       seconds=round(time.perf_counter() - t0, 2), message=msg[:160])
            return row
        lo, hi, hi_msg = 0.05 * est, lo, msg
    x = lo
    while hi is None:
        x *= 1.5
        if x > 30 * est:
            break
        ok, msg = run_once(scene, p, x, T, dtype, device)
        runs += 1
        if ok:
            lo = x
        else:
            hi, hi_msg = x, msg
    if hi is None:
        row.update(dt_c=lo, dt_hi=float("nan"), ratio_est=lo / est, ratio_lin=lo / lin, cause_hi="none<30est",
                   monotone="", runs=runs, seconds=round(time.perf_counter() - t0, 2), message="")
        return row
    while hi / lo > 1.0 + rtol:
        mid = math.sqrt(lo * hi)
        ok, msg = run_once(scene, p, mid, T, dtype, device)
        runs += 1
        if ok:
            lo = mid
        else:
            hi, hi_msg = mid, msg
    mono = True
    for f in (0.5, 0.7, 0.9):
        ok, _ = run_once(scene, p, f * lo, T, dtype, device)
        mono &= ok
    for f in (1.1, 1.3, 2.0):
        ok, _ = run_once(scene, p, f * lo, T, dtype, device)
        mono &= not ok
    runs += 6
    row.update(dt_c=lo, dt_hi=hi, ratio_est=lo / est, ratio_lin=lo / lin, cause_hi=cause(hi_msg),
               monotone="yes" if mono else "NO", runs=runs, seconds=round(time.perf_counter() - t0, 2),
               message=hi_msg[:160])
    return row


def _job(args):
    import warp as wp

    wp.config.log_level = 30
    kind, scene, params, integrator, stencil, dtype, T, rtol = args
    row = find_limit(scene, params, integrator, stencil, dtype, T, rtol)
    row["sweep"] = kind
    print(f"[{kind}] {scene:6s} {integrator:5s} {stencil} g={row['gamma']:<6g} lam={row['lambda']:<3g} "
          f"mu={row['mu']:<5g} kappa={row['kappa']:<5g} zeta={row['zeta']:<5g}  dt_c={row['dt_c']:.4g}  est={row['dt_est']:.4g}  "
          f"dt_c/est={row['ratio_est']:.3f}  dt_c/lin={row['ratio_lin']:.3f}  {row['cause_hi']}  "
          f"mono={row['monotone']}  ({row['runs']} runs, {row['seconds']} s)", flush=True)
    return row


def jobs(quick: bool, dtype: str, T: float, rtol: float):
    out = []
    if quick:
        for (integ, st), (g, lam) in itertools.product(METHODS[:2], [(0.025, 4.0), (0.05, 4.0), (0.1, 2.0), (0.1, 4.0)]):
            out.append(("gamma_lambda", "lone", {**BASE, "gamma": g, "lambda": lam, "mu": 10.0 if g >= 0.1 else 3.0},
                        integ, st, dtype, T, rtol))
        return out
    for scene, (integ, st), g, lam in itertools.product(SCENES, METHODS, GAMMAS, LAMBDAS):
        # MODEL.md §7: with gamma = 0.1, mu = 3 dissolves cells started as small discs; mu = 10 holds them.
        mu = 10.0 if g >= 0.1 else 3.0
        out.append(("gamma_lambda", scene, {**BASE, "gamma": g, "lambda": lam, "mu": mu}, integ, st, dtype, T, rtol))
    for scene, (integ, st), mu in itertools.product(SCENES, METHODS[:2], MUS):
        out.append(("mu", scene, {**BASE, "mu": mu}, integ, st, dtype, T, rtol))
    for (integ, st), kappa in itertools.product(METHODS[:2], KAPPAS):  # repulsion acts between cells only
        out.append(("kappa", "tissue", {**BASE, "kappa": kappa}, integ, st, dtype, T, rtol))
    for (integ, st), zeta in itertools.product(METHODS[:2] + [("rkl2", "5pt")], ZETAS):  # active flow is in tissues
        out.append(("zeta", "tissue", {**BASE, **ACTIVE, "zeta": zeta}, integ, st, dtype, T, rtol))
    for zeta in [0.0] + ZETAS:  # Heun, the figure scripts' method, at the figures' weakest tension
        out.append(("zeta_gamma0.01", "tissue", {**BASE, **ACTIVE, **LOW_GAMMA, "zeta": zeta}, "heun", "5pt", dtype, T,
                    rtol))
    return out


FIELDS = ["sweep", "scene", "integrator", "stencil", "dtype", "gamma", "lambda", "mu", "kappa", "zeta", "gamma_lambda",
          "dt_est", "dt_lin", "dt_c", "dt_hi", "ratio_est", "ratio_lin", "cause_hi", "monotone", "T", "runs",
          "seconds", "message"]


NUMERIC = {"gamma", "lambda", "mu", "kappa", "zeta", "gamma_lambda", "dt_est", "dt_lin", "dt_c", "dt_hi", "ratio_est",
           "ratio_lin", "T"}


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(20, 4.8))
    ax = axes[0]
    gl = np.array(sorted({r["gamma_lambda"] for r in rows if r["sweep"] == "gamma_lambda"}))
    if len(gl):
        xs = np.geomspace(gl.min() * 0.8, gl.max() * 1.25, 50)
        ax.plot(xs, 1 / (8 * xs), "k--", lw=1, label="1/(8γλ) (MODEL.md §6)")
        ax.plot(xs, 1.5 / (8 * xs), "k:", lw=1, label="1.5/(8γλ) (9pt checkerboard)")
    markers = {"lone": "o", "tissue": "s"}
    colours = {("heun", "5pt"): "C0", ("euler", "5pt"): "C1", ("heun", "9pt"): "C2", ("euler", "9pt"): "C3",
               ("rkl2", "5pt"): "C4"}
    for (scene, integ, st) in sorted({(r["scene"], r["integrator"], r["stencil"]) for r in rows if r["sweep"] == "gamma_lambda"}):
        for lam, ls in ((2.0, "-"), (4.0, "-.")):
            sel = sorted((r for r in rows if r["sweep"] == "gamma_lambda" and r["scene"] == scene and r["integrator"] == integ
                          and r["stencil"] == st and r["lambda"] == lam and np.isfinite(r["dt_c"])), key=lambda r: r["gamma_lambda"])
            if sel:
                ax.plot([r["gamma_lambda"] for r in sel], [r["dt_c"] for r in sel], ls, marker=markers[scene],
                        color=colours[(integ, st)], ms=5, lw=1,
                        label=f"{integ} {st} {scene} λ={lam:g}")
    ax.set(xscale="log", yscale="log", xlabel="γλ", ylabel="largest stable Δt",
           title="Δt_c vs γλ (μ = 3; 10 at γ = 0.1); Euler ≈ Heun")
    ax.legend(fontsize=6, ncol=2)
    for ax, sweeps, key in ((axes[1], ("mu",), "mu"), (axes[2], ("kappa",), "kappa"),
                            (axes[3], ("zeta", "zeta_gamma0.01"), "zeta")):
        for sweep in sweeps:
            low = sweep == "zeta_gamma0.01"
            for (scene, integ, st) in sorted({(r["scene"], r["integrator"], r["stencil"]) for r in rows
                                              if r["sweep"] == sweep}):
                sel = sorted((r for r in rows if r["sweep"] == sweep and r["scene"] == scene and r["integrator"] == integ
                              and r["stencil"] == st and np.isfinite(r["dt_c"])), key=lambda r: r[key])
                if sel:
                    ax.plot([r[key] for r in sel], [r["dt_c"] for r in sel], "--" if low else "-",
                            marker=markers[scene], color=colours[(integ, st)],
                            label=f"{integ} {st} {scene}" + (", γ = 0.01" if low else ""))
        ax.axhline(1 / (8 * 0.05 * 4), color="k", ls="--", lw=1, label="1/(8γλ)")
        symbol = {"mu": "μ", "kappa": "κ", "zeta": "ζ"}[key]
        ax.set(xscale="linear" if key == "zeta" else "log", yscale="log", xlabel=symbol, ylabel="largest stable Δt",
               title=f"Δt_c vs {symbol} at γ = 0.05, λ = 4" if key != "zeta" else "Δt_c vs ζ, λ = 4, μ = 10: γ = 0.05, dashed 0.01")
        ax.legend(fontsize=7)
    from matplotlib.ticker import NullFormatter

    for ax in axes:
        ax.xaxis.set_minor_formatter(NullFormatter())
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=130)
    print(f"wrote {path}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="Heun/Euler 5pt on the lone cell, 4 (gamma, lambda) points")
    ap.add_argument("--dtype", default="float64", choices=["float32", "float64"])
    ap.add_argument("--T", type=float, default=100.0, help="simulated time of each run")
    ap.add_argument("--rtol", type=float, default=0.01, help="relative width of the final bracket")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--csv", default="docs/figures/stability_map.csv")
    ap.add_argument("--plot", default="docs/figures/stability_map.png")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--replot", action="store_true", help="only redraw the chart from an existing --csv")
    a = ap.parse_args(argv)
    if a.replot:
        with open(a.csv) as f:
            rows = [{k: (float(v) if k in NUMERIC else v) for k, v in r.items()} for r in csv.DictReader(f)]
        plot(rows, a.plot)
        return rows
    todo = jobs(a.quick, a.dtype, a.T, a.rtol)
    t0 = time.perf_counter()
    if a.workers > 1:
        with mp.get_context("spawn").Pool(a.workers) as pool:
            rows = pool.map(_job, todo, chunksize=1)
    else:
        rows = [_job(j) for j in todo]
    print(f"{len(rows)} limits in {time.perf_counter() - t0:.0f} s")
    os.makedirs(os.path.dirname(a.csv) or ".", exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in FIELDS})
    print(f"wrote {a.csv}")
    bad = [r for r in rows if r["monotone"] == "NO"]
    if bad:
        print(f"WARNING: {len(bad)} points are not monotone around dt_c (see the 'monotone' column)")
    if not a.no_plot:
        plot(rows, a.plot)
    return rows


if __name__ == "__main__":
    sys.exit(0 if main() is not None else 1)
