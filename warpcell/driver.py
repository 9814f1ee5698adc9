"""From a validated scene (``warpcell.scene``) to a running, checkpointed simulation, and back from a store.

The CLI is a thin shell over these functions; Python users call them too.
"""

from __future__ import annotations

import os
import signal
from typing import Any

from warpcell.checkpoint import load_checkpoint
from warpcell.errors import ParameterError, StoreError
from warpcell.output import Checkpointer, Progress, TrajectoryOutput, start_writer, trajectory_fields
from warpcell.simulation import Simulation
from warpcell.state import padded_patches
from warpcell.trajectory import TrajectoryWriter, open_trajectory


def params_from_scene(scene: dict) -> dict[str, Any]:
    """The flat parameter mapping of ``Simulation.from_fields``/``seeded`` for a scene."""
    numerics = scene["numerics"]
    cells = scene["cells"]
    return {**scene["model"], **numerics, "patch": cells["patch"], "patch_max": cells.get("patch_max", 0),
            "check_every": scene["output"]["check_every"], **scene["checks"]}


def steps_of(scene: dict, time_units: float, what: str) -> int:
    """A time interval of the scene as a whole number of steps (at least 1 for output intervals)."""
    dt = scene["numerics"]["dt"]
    n = round(time_units / dt)
    if abs(n * dt - time_units) > 1e-9 * max(1.0, time_units):
        raise ParameterError(f"{what} = {time_units:g} is not a whole number of steps of dt = {dt:g}; choose a multiple of dt")
    return n


def frames_in_run(scene: dict) -> int:
    """The frames a new run of the scene stores: at t = 0 and every ``output.frame_every`` up to ``run.t_run``."""
    every = steps_of(scene, scene["output"]["frame_every"], "output.frame_every")
    return steps_of(scene, scene["run"]["t_run"], "run.t_run") // every + 1


def build_simulation(scene: dict, device: str | None = None) -> Simulation:
    """Seed the scene's cells and relax them passively for ``t_relax``; the clock then starts at 0."""
    cells = scene["cells"]
    sim = Simulation.seeded(cells["N"], scene["lattice"]["Lx"], scene["lattice"]["Ly"], params_from_scene(scene),
                            init=cells["init"], seed=scene["run"]["seed"], random_angles=cells["random_angles"],
                            device=device or scene["run"]["device"])
    sim.relax(scene["run"]["t_relax"])
    return sim


def attach_outputs(sim: Simulation, scene: dict, frames: TrajectoryOutput, store: str, progress: bool) -> None:
    sim.add_callback(frames, steps_of(scene, scene["output"]["frame_every"], "output.frame_every"))
    sim.add_callback(Checkpointer(os.path.join(store, "checkpoints"), scene, follows=frames.path),
                     steps_of(scene, scene["output"]["checkpoint_every"], "output.checkpoint_every"))
    if progress:
        total, every = steps_of(scene, scene["run"]["t_run"], "run.t_run"), scene["output"]["check_every"]
        # ~500 updates a run: a callback drains the GPU's queue of steps (Simulation._advance)
        sim.add_callback(Progress(total), max(every, total // 500 // every * every))


def start(scene: dict, store: str, *, device: str | None = None, overwrite: bool = False, progress: bool = False) -> Simulation:
    """A new run: relaxed cells, frame 0 and checkpoint 0 written to ``store``, callbacks attached."""
    n_frames = frames_in_run(scene)
    if os.path.exists(store) and (not os.path.isdir(store) or os.listdir(store)) and not overwrite:
        raise StoreError(f"{store}: exists; use 'warpcell resume {store}' to continue it, or --overwrite to replace it")
    start_writer()  # its processes start up while the cells are seeded and relaxed
    sim = build_simulation(scene, device)
    # the writer's child creates the store (this process never imports zarr) and stores frame 0
    frames = TrajectoryOutput.create(store, sim.state.Lx, sim.state.Ly, sim.n_cells, {"scene": scene},
                                     dtype=scene["numerics"]["precision"], fields=trajectory_fields(scene),
                                     overwrite=overwrite, frames=n_frames)  # no resize while it runs
    first = Checkpointer(os.path.join(store, "checkpoints"), scene, follows=store)
    frames(sim)
    first(sim)  # stored after frame 0, on the other lane
    frames.wait()  # a store that cannot be made or written fails here, with its own error
    first.flush()  # a run killed from here on resumes
    attach_outputs(sim, scene, frames, store, progress)
    return sim


def resume(store: str, *, device: str | None = None, fallback: bool = False, progress: bool = False,
           patch: int | None = None) -> tuple[Simulation, dict]:
    """Continue a run from its last good checkpoint: frames after it are dropped and recomputed. ``patch``: go on
    with wider patches (``widened``), e.g. after a cell reached its patch edge; the later checkpoints record them."""
    open_trajectory(store)  # a foreign or broken store fails here, before anything is touched
    start_writer()
    arrays, meta = load_checkpoint(os.path.join(store, "checkpoints"), fallback=fallback)
    scene = meta.get("scene")
    if not isinstance(scene, dict) or not {"phi", "origin", "theta"} <= set(arrays):
        raise StoreError(f"{store}: the checkpoint is not a warpcell simulation checkpoint")
    if patch is not None:
        scene, arrays = widened(scene, arrays, patch)
    from warpcell.parameters import from_mapping

    model, numerics = from_mapping(params_from_scene(scene))
    sim = Simulation.from_patches(arrays["phi"], arrays["origin"], arrays["theta"], model, numerics,
                                  scene["lattice"]["Lx"], scene["lattice"]["Ly"],
                                  device=_device(device or scene["run"]["device"]), step=meta["step"], time=meta["time"])
    frames = TrajectoryOutput(TrajectoryWriter.open(store, truncate_after_step=meta["step"]))
    attach_outputs(sim, scene, frames, store, progress)
    return sim, scene


def widened(scene: dict, arrays: dict, patch: int) -> tuple[dict, dict]:
    """A checkpoint's scene and arrays with every cell's patch padded to ``patch`` nodes a side around the old one
    (``padded_patches``)."""
    P = arrays["phi"].shape[1]
    if patch == P:
        return scene, arrays
    if not (isinstance(patch, int) and patch > P and patch % 2 == 1):
        raise ParameterError(f"patch = {patch!r} is not allowed: a resumed run's {P}x{P} patches can only widen, "
                             f"to an odd side larger than {P}")
    lattice = scene["lattice"]
    phi, origin = padded_patches(arrays["phi"], arrays["origin"], patch, lattice["Lx"], lattice["Ly"])
    return {**scene, "cells": {**scene["cells"], "patch": patch}}, {**arrays, "phi": phi, "origin": origin}


def _device(name):
    from warpcell.device import resolve_device

    return resolve_device(name)


def run_to_end(sim: Simulation, scene: dict) -> bool:
    """Run until ``t_run``; SIGINT/SIGTERM stop at the next check boundary with a checkpoint.
    Returns True if the run completed, False if it was interrupted (and checkpointed)."""
    total = steps_of(scene, scene["run"]["t_run"], "run.t_run")
    stop = {"flag": False}

    def handler(signum, frame):
        stop["flag"] = True

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        done = sim.run(max(0, total - sim.step_count), stop=lambda: stop["flag"])
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if not done:
        write_checkpoints(sim)
    return done


def write_checkpoints(sim: Simulation) -> None:
    """Checkpoint now, through every checkpointing callback of ``sim`` (one per store), and wait for it."""
    for _, callback in sim.callbacks:
        if getattr(callback, "checkpoints", False):
            callback(sim)
    sim.flush_outputs()
