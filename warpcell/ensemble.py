"""Batched replicas with a store each: the batch steps in the same kernel launches, and every
replica writes its own frames and checkpoints, identical to the same run alone (bit for bit on
the CPU, ``tests/test_batch.py``). A replica's store is an ordinary run store: ``warpcell resume``
continues it alone."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from warpcell.errors import ParameterError
from warpcell.output import Checkpointer, TrajectoryOutput, start_writer, trajectory_fields
from warpcell.transfer import Deferred

if TYPE_CHECKING:
    from warpcell.simulation import Simulation


class ReplicaView:
    """Replica b of a batched simulation, seen as a Simulation by the output callbacks (what they read of
    one: the clock, the numerics, the model and patch and ``request_output`` / ``request_checkpoint``)."""

    def __init__(self, batch: Simulation, b: int):
        self.batch, self.b = batch, b
        start = sum(batch.replica_sizes[:b])
        self.cells = slice(start, start + batch.replica_sizes[b])
        Ly = batch.state.Ly
        self.rows = slice(b * Ly, (b + 1) * Ly)

    numerics = property(lambda self: self.batch.numerics)
    model = property(lambda self: self.batch.replica_models[self.b])
    patch = property(lambda self: self.batch.patch)
    time = property(lambda self: self.batch.time)
    step_count = property(lambda self: self.batch.step_count)

    def request_output(self) -> Deferred:
        """This replica's slice of the batch's output (``Simulation.request_output``)."""
        whole = self.batch.request_output()
        return whole.then(lambda out: {"fields": {k: v[self.rows] for k, v in out["fields"].items()},
                                       "cells": {k: v[self.cells] for k, v in out["cells"].items()}},
                          whole.nbytes // len(self.batch.replica_sizes))

    def request_checkpoint(self) -> Deferred:
        def own(batch_arrays):
            arrays = {k: v[self.cells] for k, v in batch_arrays.items()}
            arrays["origin"] = arrays["origin"].copy()
            arrays["origin"][:, 2] = 0  # as if alone
            return arrays

        whole = self.batch.request_checkpoint()
        return whole.then(own, whole.nbytes // len(self.batch.replica_sizes))


class EachReplica:
    """Applies one per-replica callback to every replica of the batch."""

    def __init__(self, callbacks, views):
        self.callbacks, self.views = callbacks, views
        self.checkpoints = all(getattr(c, "checkpoints", False) for c in callbacks)

    def __call__(self, batch) -> None:
        for callback, view in zip(self.callbacks, self.views):
            callback(view)

    def flush(self) -> None:
        for callback in self.callbacks:
            if hasattr(callback, "flush"):
                callback.flush()

    def wait(self) -> None:
        for callback in self.callbacks:
            callback.wait()


OWN = ("zeta", "K", "J", "gamma")  # coefficients a replica may have of its own (``Simulation.batch``)


def batch_key(scene: dict) -> dict:
    """What the runs of one batch must share: the scene without its seed, device and sweep, with zeta, K, J and
    gamma reduced to whether they are zero (replicas may differ in their values, not in the kernels they need)."""
    key = {sec: v for sec, v in scene.items() if sec not in ("sweep",)}
    key["run"] = {k: v for k, v in scene["run"].items() if k not in ("seed", "device")}
    key["model"] = {k: (v != 0 if k in OWN else v) for k, v in scene["model"].items()}
    return key


def start_batch(scenes: list[dict], stores: list[str], *, device: str | None = None) -> Simulation:
    """New runs that differ only in their seed and in zeta, K, J, gamma (``batch_key``), relaxed and stepped
    as one batch; each writes frame 0 and checkpoint 0 into its own store, then its frames and checkpoints
    on the scene's intervals."""
    from warpcell.driver import frames_in_run, params_from_scene, steps_of
    from warpcell.simulation import Simulation

    first = scenes[0]
    if any(batch_key(s) != batch_key(first) for s in scenes[1:]):
        raise ParameterError("a batch holds replicas of one scene: only run.seed and model.zeta, K, J, gamma (zero in "
                             "all or in none) may differ")
    for store in stores:
        if os.path.exists(store) and (not os.path.isdir(store) or os.listdir(store)):
            raise ParameterError(f"{store}: exists; a batch starts new runs only")
    cells, lattice = first["cells"], first["lattice"]
    start_writer()  # its processes start up while the cells are seeded and relaxed
    sims = [Simulation.seeded(cells["N"], lattice["Lx"], lattice["Ly"], params_from_scene(s), init=cells["init"],
                              seed=s["run"]["seed"], random_angles=cells["random_angles"],
                              device=device or first["run"]["device"]) for s in scenes]
    batch = Simulation.batch(sims)
    batch.relax(first["run"]["t_relax"])
    views = [ReplicaView(batch, b) for b in range(len(scenes))]
    # the writer's child creates the stores (this process never imports zarr)
    frames = EachReplica([TrajectoryOutput.create(store, lattice["Lx"], lattice["Ly"], cells["N"], {"scene": s},
                                                  dtype=s["numerics"]["precision"], fields=trajectory_fields(s),
                                                  frames=frames_in_run(s))
                          for s, store in zip(scenes, stores)],
                         views)
    checkpoints = EachReplica([Checkpointer(os.path.join(store, "checkpoints"), s, follows=store)
                               for s, store in zip(scenes, stores)], views)
    frames(batch)
    checkpoints(batch)  # after frame 0 of every store: the writer stores requests in order
    frames.wait()  # a store that cannot be made or written fails here, with its own error
    checkpoints.flush()
    batch.add_callback(frames, steps_of(first, first["output"]["frame_every"], "output.frame_every"))
    batch.add_callback(checkpoints, steps_of(first, first["output"]["checkpoint_every"], "output.checkpoint_every"))
    return batch
