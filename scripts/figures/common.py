"""Shared machinery of the figure scripts (scripts/figures/fig*.py).

Each figure script describes a sweep as a list of run configurations (one per parameter point
and replica), a *sampler* that turns the live simulation into a few numbers every
``sample_every`` time units, and a reducer that writes the CSV and the PNG. Nothing big is
stored: observables are computed on the fly from ``sim.tissue_fields()`` and
``sim.cell_series()``.

Sizes (``--size``):
  tiny   48 x 48, 12 cells, 20 + 20 time units: for the tests only (seconds).
  small  64 x 64, 23 cells (packing 1.126 as in the paper), a few hundred time units: a
         smoke-scale run that finishes in minutes on 2 CPU cores.
  paper  400 x 400, 896 cells, relaxed 200, run 15 000 time units, 5 replicas: the paper's
         scene; meant for a GPU (--device cuda). Its patch is the paper preset's (49): over 15 000
         time units the automatic 41 loses runs to cells that stretch to its edge (docs/VALIDATION.md).

Parameters: the paper's list with the departures of the shipped presets (MODEL.md §7): R = 8, lambda
= 4, mu = 10 (``--mu``; the presets' mu = 3 lets cells dissolve within a few hundred time units at
|zeta| = 0.02 on the small lattice, and cannot hold gamma = 0.1; MODEL.md §7: mu = 10 holds them),
kappa = 0.2, xi = 1, K = 2e-5, dt = 0.2 (``--dt``), Heun, float32. J = 4e-3 x ``--j-factor``: factor
1 (default) is the paper's printed J in MODEL.md §2's units; factor 5 is what the code behind the
paper effectively used (MODEL.md §9: its J term lacks the dt factor).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import inspect
import json
import math
import pickle
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import warp as wp  # noqa: E402

from warpcell.parameters import from_mapping  # noqa: E402
from warpcell.scene import load_preset  # noqa: E402

wp.config.log_level = 30  # no module-load chatter

BASE_MODEL = {"R": 8.0, "lambda": 4.0, "gamma": 0.05, "mu": 3.0, "kappa": 0.2, "xi": 1.0,
              "zeta": 0.0, "K": 2e-5, "J": 4e-3}  # mu from --mu
J_PAPER = 4e-3

# patch 0: sized from R and lambda (41); the short runs of tiny and small keep it and never grow it (patch_max 0);
# the paper size takes the preset's patch and lets it grow as the preset does
PAPER_CELLS = load_preset("paper")["cells"]
SIZES = {
    "tiny": dict(L=48, N=12, t_relax=20.0, t_run=20.0, sample_every=5.0, replicas=1, width=8, patch=0, patch_max=0),
    "small": dict(L=64, N=23, t_relax=100.0, t_run=300.0, sample_every=10.0, replicas=2, width=12, patch=0,
                  patch_max=0),
    "paper": dict(L=400, N=896, t_relax=200.0, t_run=15000.0, sample_every=50.0, replicas=5, width=24,
                  patch=PAPER_CELLS["patch"], patch_max=PAPER_CELLS["patch_max"]),
}


def parser(description: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--size", choices=sorted(SIZES), default="small")
    p.add_argument("--device", default="cpu", help="warp device: cpu, cuda, cuda:0 ... (default cpu)")
    p.add_argument("--replicas", type=int, default=None, help="replicas per parameter point (default by size)")
    p.add_argument("--out", default="figures_out", help="output directory for the PNG and CSV")
    p.add_argument("--t-run", type=float, default=None, help="active run length in time units (default by size)")
    p.add_argument("--t-relax", type=float, default=None, help="passive relaxation (default by size)")
    p.add_argument("--sample-every", type=float, default=None, help="time units between samples (default by size)")
    p.add_argument("--patch", type=int, default=None,
                   help="patch side, odd (default by size; 0: sized from R and lambda)")
    p.add_argument("--patch-max", type=int, default=None,
                   help="let the patches grow up to this odd side when a cell nears their edge (cells.patch_max; "
                        "0: they never grow; default by size: the paper preset's 65 at the paper size, else 0)")
    p.add_argument("--width", type=int, default=None,
                   help="coarse-graining width in nodes (paper 24; default 24/12/8 for paper/small/tiny)")
    p.add_argument("--j-factor", type=float, default=1.0,
                   help="J = 4e-3 x this (1: the paper's printed J; 5: the effective J of the code behind the paper)")
    p.add_argument("--mu", type=float, default=10.0, help="area stiffness mu (default 10; the presets use 3)")
    p.add_argument("--dt", type=float, default=0.2,
                   help="Heun time step (default 0.2; at gamma = 0.01 the active flow sets the limit, docs/FIGURES.md)")
    p.add_argument("--phi-max", type=float, default=None,
                   help="blow-up bound on phi (default MODEL.md's 1.5; the relaxation at gamma = 0.01 overshoots it, "
                        "docs/FIGURES.md)")
    p.add_argument("--jobs", type=int, default=1, help="runs in parallel (processes); 1 = in this process")
    p.add_argument("--runs-dir", default=None,
                   help="keep each finished run in this folder and reuse the ones already there, so that a sweep cut "
                        "short goes on where it stopped (default: keep nothing)")
    p.add_argument("--seed", type=int, default=1, help="seed of replica 0 (replica r uses seed + r)")
    p.add_argument("--lattice", type=int, default=None,
                   help="lattice side L (default by size); the cell count follows at the size's packing, "
                        "so a box-size check changes nothing else")
    return p


def floats(text: str) -> list[float]:
    """A comma-separated list of numbers, for the sweep options ('' for none)."""
    try:
        return [float(v) for v in text.split(",")] if text.strip() else []
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers, e.g. 1,2,4") from None


def add_sweep_options(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """--zetas and --gammas for the (gamma, +-zeta) sweeps of Figs 5-7, e.g. to leave out a gamma whose
    relaxation fails at a size; pass ``SWEEP_OPTIONS`` to ``settings``."""
    p.add_argument("--zetas", type=floats, default=None, help="|zeta| values, comma-separated (default by size)")
    p.add_argument("--gammas", type=floats, default=None, help="gamma values, comma-separated (default by size)")
    return p


SWEEP_OPTIONS = (("zetas", "zetas"), ("gammas", "gammas"))


def settings(args, overrides: dict | None = None, options: tuple = ()) -> dict:
    """The size's defaults, then the figure's per-size overrides, then the command line; ``options`` names the
    figure's own arguments that override a setting, as (setting, argument) pairs."""
    s = dict(SIZES[args.size])
    s.update((overrides or {}).get(args.size, {}))
    for key, attr in (("replicas", "replicas"), ("t_run", "t_run"), ("t_relax", "t_relax"),
                      ("sample_every", "sample_every"), ("width", "width"), ("patch", "patch"),
                      ("patch_max", "patch_max"), *options):
        v = getattr(args, attr)
        if v is not None:
            s[key] = v
    if args.lattice is not None:
        if args.lattice < 4 * BASE_MODEL["R"]:
            raise SystemExit(f"error: --lattice {args.lattice} is below 4R = {4 * BASE_MODEL['R']:g} nodes; "
                             "use a lattice that holds a few cells")
        s["N"] = round(s["N"] * (args.lattice / s["L"]) ** 2)
        s["L"] = args.lattice
    steps = s["sample_every"] / args.dt if args.dt > 0 else 0.0
    if steps < 1 or abs(steps - round(steps)) > 1e-6:
        raise SystemExit(f"error: --dt {args.dt:g} must be positive and divide the sampling interval "
                         f"{s['sample_every']:g} into whole steps; pick another --dt or --sample-every")
    model, numerics = from_mapping({**BASE_MODEL, "patch": s["patch"]})
    patch = numerics.patch_size(model)
    if s["patch_max"] and not (patch <= s["patch_max"] <= s["L"] and s["patch_max"] % 2):
        raise SystemExit(f"error: --patch-max {s['patch_max']} must be odd and lie between the patch ({patch}) and "
                         f"the lattice ({s['L']}); or give 0, for patches that never grow")
    s.update(dt=args.dt, mu=args.mu, phi_max=args.phi_max, size=args.size, device=args.device, j_factor=args.j_factor,
             seed=args.seed, jobs=args.jobs, out=args.out, runs_dir=args.runs_dir)
    return s


def make_config(s: dict, replica: int, **model) -> dict:
    """One run: lattice and timing from settings ``s``, model values on top of BASE_MODEL."""
    m = dict(BASE_MODEL)
    m["J"] = J_PAPER * s["j_factor"]
    m["mu"] = s["mu"]
    m.update(model)
    cfg = dict(L=s["L"], N=s["N"], t_relax=s["t_relax"], t_run=s["t_run"], sample_every=s["sample_every"],
               dt=s["dt"], width=s["width"], patch=s["patch"], phi_max=s["phi_max"], device=s["device"],
               seed=s["seed"] + replica, replica=replica, model=m)
    if s.get("patch_max"):  # only then: the runs kept without it keep their keys
        cfg["patch_max"] = s["patch_max"]
    return cfg


def sweep_configs(s: dict) -> list[dict]:
    """Every (γ, ±ζ, replica) run of settings ``s``: the sweep of Figs 5-7, in the order their tables list it."""
    return [make_config(s, r, zeta=sign * z, gamma=g)
            for g in s["gammas"] for z in s["zetas"] for sign in (+1, -1) for r in range(s["replicas"])]


def build(cfg: dict):
    """Seeded, relaxed simulation of one configuration (clock at 0)."""
    from warpcell import Simulation

    params = {**cfg["model"], "dt": cfg["dt"], "integrator": "heun", "stencil": "5pt", "precision": "float32",
              "check_every": 10, "patch": cfg["patch"], "patch_max": cfg.get("patch_max", 0)}
    if cfg.get("phi_max") is not None:
        params["phi_max"] = cfg["phi_max"]
    sim = Simulation.seeded(cfg["N"], cfg["L"], cfg["L"], params, seed=cfg["seed"], device=cfg["device"])
    sim.relax(cfg["t_relax"])
    return sim


def run_one(job):
    """Run one configuration, calling ``sampler(sim, fields, cells, cfg)`` at t = 0, every
    ``sample_every`` and at the end; returns dict(cfg, t, samples, status, wall).

    A blow-up (StabilityError) ends the run early; the samples before it are kept and
    ``status`` says where it stopped. A sample holding ``stop=True`` ends the run there (e.g.
    once the first defect pair is seen). ``final`` holds the last tissue fields and cell
    series (and the per-cell fields when ``cfg['keep_cells']``)."""
    cfg, sampler = job
    from warpcell.errors import StabilityError

    t0 = time.time()
    try:
        sim = build(cfg)
    except StabilityError as e:  # the passive relaxation itself failed: no sample to keep
        return dict(cfg=cfg, t=np.array([]), samples=[], status=f"failed in the relaxation: {str(e)[:120]}",
                    wall=time.time() - t0, final={})
    dt = sim.numerics.dt
    steps_per = max(1, round(cfg["sample_every"] / dt))
    total = round(cfg["t_run"] / dt)
    times, samples, status = [], [], "ok"
    patches = [(None, sim.numerics.patch_size(sim.model))]  # (t, side) at the start and at each sample that grew

    final = {}

    def note_growth():
        if sim.patch != patches[-1][1]:
            patches.append((sim.time, sim.patch))

    def take():
        note_growth()
        fields, cells = sim.tissue_fields(), sim.cell_series()
        samples.append(sampler(sim, fields, cells, cfg))
        times.append(float(sim.time))
        final.update(fields=fields, cells=cells)
        return bool(samples[-1].get("stop", False))

    stopped = take()
    done = 0
    while done < total and not stopped:
        n = min(steps_per, total - done)
        try:
            sim.step(n)
        except StabilityError as e:
            status = f"stopped at t={sim.time:.1f}: {str(e)[:120]}"
            break
        done += n
        stopped = take()
    note_growth()  # (in the steps that stopped the run)
    if len(patches) > 1:
        status += (f" (patches grew from {patches[0][1]}: " + ", ".join(f"to {p} by t = {t:g}" for t, p in patches[1:])
                   + ")")
    if cfg.get("keep_cells"):
        final["cell_fields"] = sim.cell_fields()
    return dict(cfg=cfg, t=np.array(times), samples=samples, status=status, wall=time.time() - t0, final=final)


def in_processes(fn, items: list, jobs: int = 1):
    """``fn`` over ``items``, in ``jobs`` spawned processes when > 1; yields the results in order as they come."""
    if jobs <= 1 or len(items) <= 1:
        yield from map(fn, items)
        return
    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        yield from pool.map(fn, items)


def run_sweep(configs, sampler, jobs: int = 1, log=print, runs_dir=None, served_by=None):
    """Run every configuration (in ``jobs`` processes when > 1), logging each as it comes in, so that a long
    sweep shows its progress; results in the same order. With ``runs_dir`` each run is kept there as it finishes
    (under a key of its configuration and sampler), and the runs already kept are read back instead of rerun.
    ``served_by(cfg)`` lists other configurations whose kept runs hold all that ``cfg``'s would (say, the same run
    with extra samples); one of them is read back, under ``cfg``, when ``cfg``'s own was not kept."""
    t0, out = time.time(), [None] * len(configs)
    paths = [None] * len(configs)
    if runs_dir is not None:
        Path(runs_dir).mkdir(parents=True, exist_ok=True)
        paths = [Path(runs_dir) / f"{_run_key(c, sampler)}.pkl" for c in configs]
        for i, (cfg, path) in enumerate(zip(configs, paths)):
            others = served_by(cfg) if served_by else []
            for kept in [path] + [Path(runs_dir) / f"{_run_key(c, sampler)}.pkl" for c in others]:
                if kept.exists():
                    try:
                        with open(kept, "rb") as f:
                            out[i] = dict(pickle.load(f), cfg=cfg)
                    except (pickle.UnpicklingError, EOFError, AttributeError, ValueError) as e:
                        log(f"[{i + 1}/{len(configs)}] {kept} is unreadable ({type(e).__name__}); not using it")
                        continue
                    _log_run(log, i, len(configs), out[i], t0, f"kept in {runs_dir}")
                    break
    todo = [i for i, r in enumerate(out) if r is None]
    for i, r in zip(todo, in_processes(_run_and_keep, [(configs[i], sampler, paths[i]) for i in todo], jobs)):
        out[i] = r
        _log_run(log, i, len(configs), r, t0)
    return out


def _run_key(cfg: dict, sampler) -> str:
    """The configuration and the sampler's file and name: figures that share settings keep apart runs."""
    target = sampler if inspect.isfunction(sampler) else type(sampler)
    name = f"{Path(inspect.getfile(target)).name}:{target.__qualname__}"
    return hashlib.sha256((json.dumps(cfg, sort_keys=True, default=str) + name).encode()).hexdigest()[:20]


def _run_and_keep(job):
    """``run_one``, then the result written to ``path`` (whole or not at all) when one is given."""
    from warpcell.chunk_files import replace_file

    cfg, sampler, path = job
    r = run_one((cfg, sampler))
    if path is not None:
        replace_file(str(path), pickle.dumps(r))
    return r


def started(results: list[dict]) -> list[dict]:
    """The results that hold samples: a run whose relaxation failed has none, and its log line says why."""
    return [r for r in results if r["samples"]]


def _log_run(log, i, n, r, t0, source=None):
    m = r["cfg"]["model"]
    t_end = f"{r['t'][-1]:.0f}" if len(r["t"]) else "-"
    timing = source or f"{r['wall']:.1f} s; {time.time() - t0:.0f} s total"
    log(f"[{i + 1}/{n}] zeta={m['zeta']:+.3g} gamma={m['gamma']:g} K={m['K']:g} J={m['J']:g} "
        f"seed={r['cfg']['seed']}: t_end={t_end} {r['status']} ({timing})")


def mean_std(values):
    v = np.asarray([x for x in values if np.isfinite(x)], float)
    if v.size == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std())


def write_csv(path, rows, header_comment: str | None = None):
    """Rows (dicts) to CSV; columns in first-seen order. Optional '# ...' comment lines first."""
    cols = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    with open(path, "w", newline="") as f:
        if header_comment:
            for line in header_comment.strip().splitlines():
                f.write(f"# {line}\n")
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return path


def print_rows(rows, skip=("status",)):
    """The summary rows on stdout, floats rounded to 4 places, without the keys in ``skip``."""
    for row in rows:
        print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items() if k not in skip})


def read_csv(path):
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    return list(csv.DictReader(lines))


def describe(s: dict) -> str:
    return (f"size={s['size']} lattice={s['L']}x{s['L']} N={s['N']} t_relax={s['t_relax']:g} t_run={s['t_run']:g} "
            f"sample_every={s['sample_every']:g} width={s['width']} patch={s['patch'] or 'auto'} "
            + (f"patch_max={s['patch_max']} " if s.get("patch_max") else "") +
            f"replicas={s['replicas']} "
            f"J={J_PAPER * s['j_factor']:g} (j_factor={s['j_factor']:g}) device={s['device']}; "
            f"mu={s['mu']:g} R=8 lambda=4 kappa=0.2 xi=1 K=2e-5 dt={s['dt']:g} heun float32"
            + (f" phi_max={s['phi_max']:g}" if s.get("phi_max") is not None else ""))


def wrapped(s: dict, width: int = 60) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(describe(s), width))


def outdir(s: dict) -> Path:
    p = Path(s["out"])
    p.mkdir(parents=True, exist_ok=True)
    return p


def figure(nrows, ncols, size=(4.0, 3.2)):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=(size[0] * ncols, size[1] * nrows), squeeze=False)
    return fig, axes


def save(fig, path, dpi=80):
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
