"""The simulation: a model, a state, a stepper, runtime checks and a list of callbacks.

``Simulation.step(n)`` advances the state (checking its health every ``check_every`` steps);
``Simulation.run(...)`` also calls the output writers and checkpointers registered as callbacks.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Callable, Mapping

import numpy as np

from warpcell import initial
from warpcell.device import resolve_device, resolve_dtype
from warpcell.errors import ParameterError
from warpcell.kernels import accumulators
from warpcell.monitor import diagnose_health
from warpcell.parameters import ModelParameters, Numerics, from_mapping
from warpcell.state import State, padded_patches
from warpcell.stepper import Stepper, compile_kernels
from warpcell.transfer import Deferred

TISSUE_FIELDS = ("phi_sum", "Qxx", "Qxy", "vx", "vy", "pressure", "sigma_xx", "sigma_xy", "sigma_yy")
CELL_SERIES = ("x", "y", "area", "theta", "vx", "vy", "Fx", "Fy", "tau", "omega")


def _precision(dtype, numerics: Numerics) -> str:
    """``dtype`` as 'float32'/'float64' (a string, a numpy or a Warp float type); None keeps the numerics'."""
    if dtype is None:
        return numerics.precision
    try:
        name = np.dtype(getattr(dtype, "__name__", dtype)).name
    except TypeError:
        name = str(dtype)
    if name not in ("float32", "float64"):
        raise ParameterError(f"dtype {dtype!r} is not allowed: use 'float32' or 'float64'")
    return name


def periodic_centres(phi: np.ndarray, Lx: int, Ly: int) -> np.ndarray:
    """Circular-mean centres (x, y) of full-lattice fields (N, Ly, Lx), weighted by phi."""
    ax = 2 * np.pi * np.arange(Lx) / Lx
    ay = 2 * np.pi * np.arange(Ly) / Ly
    wx, wy = phi.sum(axis=1), phi.sum(axis=2)  # (N, Lx), (N, Ly)
    cx = np.arctan2(wx @ np.sin(ax), wx @ np.cos(ax)) * Lx / (2 * np.pi)
    cy = np.arctan2(wy @ np.sin(ay), wy @ np.cos(ay)) * Ly / (2 * np.pi)
    return np.stack([cx % Lx, cy % Ly], axis=1)


#: a run with ``patch_max`` grows its patches once a cell's largest |phi| on its patch edge passes this fraction of
#: ``edge_max``: a quarter, so that a check read one interval late (on a GPU) still finds the edge below edge_max
#: while a fast cell doubles it every interval (``tests/test_patch_growth.py``)
GROW_AT = 0.25


class Simulation:
    """A monolayer of N cells on an Lx x Ly periodic lattice, advanced on one Warp device."""

    def __init__(self, model: ModelParameters, numerics: Numerics, state: State, device, scalar):
        grow, shorter = numerics.patch_max, min(state.Lx, state.Ly)
        if grow and not state.patch <= grow <= shorter:
            raise ParameterError(f"patch_max = {grow} is not allowed: it must lie between the patch ({state.patch}) "
                                 f"and the lattice's shorter side ({shorter}), or be 0")
        self.model, self.numerics, self.state = model, numerics, state
        self.device, self.scalar = device, scalar
        self.stepper = Stepper(model, numerics, state.n_cells, state.patch, state.Lx, state.Ly, scalar, device,
                               replicas=state.replicas)
        self.callbacks: list[tuple[int, Callable[["Simulation"], Any]]] = []
        self.replica_sizes = [state.n_cells]  # cells per replica (see ``batch``)
        self.replica_models = [model]  # their coefficients (zeta, K, J may differ between replicas)
        self._cache: dict[str, Any] = {}  # host copies of the current state's output (emptied by every step)
        self.checks_in_flight = int(device.is_cuda)  # health checks read one interval late: the GPU never waits

    # -- construction --------------------------------------------------------------------------
    @classmethod
    def from_patches(cls, phi, origin, theta, model, numerics, Lx, Ly, *, device=None, step=0, time=0.0, replicas=1):
        """Start from per-cell patches (N, P, P) with origins (N, 2) = (x0, y0), or placements (N, 3) =
        (x0, y0, row0) of ``replicas`` stacked lattices: the internal layout."""
        device = resolve_device(device) if not hasattr(device, "is_cpu") else device
        scalar, np_dtype = resolve_dtype(numerics.precision)
        phi = np.asarray(phi)
        N, P = phi.shape[0], phi.shape[1]
        _check_lattice(N, P, Lx, Ly)
        state = State.from_numpy(phi.astype(np_dtype), np.asarray(theta, dtype=np_dtype), origin, Lx, Ly,
                                 scalar=scalar, device=device, step=step, time=time, replicas=replicas)
        return cls(model, numerics, state, device, scalar)

    @classmethod
    def batch(cls, sims: list["Simulation"]) -> "Simulation":
        """Independent replicas stepped together in the same kernel launches, their lattices stacked along y.
        They share the lattice, patch, numerics, device, clock and every coefficient but zeta, K, J and gamma,
        which may differ where they are non-zero in all replicas or zero in all (the same kernels)."""
        first = sims[0]

        def shared(model):
            return replace(model, zeta=0.0, K=0.0, J=0.0, gamma=0.0)

        for s in sims[1:]:
            same = (shared(s.model) == shared(first.model) and s.model.terms() == first.model.terms()
                    and s.numerics == first.numerics and s.state.patch == first.state.patch
                    and (s.state.Lx, s.state.Ly) == (first.state.Lx, first.state.Ly) and s.state.step == first.state.step
                    and s.device == first.device)
            if not same or s.state.replicas != 1:
                raise ParameterError("replicas in a batch must share lattice, patch, numerics, device, step and every "
                                     "coefficient but zeta, K, J, gamma (zero in all or in none), and be unbatched")
        placements = []
        for b, s in enumerate(sims):
            o = s.state.origin.numpy().copy()
            o[:, 2] = b * first.state.Ly
            placements.append(o)
        sim = cls.from_patches(np.concatenate([s.state.phi.numpy() for s in sims]), np.concatenate(placements),
                               np.concatenate([s.state.theta.numpy() for s in sims]), first.model, first.numerics,
                               first.state.Lx, first.state.Ly, device=first.device, step=first.state.step,
                               time=first.state.time, replicas=len(sims))
        sim.replica_models = [s.model for s in sims]
        sim.replica_sizes = [s.n_cells for s in sims]
        sim.stepper.set_replica_models(sim.replica_models, sim.replica_sizes)
        return sim

    def unbatch(self) -> list["Simulation"]:
        """One Simulation per replica, continuing from the current state (copies, on the same device)."""
        phi, origin, theta = self.state.phi.numpy(), self.state.origin.numpy(), self.state.theta.numpy()
        out, start = [], 0
        for n, model in zip(self.replica_sizes, self.replica_models):
            o = origin[start:start + n].copy()
            o[:, 2] = 0
            out.append(Simulation.from_patches(phi[start:start + n], o, theta[start:start + n], model, self.numerics,
                                               self.state.Lx, self.state.Ly, device=self.device, step=self.state.step,
                                               time=self.state.time))
            start += n
        return out

    @classmethod
    def from_fields(cls, phi, theta, params: Mapping[str, Any], *, device=None, dtype=None) -> "Simulation":
        """Start from per-cell fields on the full lattice, shape (N, Ly, Lx) (e.g. segmented microscopy),
        and angles theta (N,).  ``params``: config names of MODEL.md §1 plus ``dt``, ``integrator``, ..."""
        model, numerics = from_mapping(params)
        numerics = Numerics(**{**numerics.__dict__, "precision": _precision(dtype, numerics)})
        phi = np.asarray(phi, dtype=np.float64)
        theta = np.asarray(theta, dtype=np.float64).reshape(-1)
        if phi.ndim != 3 or phi.shape[0] < 1:
            raise ParameterError(f"phi must have shape (N, Ly, Lx) with N >= 1, got {phi.shape}")
        N, Ly, Lx = phi.shape
        if theta.shape != (N,):
            raise ParameterError(f"theta must have shape ({N},) to match phi, got {theta.shape}")
        if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(theta))):
            raise ParameterError("phi and theta must be finite")
        P = numerics.patch_size(model)
        _check_lattice(N, P, Lx, Ly)
        half = P // 2
        node = np.floor(periodic_centres(phi, Lx, Ly) + 0.5).astype(np.int64)
        origin = np.stack([(node[:, 0] - half) % Lx, (node[:, 1] - half) % Ly], axis=1)
        patches = np.empty((N, P, P))
        for i, (x0, y0) in enumerate(origin):
            rows, cols = (y0 + np.arange(P)) % Ly, (x0 + np.arange(P)) % Lx
            patches[i] = phi[i][np.ix_(rows, cols)]
            outside = phi[i].copy()
            outside[np.ix_(rows, cols)] = 0.0
            if np.max(np.abs(outside)) > numerics.edge_max:
                raise ParameterError(
                    f"cell {i} does not fit in its {P}x{P} patch (max |phi| outside = {np.max(np.abs(outside)):.3g}); "
                    f"set a larger odd 'patch'"
                )
        return cls.from_patches(patches, origin, theta, model, numerics, Lx, Ly, device=device)

    @classmethod
    def seeded(cls, N: int, Lx: int, Ly: int, params: Mapping[str, Any], *, init: str = "random", seed: int = 1,
               random_angles: bool = False, device=None, dtype=None) -> "Simulation":
        """Sharp discs of radius max(R/2, 4) placed at random (or on a triangular lattice), directors along x
        unless ``random_angles`` (MODEL.md §7).  Call ``relax`` next."""
        model, numerics = from_mapping(params)
        numerics = Numerics(**{**numerics.__dict__, "precision": _precision(dtype, numerics)})
        if not (isinstance(N, int) and N >= 1):
            raise ParameterError(f"N = {N!r} is not allowed: it must be an integer >= 1")
        P = numerics.patch_size(model)
        _check_lattice(N, P, Lx, Ly)
        r0 = initial.initial_radius(model.R)
        if N * math.pi * r0 * r0 > Lx * Ly:
            raise ParameterError(f"{N} cells of starting radius {r0:g} do not fit on a {Lx}x{Ly} lattice; use fewer cells or a larger lattice")
        if init == "random":
            centres = initial.random_centres(N, Lx, Ly, seed)
        elif init == "triangular":
            centres = initial.triangular_centres(N, Lx, Ly)
        else:
            raise ParameterError(f"init = {init!r} is not allowed: use 'random' or 'triangular'")
        phi, origin = initial.disc_patches(centres, r0, P, Lx, Ly)
        rng = np.random.default_rng([seed, 1])
        theta = rng.uniform(-np.pi / 2, np.pi / 2, N) if random_angles else np.zeros(N)
        return cls.from_patches(phi, origin, theta, model, numerics, Lx, Ly, device=device)

    def relax(self, t_relax: float) -> None:
        """Passive relaxation (zeta = K = J = 0) for t_relax time units with the same integrator; the clock
        then restarts at 0 (the paper counts its run after the relaxation)."""
        steps = round(t_relax / self.numerics.dt)
        if steps <= 0:
            return
        self._advance(steps, passive=True)  # (empties the cache)
        self.state.step, self.state.time = 0, 0.0

    def _passive_stepper(self) -> Stepper:
        """A stepper of the passive model (``relax``), on this simulation's workspace."""
        passive = Stepper(self.model.passive(), self.numerics, self.state.n_cells, self.state.patch,
                          self.state.Lx, self.state.Ly, self.scalar, self.device, workspace=self.stepper.ws,
                          replicas=self.state.replicas)
        passive.set_replica_models([m.passive() for m in self.replica_models], self.replica_sizes)
        return passive

    def _compile(self, first: Stepper) -> None:
        """Compile (or load) at once every kernel ``first`` launches and then the active stepper's, output
        included: on a GPU one after another as first launched, they would take seconds each."""
        kernels = first.kernels_launched(output=first is self.stepper) + self.stepper.kernels_launched()
        compile_kernels(self.device, list(dict.fromkeys(kernels)))

    # -- time stepping -------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance n time steps, checking the cells' health every ``check_every`` steps and at the end."""
        self._advance(int(n))

    def _advance(self, n: int, stop=None, passive: bool = False) -> bool:
        """n steps (of the passive model if ``passive``) with a health check every ``check_every`` steps and at
        the end, where the patches also grow (``patch_max``); False if ``stop()``, asked at each check, said stop
        (the state then ends on that check). On the GPU a check is read while the next ``check_every`` steps run,
        and every check has been read when this returns."""
        every, lookahead = self.numerics.check_every, self.checks_in_flight
        stepper = self._passive_stepper() if passive else self.stepper
        if passive:  # the relaxation's kernels and the run's after it
            self._compile(stepper)
        models = [m.passive() for m in self.replica_models] if passive else self.replica_models
        checks, stopped = [], False
        while n > 0:
            k = min(n, every - self.state.step % every)
            stepper.step(self.state, k)
            n -= k
            if self.state.step % every == 0 or n == 0:
                s = self.state
                checks.append((stepper.request_health(s), s.step, s.time, s.patch))
                if stop is not None and stop():
                    n, stopped = 0, True
            while len(checks) > (lookahead if n > 0 else 0):
                health, step, time, patch = checks.pop(0)
                health = health.result()
                diagnose_health(health, models, self.replica_sizes, self.numerics, step, time)
                if patch == self.state.patch and self._outgrown(health):  # (a check of older patches: no)
                    del stepper  # (its arrays go before the wider ones come: ``_grow_patches``)
                    stepper = self._grow_patches(passive)
        self._cache = {}
        return not stopped

    def _outgrown(self, health: np.ndarray) -> bool:
        """Whether a cell's edge |phi| has passed ``GROW_AT`` edge_max while the patches may still grow."""
        edge = float(np.max(health[:, 3]))
        return self.state.patch < self.numerics.patch_max and edge > GROW_AT * self.numerics.edge_max

    def _grow_patches(self, passive: bool) -> Stepper:
        """Pad every patch with ceil(lambda) zero nodes a side (at most to ``patch_max``; ``padded_patches``) and
        build the steppers for the new side; returns the one to go on with (the passive one in ``relax``). The
        tail decays by about e^-2 over lambda nodes, so one growth brings an edge at ``GROW_AT`` edge_max down to
        a seventh of it. A run continued from a checkpoint grows at the same step."""
        s = self.state
        P = min(self.numerics.patch_max, s.patch + 2 * math.ceil(self.model.lambda_))
        phi, origin = padded_patches(s.phi.numpy(), s.origin.numpy(), P, s.Lx, s.Ly)  # (host copies)
        theta = s.theta.numpy().copy()
        N, Lx, Ly, replicas, step, time = s.n_cells, s.Lx, s.Ly, s.replicas, s.step, s.time
        # the old patch buffers are freed before the wider ones are allocated, for a run near the card's memory
        self.state = self.stepper = s = None
        self.state = State.from_numpy(phi, theta, origin, Lx, Ly, scalar=self.scalar, device=self.device,
                                      step=step, time=time, replicas=replicas)
        self.stepper = Stepper(self.model, self.numerics, N, P, Lx, Ly, self.scalar, self.device, replicas=replicas)
        self.stepper.set_replica_models(self.replica_models, self.replica_sizes)
        going_on = self._passive_stepper() if passive else self.stepper
        self._compile(going_on)
        self._cache = {}  # (host copies of the old state)
        return going_on

    def add_callback(self, callback: Callable[["Simulation"], Any], every: int) -> None:
        """Call ``callback(sim)`` whenever the step count is a multiple of ``every`` during ``run``."""
        if not (isinstance(every, int) and every >= 1):
            raise ParameterError(f"callback interval {every!r} must be an integer number of steps >= 1")
        self.callbacks.append((every, callback))

    def run(self, steps: int, stop: Callable[[], bool] | None = None) -> bool:
        """Advance ``steps`` steps, calling each callback on its interval (after a passed health check).
        ``stop()`` is asked at every check boundary; returns False if it stopped the run early."""
        target = self.state.step + int(steps)
        try:
            while self.state.step < target:
                step = self.state.step
                nxt = min([target] + [step + e - step % e for e, _ in self.callbacks])
                running = self._advance(nxt - step, stop)
                for e, callback in self.callbacks:
                    if self.state.step % e == 0:
                        callback(self)
                if not running:
                    return False
            return True
        finally:
            self.flush_outputs()  # also after a blow-up: the frames before it are kept

    def flush_outputs(self) -> None:
        """Wait for every callback that writes in the background (``TrajectoryOutput``, ``Checkpointer``)."""
        for _, callback in self.callbacks:
            if hasattr(callback, "flush"):
                callback.flush()

    def checkpoint_arrays(self) -> dict[str, np.ndarray]:
        """Everything that evolves: with the scene, enough to continue bit-for-bit (``from_patches``)."""
        return self.request_checkpoint().result()

    def request_checkpoint(self) -> Deferred:
        """``checkpoint_arrays`` on their way off the device (``HostCopies``): copies of this step's state,
        taken once per step (every replica of a batch slices the same copy)."""
        if "checkpoint" not in self._cache:
            self._cache["checkpoint"] = self.stepper.copies.copy(
                {name: getattr(self.state, name) for name in ("phi", "origin", "theta")})
        return self._cache["checkpoint"]

    # -- what users read -----------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.state.time

    @property
    def step_count(self) -> int:
        return self.state.step

    @property
    def patch(self) -> int:
        """The patches' side now: the one it started with, or wider once they have grown (``patch_max``)."""
        return self.state.patch

    @property
    def n_cells(self) -> int:
        return self.state.n_cells

    @property
    def theta(self) -> np.ndarray:
        return self.state.theta.numpy().copy()

    @property
    def velocity(self) -> np.ndarray:
        """Cell velocities v_i = F_i / xi at the current state, shape (N, 2)."""
        d = self.request_output().result()
        return np.stack([d["cells"]["vx"], d["cells"]["vy"]], axis=1)

    def cell_fields(self) -> np.ndarray:
        """Every phi_i on the full lattice, shape (N, Ly, Lx)."""
        return self.state.cell_fields()

    def tissue_fields(self) -> dict[str, np.ndarray]:
        """Tissue fields (Ly, Lx) at the current state: sum(phi), Q, v, pressure and the stress sigma
        (a batch of B replicas has B Ly rows: replica b is rows b Ly ... (b+1) Ly - 1)."""
        return dict(self.request_output().result()["fields"])

    def cell_series(self) -> dict[str, np.ndarray]:
        """Per-cell values (N,) at the current state: centre, area, theta, velocity, force, torques."""
        return dict(self.request_output().result()["cells"])

    def request_output(self) -> Deferred:
        """{"fields": ``tissue_fields``, "cells": ``cell_series``} of the current state, on their way off the
        device (``HostCopies``): the output evaluation is queued now, its values arrive while the next steps
        run. Evaluated once per step."""
        if "output" in self._cache:
            return self._cache["output"]
        ws = self.stepper.diagnose(self.state)
        t = ws.tissue
        raw = self.stepper.copies.copy(dict(
            sums=t.sums, velocity=t.velocity, sum_phi=t.sum_phi, pressure=ws.pressure, sxx=ws.sxx, sxy=ws.sxy,
            syy=ws.syy, centre_sums=ws.centre_sums, area=ws.area, force=ws.force, torque=ws.torque, omega=ws.omega,
            theta=self.state.theta))
        xi, Lx, Ly = self.model.xi, self.state.Lx, self.state.Ly

        def assemble(h):
            c = h["centre_sums"].astype(np.float64)
            sums, velocity, sum_phi = (accumulators.decode(h[name], self.scalar)
                                       for name in ("sums", "velocity", "sum_phi"))
            force = h["force"]
            fields = dict(phi_sum=sum_phi, Qxx=sums[..., 2], Qxy=sums[..., 3], vx=velocity[..., 0],
                          vy=velocity[..., 1], pressure=h["pressure"], sigma_xx=h["sxx"], sigma_xy=h["sxy"],
                          sigma_yy=h["syy"])
            cells = dict(x=(np.arctan2(c[:, 1], c[:, 0]) * Lx / (2 * np.pi)) % Lx,
                         y=(np.arctan2(c[:, 3], c[:, 2]) * Ly / (2 * np.pi)) % Ly, area=h["area"], theta=h["theta"],
                         vx=force[:, 0] / xi, vy=force[:, 1] / xi, Fx=force[:, 0], Fy=force[:, 1], tau=h["torque"],
                         omega=h["omega"])
            return {part: {k: np.ascontiguousarray(v) for k, v in values.items()}
                    for part, values in (("fields", fields), ("cells", cells))}

        self._cache["output"] = raw.then(assemble)
        return self._cache["output"]


def _check_lattice(N: int, P: int, Lx: int, Ly: int) -> None:
    for name, L in (("Lx", Lx), ("Ly", Ly)):
        if not (isinstance(L, (int, np.integer)) and L >= 1):
            raise ParameterError(f"{name} = {L!r} is not allowed: it must be a positive integer")
    if P > min(Lx, Ly):
        raise ParameterError(f"the {Lx}x{Ly} lattice is too small for {P}x{P} patches; enlarge the lattice or set a smaller odd 'patch'")
