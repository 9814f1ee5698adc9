"""The ``warpcell`` command: run, resume, sweep, info, scenes, analyze, plot.

Exit codes: 0 done; 2 bad input (scene, parameter, store) with a one-line message; 3 blow-up
(stability error; the last good frame and checkpoint are kept); 130 interrupted (checkpoint written).
"""

from __future__ import annotations

import argparse
import os
import sys

EXIT_INPUT, EXIT_BLOWUP, EXIT_INTERRUPTED = 2, 3, 130


def _scene_from_arg(arg: str) -> dict:
    from warpcell import scene as scenes

    if not os.path.exists(arg) and arg in scenes.list_presets():
        return scenes.load_preset(arg)
    return scenes.load_scene(arg)


def cmd_run(args) -> int:
    from warpcell import driver
    from warpcell.scene import apply_overrides

    scene = apply_overrides(_scene_from_arg(args.scene), args.set or [])
    if "sweep" in scene:
        from warpcell.errors import SceneError

        raise SceneError(f"{args.scene}: has a [sweep] section; run it with 'warpcell sweep {args.scene}'")
    store = args.out or os.path.splitext(os.path.basename(args.scene.rstrip("/")))[0] + ".zarr"
    sim = driver.start(scene, store, device=args.device, overwrite=args.overwrite, progress=not args.quiet)
    print(f"warpcell: {sim.n_cells} cells on {sim.state.Lx}x{sim.state.Ly}, patch {sim.state.patch}, "
          f"{sim.numerics.precision} on {sim.device}; writing {store}", flush=True)
    return _finish(driver.run_to_end(sim, scene), sim, store)


def cmd_resume(args) -> int:
    from warpcell import driver

    sim, scene = driver.resume(args.store, device=args.device, fallback=args.fallback, progress=not args.quiet,
                               patch=args.patch)
    print(f"warpcell: resuming {args.store} at step {sim.step_count} (t = {sim.time:g}) on {sim.device}, "
          f"patch {sim.state.patch}", flush=True)
    return _finish(driver.run_to_end(sim, scene), sim, args.store)


def cmd_sweep(args) -> int:
    from warpcell.scene import apply_overrides
    from warpcell.sweep import run_sweep

    if args.workers is not None and args.scheduler is not None:
        from warpcell.errors import WarpcellError

        raise WarpcellError("--workers starts a local cluster and --scheduler connects to one: give one of them")
    if args.workers is not None and args.workers < 1:
        from warpcell.errors import WarpcellError

        raise WarpcellError(f"--workers {args.workers}: expected an integer >= 1")
    scene = apply_overrides(_scene_from_arg(args.scene), args.set or [])
    out = args.out or os.path.splitext(os.path.basename(args.scene.rstrip("/")))[0] + ".sweep"
    log = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
    try:
        m = run_sweep(scene, out, device=args.device, workers=args.workers, scheduler=args.scheduler,
                      max_batch=args.batch, log=log, source=os.path.basename(args.scene))
    except KeyboardInterrupt:
        m = {"interrupted": True, "runs": []}
    counts = {}
    for r in m["runs"]:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    if m["interrupted"]:
        print(f"warpcell: sweep interrupted; run the same command again to continue ({out}/sweep.json)", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"warpcell: sweep {out}: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())))
    if counts.get("blowup"):
        return EXIT_BLOWUP
    return EXIT_INPUT if any(k not in ("done", "blowup") for k in counts) else 0


def _finish(done: bool, sim, store: str) -> int:
    if done:
        print(f"warpcell: done at t = {sim.time:g} (step {sim.step_count}, patch {sim.patch}); trajectory in {store}")
        return 0
    print(f"warpcell: interrupted at t = {sim.time:g} (step {sim.step_count}); checkpoint written; "
          f"continue with: warpcell resume {store}", file=sys.stderr)
    return EXIT_INTERRUPTED


def cmd_info(args) -> int:
    from warpcell.checkpoint import list_checkpoints
    from warpcell.trajectory import open_trajectory

    traj = open_trajectory(args.store)
    s = traj.scene or {}
    print(f"store      {args.store}  (warpcell {traj.attrs.get('warpcell_version')}, format {traj.attrs.get('format_version')})")
    if s:
        print(f"scene      {s['cells']['N']} cells on {s['lattice']['Lx']}x{s['lattice']['Ly']}, "
              f"zeta = {s['model']['zeta']:g}, gamma = {s['model']['gamma']:g}, dt = {s['numerics']['dt']:g}, "
              f"{s['numerics']['integrator']}, {s['numerics']['precision']}, t_run = {s['run']['t_run']:g}")
    times = traj.time
    span = f"t = {times[0]:g} .. {times[-1]:g}" if len(times) else "none"
    print(f"frames     {traj.n_frames} complete ({span})")
    ckpts = list_checkpoints(os.path.join(args.store, "checkpoints")) if os.path.isdir(os.path.join(args.store, "checkpoints")) else []
    print(f"checkpoints {', '.join(ckpts) if ckpts else 'none'}")
    return 0


def cmd_scenes(args) -> int:
    from warpcell.scene import list_presets, load_preset

    for name in list_presets():
        s = load_preset(name)
        print(f"{name:10s} {s['cells']['N']:5d} cells on {s['lattice']['Lx']}x{s['lattice']['Ly']}, "
              f"zeta = {s['model']['zeta']:+g}, t_run = {s['run']['t_run']:g}")
    return 0


def cmd_analyze(args) -> int:
    from warpcell.analysis.report import analyze_store, default_out

    out = args.out or default_out(args.store)
    r = analyze_store(args.store, out=out, width=args.width)
    n = len(r["time"])
    cols = [("time", "t", 9), ("step", "step", 9), ("n_plus", "+1/2", 5), ("n_minus", "-1/2", 5),
            ("bend", "bend", 9), ("splay", "splay", 9), ("v_rms", "v_rms", 9), ("div_abs", "|div v|", 9),
            ("vorticity_length", "l_omega", 8), ("empty_fraction", "empty", 7), ("area_ratio", "A/A0", 6)]

    def fmt(v, w):
        return f"{v:>{w}d}" if isinstance(v, int) else f"{v:>{w}.4g}"

    print("  ".join(f"{h:>{w}}" for _, h, w in cols))
    rows = range(n) if n <= 12 else sorted({round(j * (n - 1) / 11) for j in range(12)})
    for i in rows:
        print("  ".join(fmt(r[k][i].item(), w) for k, _, w in cols))
    shown = f" ({len(rows)} of {n} frames shown)" if len(rows) < n else ""
    print(f"warpcell: {n} frames analysed (width {args.width}){shown}; wrote {out}")
    return 0


def cmd_plot(args) -> int:
    from warpcell.analysis.report import plot_store

    out = args.out or os.path.normpath(args.store).rstrip(os.sep) + ".plots"
    for path in plot_store(args.store, out, frame=args.frame, movie=args.movie, width=args.width):
        print(path)
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="warpcell", description="Multi-phase-field simulation of cell monolayers on Warp.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scene (a TOML file or a preset name) into a Zarr store")
    r.add_argument("scene")
    r.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE", help="override a scene value (repeatable)")
    r.add_argument("--device", default=None, help="auto, cpu, cuda or cuda:N (default: the scene's run.device)")
    r.add_argument("--out", default=None, help="the Zarr store to write (default: SCENE.zarr)")
    r.add_argument("--overwrite", action="store_true", help="replace an existing store")
    r.add_argument("--quiet", action="store_true", help="no progress line")
    r.set_defaults(func=cmd_run)
    s = sub.add_parser("resume", help="continue a run from its last good checkpoint")
    s.add_argument("store")
    s.add_argument("--device", default=None)
    s.add_argument("--fallback", action="store_true", help="if the latest checkpoint is broken, use the newest good one")
    s.add_argument("--patch", type=int, default=None,
                   help="go on with wider patches (odd, larger than the run's): after a cell reached its patch edge")
    s.add_argument("--quiet", action="store_true")
    s.set_defaults(func=cmd_resume)
    w = sub.add_parser("sweep", help="run every run of a scene's [sweep] into DIR/<run id>.zarr (resumable)")
    w.add_argument("scene")
    w.add_argument("--out", default=None, help="directory for the stores and sweep.json (default: SCENE.sweep)")
    w.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                   help="override a scene value (repeatable), also sweep.replicas=N or sweep.model.zeta=[...]")
    w.add_argument("--device", default=None,
                   help="auto, cpu, cuda or cuda:N; with Dask, cuda/auto put worker i on GPU i mod #GPUs")
    w.add_argument("--workers", type=int, default=None, help="run on a new local Dask cluster of N worker processes")
    w.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on an existing Dask cluster (tcp://host:8786)")
    w.add_argument("--batch", type=int, default=1, metavar="N",
                   help="at most N runs per task (packed to fit the device memory; default 1)")
    w.add_argument("--quiet", action="store_true", help="no per-run lines")
    w.set_defaults(func=cmd_sweep)
    i = sub.add_parser("info", help="describe a trajectory store")
    i.add_argument("store")
    i.set_defaults(func=cmd_info)
    sub.add_parser("scenes", help="list the shipped scene presets").set_defaults(func=cmd_scenes)
    a = sub.add_parser("analyze", help="per-frame observables of a trajectory into STORE.analysis.zarr")
    a.add_argument("store")
    a.add_argument("--out", default=None, help="the analysis store to write (default: STORE.analysis.zarr)")
    a.add_argument("--width", type=int, default=24, help="coarse-graining width in nodes (default 24, the paper's)")
    a.set_defaults(func=cmd_analyze)
    pl = sub.add_parser("plot", help="PNG snapshots of one frame (and a movie of all frames)")
    pl.add_argument("store")
    pl.add_argument("--out", default=None, help="directory for the images (default: STORE.plots)")
    pl.add_argument("--frame", type=int, default=-1, help="frame index, negative from the end (default -1, the last)")
    pl.add_argument("--movie", action="store_true", help="also a movie over all frames (MP4 with ffmpeg, else GIF)")
    pl.add_argument("--width", type=int, default=24, help="coarse-graining width for the director and defects")
    pl.set_defaults(func=cmd_plot)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    import warp as wp

    wp.config.log_level = 30  # warnings only
    from warpcell.errors import StabilityError, WarpcellError

    try:
        return args.func(args)
    except StabilityError as e:
        print(f"warpcell: {e}", file=sys.stderr)
        return EXIT_BLOWUP
    except WarpcellError as e:
        print(f"warpcell: {e}", file=sys.stderr)
        return EXIT_INPUT
    except OSError as e:  # a store that cannot be made or written (a path, permissions, a full disk)
        print(f"warpcell: {e}", file=sys.stderr)
        return EXIT_INPUT


def entry() -> None:
    """The command as a process: ``main``, then its writer child closed (every frame and checkpoint stored) and the
    process ended without the interpreter's teardown, as the writer child ends. That teardown took 0.12 s of a 2.2 s
    bend run on the 2-core CPU; a CUDA run's exit took 0.25-0.5 s on the H100 hosts, about half of it the teardown
    (docs/BENCHMARKS.md, sessions 7 and 22). An exception still ends the process the usual way, with its traceback."""
    code = main()
    output = sys.modules.get("warpcell.output")  # imported by every command that writes a trajectory
    if output is not None:
        output.close_writer()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    entry()
