"""The stepper: one evaluation of the rates (MODEL.md §4) and the explicit time steps built on it (§5).

An evaluation needs three things in turn, one per global dependency: the tissue sums of its state;
forces, torques and the tissue velocity (``force_and_torque``; the pressure comes from the tissue sums);
the fused rate-and-update (``rate_update``: dF/dphi, omega, the integrator's update, the clearing of a
set of lattice sums, at the end of a step the recentred patch, and the tissue sums and areas of the
state it writes). So the tissue sums of every state a step makes come from the kernel that makes it,
and an evaluation is two launches: a Heun step four, an Euler step two, an RKL2 step of s stages 2s. A
standalone ``tissue_sums`` launch fills them only where no rate kernel did (``Workspace`` states when):
before the first step, and after an output evaluation or a change of state or stepper.
All buffers are allocated once, so a step is a fixed sequence of launches; on CUDA ``GRAPH_STEPS``
steps are recorded once as a CUDA graph and replayed.
"""

from __future__ import annotations

import os

import numpy as np
import warp as wp

from warpcell import cell_order
from warpcell.kernels import accumulators, checks, forces, patches, rates, tissue
from warpcell.parameters import ModelParameters, Numerics
from warpcell.state import State, guarded, patch_buffer
from warpcell.transfer import CAPTURE_LOCK, Deferred, HostCopies


# threads per cell for the kernels that integrate over a patch: 128 at every scene size. Session 8 (H100) had 256 ahead
# above one wave (14 336 cells: 485 vs 458 steps/s); on session 14's kernels (H200, two rounds each) 128 leads there:
# 14 336 cells 949 vs 888, 114 688 cells 124.5 vs 114.6 steps/s (docs/BENCHMARKS.md, session 14)
CUDA_CELL_BLOCK = 128
# threads per cell of single kernels ("forces", "sums" or a rates.Update value such as "predict"), where they
# differ from CUDA_CELL_BLOCK's: the kernels hold 40-64 registers, so each fills the SMs at its own width
CUDA_LANES: dict[str, int] = {}
CUDA_MIN_BLOCKS = 0  # blocks per SM the stepping kernels must fit (kernels/terms.py launch_bounds); 0: no bound
GRAPH_STEPS = 10  # steps recorded in one CUDA graph: one graph launch per 10 steps, not per step
# blocks of the forces and rate kernels serve cells in space order (warpcell/cell_order.py), recomputed
# from the patches' origins every REORDER_STEPS steps as cells move: None: where ``ordered_launch`` says; True or
# False force it
ORDERED_LAUNCH: bool | None = None
REORDER_STEPS = 1000


def step_updates(integrator: str, stages: int) -> list[rates.Update]:
    """The rate kernels' updates of one step, in launch order (``Stepper._launch_step``). Only these kernels are
    built and compiled: a rate kernel takes seconds to compile on a machine's first run."""
    U = rates.Update
    if integrator == "heun":
        return [U.PREDICT, U.CORRECT]
    if integrator == "euler":
        return [U.EULER]
    return [U.STAGE] + [U.LEGENDRE] * (stages - 2) + [U.LEGENDRE_LAST]


def ordered_launch(cells: int, sm_count: int) -> bool:
    """Serve cells in space order on CUDA where they outnumber one wave of blocks (8 per SM at 128 lanes: the
    kernels hold 40-64 registers a thread): the blocks in flight then touch more lattice sums than the L2 holds,
    as seeded (``scripts/cell_locality.py``); below, the whole lattice fits and the order would only add a
    dependent load at each block's start."""
    return cells > 8 * sm_count


def cell_coefficients(model: ModelParameters) -> list[float]:
    """The coefficients a replica of a batch may have of its own, as kernels read them per cell:
    (zeta, K, J, 8 gamma / lambda, 2 gamma lambda)."""
    return [model.zeta, model.K, model.J, 8 * model.gamma / model.lambda_, 2 * model.gamma * model.lambda_]


def rkl2_coefficients(s: int):
    """Runge-Kutta-Legendre (2nd order) super-time-step of s stages (Meyer, Balsara & Aslam 2014):
    mu~_1 and, for j = 2..s, (mu_j, nu_j, mu~_j, gamma~_j). Stable for diffusion up to
    (s^2 + s - 2)/4 times the explicit Euler limit, at s evaluations per step."""
    b = [1 / 3, 1 / 3, 1 / 3] + [(j * j + j - 2) / (2 * j * (j + 1)) for j in range(3, s + 1)]
    w1 = 4 / (s * s + s - 2)
    stages = []
    for j in range(2, s + 1):
        mu = (2 * j - 1) / j * b[j] / b[j - 1]
        nu = -(j - 1) / j * b[j] / b[j - 2]
        stages.append((mu, nu, mu * w1, -(1 - b[j - 1]) * mu * w1))
    return b[1] * w1, stages


class _Kernels:
    """One specialised build of every stage of an evaluation for a term set, stencil, scalar type, patch side
    P and lanes per cell: ``block``, or a kernel's own in ``lanes`` (compile-time constants: the patch walk's
    trip counts, strides and bounds fold away)."""

    def __init__(self, scalar, terms, nine_point: bool, deterministic: bool, P: int, block: int, clear: bool = True,
                 min_blocks: int = 0, updates=None, lanes: dict[str, int] | None = None, ordered: bool = False):
        self.terms, self.clears = terms, clear
        names = ["sums", "forces", *(u.value for u in rates.Update)]
        lanes = lanes or {}
        if set(lanes) - set(names):
            raise ValueError(f"lanes for unknown kernels {sorted(set(lanes) - set(names))}: name some of {names}")
        widths = {name: lanes.get(name, block) for name in names}
        self.clear_tissue, self.tissue_sums, self.tissue_stress = tissue.build(scalar, terms, P, widths["sums"],
                                                                               deterministic, min_blocks)
        self.force_and_torque = forces.build(scalar, terms, nine_point, P, widths["forces"], deterministic, min_blocks,
                                             ordered)
        # ``updates``: the rate kernels built (default every one); a build that leaves the lattice sums alone
        # (output) only evaluates omega: no rates, no state update
        updates = updates or (rates.Update if clear else [rates.Update.OMEGA])
        self.rate_update = {u: rates.build(scalar, terms, nine_point, u, clear, P, widths[u.value], deterministic,
                                           min_blocks, ordered) for u in updates}
        self.lanes = {self.tissue_sums: widths["sums"], self.force_and_torque: widths["forces"],  # the per-cell ones
                      **{k: widths[u.value] for u, k in self.rate_update.items()}}

    def all(self):
        return [v for v in vars(self).values() if isinstance(v, wp.Kernel)] + list(self.rate_update.values())

    def stepping(self):
        """The kernels a time step launches (tissue sums where no rate kernel filled them, forces, rates)."""
        return [self.tissue_sums, self.force_and_torque, *self.rate_update.values()]


def compile_kernels(device, kernels) -> None:
    """Compile (or load from Warp's kernel cache) ``kernels`` for ``device``, all at once on parallel threads:
    on a machine's first CUDA run each patch kernel takes seconds to compile, one after another when they
    are first launched (on the CPU device they still compile when first launched)."""
    if device.is_cuda:
        modules = list(dict.fromkeys(k.module for k in kernels))
        wp.force_load(device, modules=modules, max_workers=os.cpu_count() or 1)


class TissueSums:
    """One set of lattice accumulators (Ly x Lx each, replicas stacked along y): ``sums`` = (sum phi^2,
    sum phi^4, Qxx, Qxy) and ``velocity`` = (vx, vy) as vectors per site (``kernels/tissue.py``), and
    sum phi (output only); float, or fixed point in deterministic mode (``kernels/accumulators.py``: read
    host copies through ``accumulators.decode``)."""

    FIELDS = ("sums", "sum_phi", "velocity")

    def __init__(self, lattice, acc: accumulators.Accumulators):
        self.sums = lattice(acc.sums)
        self.sum_phi = lattice(acc.sum_phi)
        self.velocity = lattice(acc.velocity)
        self._flat = {name: getattr(self, name).flatten() for name in self.FIELDS}  # what kernels index

    def flat(self, *names) -> list:
        return [self._flat[name] for name in names]

    def arrays(self) -> list:
        return self.flat(*self.FIELDS)


class Workspace:
    """Scratch arrays of one stepper: tissue fields, per-cell integrals and the integrator's stages."""

    def __init__(self, N: int, P: int, Lx: int, Ly: int, scalar, device, deterministic: bool = False):
        def lattice(dtype=scalar):
            return wp.zeros((Ly, Lx), dtype=dtype, device=device)

        def patches_():
            return patch_buffer(N, P, scalar, device)

        def cells(*shape):
            return wp.zeros((N, *shape), dtype=scalar, device=device)

        # Three sets of lattice sums. Evaluation k reads set p = parity; its rate kernel scatters the sums of
        # the state it writes into set p + 1 (mod 3), zeroes set p + 2 (last read by evaluation k - 1) and
        # advances the parity. Invariant, whenever ``ready`` is (stepper, state), at every step and CUDA
        # graph boundary: set p holds the tissue sums (``sums``) of ``state`` and ``area`` its A_i, its
        # ``velocity`` and ``sum_phi`` are zero, and set p + 1 is zero (set p + 2 holds stale values only in
        # the fields that stepper's kernels zero). Only ``Stepper.step`` sets ``ready`` (by
        # ``Stepper.prime``: clear all sets, a standalone tissue_sums); anything else that writes the
        # state, the sums or the coefficients sets it to None (``Stepper.invalidate``).
        acc = accumulators.build(scalar, deterministic)
        self.sums = (TissueSums(lattice, acc), TissueSums(lattice, acc), TissueSums(lattice, acc))
        self.parity = 0
        self.ready = None
        self.pressure, self.sxx, self.sxy, self.syy = lattice(), lattice(), lattice(), lattice()  # output only
        self.area, self.force, self.torque, self.omega = cells(), cells(2), cells(), cells()
        self.phi_star, self.phi_next = patches_(), patches_()
        self.theta_star = cells()
        self.centre_sums = cells(4)
        self.centre = cells(2)
        self.health = cells(5)

    @property
    def tissue(self) -> TissueSums:
        """The lattice sums the next evaluation reads (after ``Stepper.diagnose``: the ones it filled)."""
        return self.sums[self.parity]

    def following(self, n: int) -> TissueSums:
        """The set n evaluations after the current one's (n = 1: filled by its rate kernel; 2: zeroed)."""
        return self.sums[(self.parity + n) % 3]


class Stepper:
    """Advances a ``State`` by whole time steps with Heun (default), explicit Euler or RKL2."""

    def __init__(self, model: ModelParameters, numerics: Numerics, N: int, P: int, Lx: int, Ly: int, scalar, device,
                 workspace: Workspace | None = None, replicas: int = 1):
        self.model, self.numerics = model, numerics
        self.N, self.P, self.Lx, self.Ly = N, P, Lx, Ly
        self.rows = replicas * Ly  # replicas of one lattice are stacked along y; cells carry their row offset
        self.scalar, self.device = scalar, device
        nine = numerics.stencil == "9pt"
        # One block per cell (a single thread per cell on the serial CPU device, where threads are costly). The
        # patch kernels are built for this P and block: set CUDA_CELL_BLOCK before building a stepper to change it.
        self._block = 1 if device.is_cpu else CUDA_CELL_BLOCK
        min_blocks = 0 if device.is_cpu else CUDA_MIN_BLOCKS
        lanes = {} if device.is_cpu else CUDA_LANES
        det = numerics.deterministic
        ordered = device.is_cuda and ordered_launch(N, device.sm_count)
        self.ordered = ordered if ORDERED_LAUNCH is None else ORDERED_LAUNCH
        self.kernels = _Kernels(scalar, model.terms(), nine, det, P, self.block, min_blocks=min_blocks,
                                updates=dict.fromkeys(step_updates(numerics.integrator, numerics.stages)), lanes=lanes,
                                ordered=self.ordered)
        # output evaluations leave the lattice sums in place for the caller to read
        self.diagnostic_kernels = _Kernels(scalar, model.terms(diagnostics=True), nine, det, P, self.block,
                                           clear=False, lanes=lanes, ordered=self.ordered)
        self._lanes = {**self.kernels.lanes, **self.diagnostic_kernels.lanes}
        self.centre_sums = patches.build(scalar)
        self.trig = [patches.trig_table(Lx, scalar, device), patches.trig_table(Ly, scalar, device)]
        self.cell_health = checks.build(scalar)
        # shareable: steppers of one state never overlap (and have the same numerics)
        self.ws = workspace or Workspace(N, P, Lx, self.rows, scalar, device, det)
        # per-cell coefficients and zeta per replica: arrays, so that replicas of a batch may differ in them
        self.coefficients = wp.array(np.tile(cell_coefficients(model), (N, 1)), dtype=scalar, device=device)
        self.replica_zeta = wp.array(np.full(replicas, model.zeta), dtype=scalar, device=device)
        if numerics.integrator == "rkl2" and not hasattr(self.ws, "phi_third"):  # k1 and a third stage buffer
            self.ws.k1_phi, self.ws.phi_third = (patch_buffer(N, P, scalar, device) for _ in range(2))
            self.ws.k1_theta, self.ws.theta_next, self.ws.theta_third = (wp.zeros_like(self.ws.theta_star) for _ in range(3))
        self._views = {}  # id -> (array, its flat view), see flat()
        self._graphs = {}  # (steps, parity at start) -> (CUDA graph, parity after), for self._graph_state
        self._graph_state = None
        self.copies = HostCopies(device)  # health checks and output come back through its pinned buffers
        # the cell each block of the forces and rate kernels serves, if ``self.ordered`` (see step)
        self.order = wp.array(np.arange(N, dtype=np.int32), dtype=wp.int32, device=device)
        self._ordered_state, self._reorder_at = None, 0  # the state ordered for, and the step it is due again

    def kernels_launched(self, output: bool = True) -> list:
        """Every kernel ``step`` launches, and with ``output`` those of ``diagnose`` too."""
        kernels = [*self.kernels.stepping(), self.diagnostic_kernels.clear_tissue, self.cell_health]
        if output:
            kernels += [*self.diagnostic_kernels.all(), self.centre_sums]
        return list(dict.fromkeys(kernels))

    @property
    def block(self) -> int:
        """Threads per cell; fixed, since the patch kernels are compiled for it."""
        return self._block

    def set_replica_models(self, models: list[ModelParameters], sizes: list[int]) -> None:
        """Each replica's own zeta, K, J, gamma (``cell_coefficients``) for its ``sizes[b]`` cells, and its
        zeta for the stress: a batch of replicas that differ in them (the same ones zero: the same kernels)."""
        self.invalidate()
        dtype = self.coefficients.numpy().dtype
        per_cell = np.concatenate([np.tile(cell_coefficients(m), (n, 1)) for m, n in zip(models, sizes)])
        self.coefficients.assign(per_cell.astype(dtype))
        self.replica_zeta.assign(np.array([m.zeta for m in models], dtype=dtype))

    def invalidate(self) -> None:
        """Forget the lattice sums of the current state (``Workspace``): call after writing state.phi, theta
        or origin in place; the next step recomputes them. (A new State or Stepper is noticed by itself.)"""
        self.ws.ready = None

    def prime(self, state: State) -> None:
        """Establish the ``Workspace`` invariant for ``state`` unless it holds: zero every set of lattice
        sums, then fill the current one and the areas with a standalone ``tissue_sums``."""
        ws = self.ws
        if ws.ready is not None and ws.ready[0] is self and ws.ready[1] is state:
            return
        for sums in ws.sums:
            wp.launch(self.diagnostic_kernels.clear_tissue, self.rows * self.Lx, [], sums.arrays(), device=self.device)
        self.launch_tissue_sums(self.kernels, state.phi, state.theta, state.origin)
        ws.ready = (self, state)

    def launch_tissue_sums(self, k, phi, theta, origin):
        """Scatter the tissue sums of (phi, theta) into the current set (zero) and store the areas."""
        ws = self.ws
        self.launch_per_cell(k.tissue_sums, [phi, theta, origin, self.Lx, self.Ly],
                             ws.tissue.flat("sums", "sum_phi") + [ws.area])

    def flat(self, a):
        """The 1-d view of a contiguous array that patch kernels index (cached: launches and graphs reuse it)."""
        hit = self._views.get(id(a))
        if hit is None or hit[0] is not a:
            hit = self._views[id(a)] = (a, a.flatten())
        return hit[1]

    def lanes(self, kernel) -> int:
        """Threads per cell of a patch kernel: its own width (``CUDA_LANES``) or ``self.block``."""
        return self._lanes.get(kernel, self.block)

    def launch_per_cell(self, kernel, inputs, outputs):
        """Launch a patch kernel: one block of ``self.lanes(kernel)`` lanes per cell, striding over its patch
        nodes. Patch buffers (N, P, P) go in flat (``kernels/stencil.py``)."""
        def arg(a):
            return self.flat(a) if isinstance(a, wp.array) and a.ndim == 3 else a

        block = self.lanes(kernel)
        wp.launch(kernel, self.N * block, [arg(a) for a in inputs], [arg(a) for a in outputs],
                  device=self.device, block_dim=block)

    # -- one evaluation of the rates -------------------------------------------------------------
    def evaluate(self, phi, theta, origin, update, y0=None, h=0.0, rate=None, out=None, kernels=None, summed=True,
                 recurrence=None):
        """One evaluation of the rates of the state (phi, theta), every quantity from this same state, ending
        in the fused rate-and-update kernel: ``update`` (a ``rates.Update``) says what it writes, from y0 =
        (phi, theta) at the start of the step (and for RKL2's recurrence, ``recurrence`` = ((mu, nu, mu~ dt,
        gamma~ dt), Y_{j-2}, k1)), into ``rate`` and ``out``; at the end of a step (Euler, Heun's corrector,
        RKL2's last stage) the new phi goes, moved onto its recentred patch, into y0's phi.
        ``summed``: the current set of lattice sums and the areas are this state's, filled by the previous
        rate kernel or ``prime``; else that set is zero and a standalone tissue_sums fills it first."""
        k = kernels or self.kernels
        t, ws, m, s = k.terms, self.ws, self.model, self.scalar
        sums, shape = ws.tissue, [self.Lx, self.Ly]
        assert guarded(phi), "the stencil reads past a patch buffer's ends: make it with state.patch_buffer"
        if not summed:
            self.launch_tissue_sums(k, phi, theta, origin)
        if t.force or t.torque:
            # Per-cell integrals are stored, not accumulated: no zeroing needed.
            self.launch_per_cell(k.force_and_torque, [self.order, phi, theta, origin, *shape, *sums.flat("sums"),
                                                      self.coefficients, s(2 * m.kappa / m.lambda_), s(1 / m.lambda_),
                                                      s(1 / m.xi)],
                                 [ws.force, ws.torque, *sums.flat("velocity")])
        self.launch_rate(k, phi, theta, origin, update, y0, h, rate, out, recurrence)

    def launch_rate(self, k, phi, theta, origin, update, y0=None, h=0.0, rate=None, out=None, recurrence=None):
        """The last kernel of an evaluation (``kernels/rates.py``), reading this evaluation's lattice sums;
        one that keeps the buffers (``k.clears``) fills the next set (for an update that writes a state)
        and zeroes the one after, then advances the parity."""
        ws, m, s = self.ws, self.model, self.scalar
        sums, new, old = ws.tissue, ws.following(1), ws.following(2)
        assert update is rates.Update.CORRECT or update.recurs or y0 is None, \
            "only the corrector and RKL2's recurrence read a y0 other than their stage input"
        assert (rate is not None) == update.stores_rate, "an update that stores its rate needs somewhere to put it"
        assert (recurrence is not None) == update.recurs, "RKL2's recurrence stages, and only they, need its terms"
        y0_phi, y0_theta = y0 or (phi, theta)
        coef, (prev_phi, prev_theta), (k1_phi, k1_theta) = recurrence or ((0.0,) * 4, (phi, theta), (phi, theta))
        rate_phi, rate_theta = rate or (None, None)
        out_phi, out_theta = out or (ws.phi_next, ws.theta_star)
        self.launch_per_cell(
            k.rate_update[update],
            [self.order, phi, theta, origin, self.Lx, self.Ly, ws.area, ws.force, ws.torque,
             *sums.flat("sums", "velocity"), self.coefficients, s(4 * m.mu / m.A0), s(1 / m.A0),
             s(2 * m.kappa / m.lambda_), s(1 / m.xi), y0_phi, y0_theta, s(h),
             wp.types.vector(length=4, dtype=self.scalar)(*coef), prev_phi, prev_theta, k1_phi, k1_theta, *self.trig,
             self.N * self.lanes(k.rate_update[update])],
            [ws.omega, rate_phi, rate_theta, out_phi, out_theta, y0_phi, ws.centre, *new.flat("sums", "sum_phi"),
             *old.arrays()],
        )
        if k.clears:
            ws.parity = (ws.parity + 1) % 3

    # -- time steps ------------------------------------------------------------------------------
    def _launch_step(self, state: State):
        """One step from the ``Workspace`` invariant, which it leaves holding for the new state."""
        ws, dt, U = self.ws, self.numerics.dt, rates.Update
        phi, theta, origin = state.phi, state.theta, state.origin
        integrator = self.numerics.integrator
        if integrator == "heun":
            self.evaluate(phi, theta, origin, U.PREDICT, h=dt, out=(ws.phi_star, ws.theta_star))
            self.evaluate(ws.phi_star, ws.theta_star, origin, U.CORRECT, y0=(phi, theta), h=0.5 * dt,
                          out=(ws.phi_next, theta))
        elif integrator == "euler":
            self.evaluate(phi, theta, origin, U.EULER, h=dt, out=(ws.phi_next, theta))
        else:
            self._rkl2_stages(phi, theta, origin)
        # the last rate kernel recentred the patches, moved phi there and summed it

    def _rkl2_stages(self, phi, theta, origin):
        """The s stages of RKL2, from (phi, theta) into it. Each stage is one evaluation whose rate kernel also
        forms the stage (``Update.LEGENDRE``, into one of three stage buffers, rotated so that no stage
        overwrites what it reads) and sums it for the next; the last (``Update.LEGENDRE_LAST``) ends the step as
        Heun's corrector does: it recentres the patches and moves the new phi onto them, into the state."""
        ws, dt = self.ws, self.numerics.dt
        mu_t1, stages = rkl2_coefficients(self.numerics.stages)
        bufs_phi = [ws.phi_star, ws.phi_next, ws.phi_third]
        bufs_theta = [ws.theta_star, ws.theta_next, ws.theta_third]
        # k1 = rates(y_n) and Y_1 = y_n + mu~_1 dt k1
        self.evaluate(phi, theta, origin, rates.Update.STAGE, h=mu_t1 * dt, rate=(ws.k1_phi, ws.k1_theta),
                      out=(bufs_phi[0], bufs_theta[0]))
        prev = (phi, theta)  # Y_{j-2}
        for j, (mu, nu, mu_t, gamma_t) in enumerate(stages, start=2):
            cur = (bufs_phi[(j - 2) % 3], bufs_theta[(j - 2) % 3])  # Y_{j-1}
            last = j == len(stages) + 1
            out = (bufs_phi[(j - 1) % 3], theta if last else bufs_theta[(j - 1) % 3])
            self.evaluate(*cur, origin, rates.Update.LEGENDRE_LAST if last else rates.Update.LEGENDRE, y0=(phi, theta),
                          out=out, recurrence=((mu, nu, mu_t * dt, gamma_t * dt), prev, (ws.k1_phi, ws.k1_theta)))
            prev = cur

    def step(self, state: State, n: int = 1):
        """Advance ``state`` by n full steps (on the GPU: replays of a CUDA graph of up to GRAPH_STEPS steps)."""
        self.prime(state)
        if self.ordered and (self._ordered_state is not state or state.step >= self._reorder_at):
            self.reorder(state)
        if self.device.is_cuda:
            if self._graph_state is not state:
                self._graphs, self._graph_state = {}, state
            whole, rest = divmod(n, GRAPH_STEPS)
            for steps in [GRAPH_STEPS] * whole + ([rest] if rest else []):
                graph, parity = self._graph(state, steps)
                wp.capture_launch(graph)
                self.ws.parity = parity
        else:
            for _ in range(n):
                self._launch_step(state)
        state.step += n
        state.time = state.step * self.numerics.dt

    def reorder(self, state: State, order: np.ndarray | None = None) -> None:
        """Let the blocks serve the cells in ``order`` (default: along the space-filling curve of the current
        origins, ``warpcell.cell_order``); graphs read the order array, so they stay valid."""
        assert self.ordered, "kernels built unordered (ORDERED_LAUNCH) serve cell b in block b"
        if order is None:
            order = cell_order.spatial_order(state.origin.numpy(), self.Lx, self.rows)
        self.order.assign(np.asarray(order, dtype=np.int32))
        self._ordered_state, self._reorder_at = state, state.step + REORDER_STEPS

    def _graph(self, state: State, steps: int):
        """The CUDA graph of ``steps`` consecutive steps of ``state`` from the current parity of the lattice
        sums, recorded on first use, and the parity it leaves. Recorded and replayed only where the
        ``Workspace`` invariant holds, which every step keeps."""
        key = (steps, self.ws.parity)
        if key not in self._graphs:
            compile_kernels(self.device, self.kernels_launched(output=False))  # none may compile while capturing
            start = self.ws.parity
            with CAPTURE_LOCK, wp.ScopedCapture(device=self.device, force_module_load=True) as capture:
                for _ in range(steps):
                    self._launch_step(state)
            self._graphs[key] = (capture.graph, self.ws.parity)
            self.ws.parity = start  # capturing records the launches without running them
        return self._graphs[key]

    # -- output and health ---------------------------------------------------------------------
    def diagnose(self, state: State) -> Workspace:
        """Evaluate every output quantity (all terms, stress included) at the current state, into the current
        set of lattice sums (``ws.tissue``), which the caller reads; the next step primes again."""
        ws, k = self.ws, self.diagnostic_kernels
        ws.ready = None
        wp.launch(k.clear_tissue, self.rows * self.Lx, [], ws.tissue.arrays(), device=self.device)
        self.evaluate(state.phi, state.theta, state.origin, rates.Update.OMEGA, kernels=k, summed=False)
        wp.launch(
            k.tissue_stress,
            self.rows * self.Lx,
            [*ws.tissue.flat("sums"), self.scalar(2 * self.model.kappa / self.model.lambda_),
             self.replica_zeta, self.Lx, self.Ly],
            [self.flat(ws.pressure), self.flat(ws.sxx), self.flat(ws.sxy), self.flat(ws.syy)],
            device=self.device,
        )
        self.launch_per_cell(self.centre_sums, [state.phi, state.origin, self.P, *self.trig, self.block], [ws.centre_sums])
        return ws

    def health(self, state: State) -> np.ndarray:
        """Per cell: [non-finite count, min phi, max phi, max |phi| on the patch edge, sum phi^2]."""
        return self.request_health(state).result()

    def request_health(self, state: State) -> Deferred:
        """Queue the health check of the current state; its rows (``health``) arrive behind an event
        (``HostCopies``), so the caller may queue the next steps before it waits: the GPU never idles
        while the host reads a check."""
        self.launch_per_cell(self.cell_health, [state.phi, state.theta, self.P, self.block], [self.ws.health])
        return self.copies.copy({"health": self.ws.health}).then(lambda h: h["health"])
