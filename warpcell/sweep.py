"""Parameter sweeps: a scene's ``[sweep]`` section -> runs -> batches -> one Zarr store per run.

Public API::

    expand_sweep(scene) -> list[Run]          # Cartesian product of the axes x replicas
    estimate_run_bytes(scene) -> int          # device memory of one run (docs/BENCHMARKS.md)
    pack_batches(runs, capacity, max_runs=None) -> list[list[Run]]
    device_for_worker(requested, index, n_gpus) -> str | None
    store_state(store, scene) -> (state, step) # "new", "restart", "partial" or "complete"
    run_one(run_id, scene, store, device=None) -> dict
    run_batch(tasks, device=None) -> list[dict]   # the unit of work: one task = one batch
    run_sweep(scene, out, ...) -> dict        # the whole sweep, in-process or on Dask

A run's store is ``OUT/<run id>.zarr``, written by :func:`warpcell.driver.start` and
:func:`warpcell.driver.run_to_end` (or continued by :func:`warpcell.driver.resume`). A run is
*complete* when its latest checkpoint is at step ``round(t_run / dt)``; the sweep writes that
final checkpoint itself when ``t_run`` is not a multiple of ``checkpoint_every``. Running the
same sweep again skips complete runs, resumes partial ones and starts the rest
(``docs/SWEEPS.md``).

``run_batch`` is the one place that executes runs. A batch of new runs is stepped together in
the same kernel launches (``warpcell.ensemble.start_batch``: runs of one scene that differ in their
seed and in zeta, K, J); runs to resume, and batches of one, run one after the other.
:func:`pack_batches` groups only runs that the batched engine can step together. This module imports Warp only when a run runs.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import threading
import time
import warnings
from dataclasses import dataclass, field
from itertools import product
from typing import Any, Callable, Iterable

from .errors import SceneError, StabilityError, StoreError, WarpcellError
from .scene import SWEEP_SECTION, validate_scene

__all__ = [
    "Run",
    "expand_sweep",
    "estimate_run_bytes",
    "batch_signature",
    "pack_batches",
    "device_for_worker",
    "worker_index",
    "store_state",
    "run_one",
    "run_batch",
    "run_sweep",
    "MANIFEST",
]

MANIFEST = "sweep.json"
MANIFEST_FORMAT = "warpcell-sweep"
MANIFEST_VERSION = 1


@dataclass(frozen=True, eq=False)
class Run:
    """One run of a sweep: its stable id, the fully-resolved (validated, sweep-free) scene,
    the axis values it was given (``{"model.zeta": 0.02, ...}``) and its replica number."""

    id: str
    scene: dict
    params: dict = field(default_factory=dict)
    replica: int = 0

    @property
    def seed(self) -> int:
        return self.scene["run"]["seed"]


# --------------------------------------------------------------------------- expansion


def _fmt_number(v: float, digits: int) -> str:
    return f"{v:.{digits}g}"


def _value_labels(values: list) -> list[str]:
    """Short, filename-safe labels for one axis's values, distinct within the axis."""
    if all(isinstance(v, bool) for v in values):
        return ["true" if v else "false" for v in values]
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return [str(v) for v in values]
    if all(isinstance(v, float) for v in values):
        for digits in range(6, 18):
            labels = [_fmt_number(v, digits) for v in values]
            if len(set(labels)) == len(values):
                return labels
        return [repr(v) for v in values]
    return [re.sub(r"[^A-Za-z0-9.+-]", "-", str(v)) for v in values]


def _axis_labels(names: list[str]) -> list[str]:
    """``model.zeta`` -> ``zeta``; the full name (``model.zeta``) if two axes share a key name."""
    keys = [n.split(".", 1)[1] for n in names]
    return [k if keys.count(k) == 1 else n for k, n in zip(keys, names)]


def expand_sweep(scene: dict, source: str = "scene") -> list[Run]:
    """All runs of a (validated) scene: the Cartesian product of its sweep axes (in file order,
    the last axis fastest) times ``replicas`` (fastest of all). Replica ``r`` has
    ``run.seed = seed + r`` (the seed of the scene or of a ``run.seed`` axis). Each run's scene
    is validated (cross-checks included); a scene without ``[sweep]`` is one run, ``r0``.

    Ids look like ``zeta=0.02_gamma=0.05_r3``: the key name (or ``section.key`` if two axes
    share a key name), the value (6 significant digits, more if needed to tell values apart)
    and the replica. Adding replicas or axis values keeps the ids of existing runs.
    """
    sweep = scene.get(SWEEP_SECTION) or {"replicas": 1}
    base = {k: v for k, v in scene.items() if k != SWEEP_SECTION}
    names = [k for k in sweep if k != "replicas"]
    axes = [sweep[n] for n in names]
    labels = [_value_labels(list(vals)) for vals in axes]
    heads = _axis_labels(names)
    runs: list[Run] = []
    for combo in product(*[range(len(a)) for a in axes]):
        raw = copy.deepcopy(base)
        params = {}
        for n, vals, i in zip(names, axes, combo):
            sec, key = n.split(".")
            raw[sec][key] = vals[i]
            params[n] = vals[i]
        stem = "_".join(f"{h}={lab[i]}" for h, lab, i in zip(heads, labels, combo))
        seed0 = raw["run"]["seed"]
        for r in range(sweep["replicas"]):
            rid = f"{stem}_r{r}" if stem else f"r{r}"
            rs = copy.deepcopy(raw)
            rs["run"]["seed"] = seed0 + r
            runs.append(Run(rid, validate_scene(rs, f"{source} (run {rid})"), dict(params), r))
    ids = [r.id for r in runs]
    if len(set(ids)) != len(ids):  # cannot happen with distinct axis values; a guard for the future
        dup = next(i for i in ids if ids.count(i) > 1)
        raise SceneError(f"{source}: two runs of the sweep would share the id {dup!r}")
    return runs


# --------------------------------------------------------------------------- batches


def _patch_side(scene: dict) -> int:
    """The widest patches the run may have: its own, or those it may grow to (``cells.patch_max``)."""
    p = scene["cells"]["patch"] or 2 * math.ceil(scene["model"]["R"] + 3.0 * scene["model"]["lambda"]) + 1
    return max(p, scene["cells"].get("patch_max", 0))


def estimate_run_bytes(scene: dict) -> int:
    """Device memory of one run (docs/BENCHMARKS.md): per cell three P^2 buffers (five for RKL2: k1 and a third stage) plus
    ~64 B of scalars, per lattice node three sets of seven accumulators (8 B each in deterministic mode's fixed
    point) and four output fields. float32, P = 41 at the paper's density, Heun: ~38 KB per cell."""
    item = 4 if scene["numerics"]["precision"] == "float32" else 8
    accumulator = 8 if scene["numerics"]["deterministic"] else item
    p = _patch_side(scene)
    buffers = 5 if scene["numerics"]["integrator"] == "rkl2" else 3
    n, nodes = scene["cells"]["N"], scene["lattice"]["Lx"] * scene["lattice"]["Ly"]
    return n * (buffers * p * p * item + 64) + nodes * (3 * 7 * accumulator + 4 * item)


def batch_signature(scene: dict) -> str:
    """What runs must share to be stepped together by the batched engine: ``warpcell.ensemble.batch_key``
    (everything but the seed, and zeta, K, J only as zero or non-zero), as a hashable string."""
    from warpcell.ensemble import batch_key

    return json.dumps(batch_key(scene), sort_keys=True)


def pack_batches(runs: Iterable[Run], capacity: int, max_runs: int | None = None) -> list[list[Run]]:
    """Group runs into batches whose summed :func:`estimate_run_bytes` fits ``capacity`` bytes
    (and at most ``max_runs`` runs), only runs of equal :func:`batch_signature` together,
    keeping the sweep's order (first fit per signature). A run larger than ``capacity`` gets a
    batch of its own (it may not fit the device at all)."""
    if max_runs is not None and max_runs < 1:
        raise ValueError("max_runs must be >= 1")
    batches: list[list[Run]] = []
    open_: dict[tuple, tuple[list[Run], int]] = {}
    for run in runs:
        sig, size = batch_signature(run.scene), estimate_run_bytes(run.scene)
        cur = open_.get(sig)
        if cur is not None and cur[1] + size <= capacity and (max_runs is None or len(cur[0]) < max_runs):
            cur[0].append(run)
            open_[sig] = (cur[0], cur[1] + size)
            continue
        batch = [run]
        batches.append(batch)
        open_[sig] = (batch, size)
    return batches


def device_capacity(device: str | None, fraction: float = 0.8) -> int:
    """Bytes a batch may use on ``device``: ``fraction`` of the card's memory (CUDA) or of the RAM (CPU)."""
    import warp as wp

    from warpcell.device import resolve_device

    d = resolve_device(device)
    if d.is_cuda:
        total = d.total_memory
    else:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    del wp
    return int(total * fraction)


# --------------------------------------------------------------------------- devices


def worker_index(name: Any) -> int | None:
    """The index of a Dask worker from its name: ``3`` (LocalCluster) or ``"3"``, or the trailing
    number of ``"SLURMCluster-12-1"`` (dask-jobqueue: the process within the job); else None."""
    if isinstance(name, int) and not isinstance(name, bool):
        return name
    m = re.search(r"(\d+)$", str(name)) if name is not None else None
    return int(m.group(1)) if m else None


def device_for_worker(requested: str | None, index: int | None, n_gpus: int) -> str | None:
    """The device a task uses on worker ``index`` of a machine with ``n_gpus`` CUDA devices.

    ``"cuda"`` or ``"auto"`` with GPUs present and a known index -> ``cuda:<index mod n_gpus>``
    (worker i on GPU i); ``"auto"`` without GPUs -> ``"cpu"``; an explicit ``"cuda:k"``,
    ``"cpu"`` or ``None`` (the scene's ``run.device``) is returned unchanged.
    """
    if requested in ("cuda", "auto"):
        if n_gpus > 0:
            return f"cuda:{index % n_gpus}" if index is not None else ("cuda" if requested == "cuda" else requested)
        return "cpu" if requested == "auto" else requested
    return requested


def _dask_worker():
    try:
        from distributed import get_worker

        return get_worker()
    except (ImportError, ValueError):
        return None  # not on a Dask worker


def _task_device(requested: str | None) -> str | None:
    """Resolve ``requested`` where the task runs: on a Dask worker, pin by the worker's index.
    ``WARPCELL_DEVICE`` in the worker's environment overrides everything."""
    worker = _dask_worker()
    if worker is not None:
        import warp as wp

        wp.config.log_level = 30  # warnings only, as the CLI: no banner per worker
    env = os.environ.get("WARPCELL_DEVICE")
    if env:
        return env
    if worker is None or requested not in ("cuda", "auto"):
        return requested
    import warp as wp

    wp.init()
    return device_for_worker(requested, worker_index(worker.name), wp.get_cuda_device_count())


# --------------------------------------------------------------------------- one run


def _comparable(scene: dict) -> dict:
    s = {k: v for k, v in scene.items() if k != SWEEP_SECTION}
    s = copy.deepcopy(s)
    s.get("run", {}).pop("device", None)  # where it runs is not what it is
    return s


def _latest_step(store: str) -> int | None:
    try:
        with open(os.path.join(store, "checkpoints", "LATEST")) as f:
            return int(json.load(f)["step"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _is_trajectory(store: str) -> bool:
    try:
        with open(os.path.join(store, "zarr.json")) as f:
            return json.load(f).get("attributes", {}).get("format") == "warpcell-trajectory"
    except (OSError, ValueError, AttributeError):
        return False


def total_steps(scene: dict) -> int:
    dt, t = scene["numerics"]["dt"], scene["run"]["t_run"]
    return round(t / dt)


def store_state(store: str, scene: dict) -> tuple[str, int | None]:
    """What a run's store holds: ``("new", None)`` nothing (or an empty directory);
    ``("restart", None)`` a warpcell trajectory without a usable checkpoint (killed before
    checkpoint 0: started again from scratch); ``("partial", step)`` a checkpoint before the
    end; ``("complete", step)`` a checkpoint at step ``round(t_run / dt)`` or later.

    The checkpoint is verified (``load_checkpoint(fallback=True)``: SHA-256 of every array).
    A checkpoint of a different scene (``run.device`` aside) or a foreign directory raises
    :class:`StoreError`."""
    from .checkpoint import load_checkpoint

    if not os.path.exists(store) or (os.path.isdir(store) and not os.listdir(store)):
        return "new", None
    if not os.path.isdir(store) or not _is_trajectory(store):
        raise StoreError(f"{store}: exists and is not a warpcell trajectory store; move it away or choose another --out")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _arrays, meta = load_checkpoint(os.path.join(store, "checkpoints"), fallback=True)
    except StoreError:
        return "restart", None
    if _comparable(meta.get("scene") or {}) != _comparable(scene):
        raise StoreError(f"{store}: was written by a different scene than this sweep's run of that id; "
                         f"choose another --out (or delete the store to recompute it)")
    step = int(meta["step"])
    return ("complete" if step >= total_steps(scene) else "partial"), step


def _run_to_end(sim, scene: dict) -> bool:
    """``driver.run_to_end`` in the main thread (Ctrl-C/SIGTERM stop with a checkpoint); in another
    thread (a Dask worker's) signal handlers cannot be installed: the same steps, uninterrupted."""
    from warpcell import driver

    if threading.current_thread() is threading.main_thread():
        return driver.run_to_end(sim, scene)
    return sim.run(max(0, driver.steps_of(scene, scene["run"]["t_run"], "run.t_run") - sim.step_count))


def _final_checkpoint(sim, store: str) -> None:
    """Make the latest checkpoint the end state (the definition of complete)."""
    from warpcell.driver import write_checkpoints

    if _latest_step(store) == sim.step_count:
        return
    write_checkpoints(sim)


def run_one(run_id: str, scene: dict, store: str, device: str | None = None) -> dict:
    """Bring one run's store to completion: skip it if complete, resume it from its checkpoint,
    or start it. Returns ``{"id", "status", "action", "step", "seconds", "device", "message"}``;
    status is ``done``, ``interrupted`` (Ctrl-C; checkpoint written), ``blowup`` (StabilityError:
    the frames and checkpoint before it are kept) or ``failed`` (any other warpcell error)."""
    from warpcell import driver

    t0 = time.perf_counter()
    res = {"id": run_id, "status": "failed", "action": None, "step": None, "seconds": 0.0,
           "device": device, "message": None}
    try:
        state, step = store_state(store, scene)
        if state == "complete":
            res.update(status="done", action="skipped", step=step)
            return res
        if state == "partial":
            sim, _ = driver.resume(store, device=device, fallback=True)
            res["action"] = "resumed"
        else:
            sim = driver.start(scene, store, device=device, overwrite=(state == "restart"))
            res["action"] = "started"
        res["device"] = str(sim.device)
        done = _run_to_end(sim, scene)
        if done:
            _final_checkpoint(sim, store)
        res.update(status="done" if done else "interrupted", step=sim.step_count)
    except StabilityError as e:
        res.update(status="blowup", message=str(e), step=e.step)
    except WarpcellError as e:
        res.update(status="failed", message=str(e))
    finally:
        res["seconds"] = round(time.perf_counter() - t0, 3)
    return res


def run_batch(tasks: list[tuple[str, dict, str]], device: str | None = None) -> list[dict]:
    """The unit of work of a sweep (one Dask task): ``tasks`` is ``[(run_id, scene, store), ...]``
    of one batch. This engine steps them one after the other; a batched engine replaces this
    function (same signature and results) to step them together. An interrupted run stops the
    batch; the rest are reported ``pending``."""
    if not tasks:
        return []
    dev = _task_device(device if device is not None else tasks[0][1]["run"]["device"])
    if len(tasks) > 1 and all(store_state(store, scene)[0] == "new" for _, scene, store in tasks):
        return _run_together(tasks, dev)
    out = []
    for i, (rid, scene, store) in enumerate(tasks):
        r = run_one(rid, scene, store, dev)
        out.append(r)
        if r["status"] == "interrupted":
            out += [{"id": t[0], "status": "pending", "action": None, "step": None, "seconds": 0.0,
                     "device": dev, "message": None} for t in tasks[i + 1:]]
            break
    return out


def _run_together(tasks: list[tuple[str, dict, str]], device: str | None) -> list[dict]:
    """New replicas of one scene in one batch (``warpcell.ensemble``); the same results as alone."""
    from warpcell.driver import write_checkpoints
    from warpcell.ensemble import start_batch

    t0 = time.perf_counter()
    ids, scenes, stores = zip(*tasks)
    base = {"status": "failed", "action": "started", "step": None, "device": device, "message": None}
    try:
        batch = start_batch(list(scenes), list(stores), device=device)
        base["device"] = str(batch.device)
        done = _run_to_end(batch, scenes[0])
        if done and any(_latest_step(s) != batch.step_count for s in stores):
            write_checkpoints(batch)
        base.update(status="done" if done else "interrupted", step=batch.step_count)
    except StabilityError as e:
        base.update(status="blowup", message=str(e), step=e.step)
    except WarpcellError as e:
        base.update(status="failed", message=str(e))
    seconds = round(time.perf_counter() - t0, 3)
    return [{"id": rid, **base, "seconds": seconds} for rid in ids]


# --------------------------------------------------------------------------- the sweep


def _write_json(path: str, obj: Any) -> None:
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _precheck(runs: list[Run]) -> None:
    """Intervals that are not whole numbers of steps fail before anything is written."""
    from warpcell.driver import steps_of

    for run in runs:
        s = run.scene
        steps_of(s, s["run"]["t_run"], f"run {run.id}: run.t_run")
        steps_of(s, s["output"]["frame_every"], f"run {run.id}: output.frame_every")
        steps_of(s, s["output"]["checkpoint_every"], f"run {run.id}: output.checkpoint_every")


def _open_client(workers: int | None, scheduler: str | None):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise WarpcellError("--workers/--scheduler need Dask: pip install 'warpcell[dask]'") from None
    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def run_sweep(scene: dict, out: str, *, device: str | None = None, workers: int | None = None,
              scheduler: str | None = None, client=None, max_batch: int = 1, capacity: int | None = None,
              runner: Callable[[list, str | None], list[dict]] = run_batch,
              log: Callable[[str], None] | None = print, source: str = "scene") -> dict:
    """Run every run of the sweep into ``out/<run id>.zarr`` and keep ``out/sweep.json`` current.

    In-process (default), or on Dask: ``client`` (a ``distributed.Client``), ``scheduler``
    (an address, e.g. ``tcp://host:8786``) or ``workers`` (a new ``LocalCluster`` of that many
    single-threaded worker processes). Each batch (:func:`pack_batches`, at most ``max_batch``
    runs, ``capacity`` bytes; default: 80 % of the device's memory) is one call of ``runner``.
    Returns the manifest dict; ``manifest["interrupted"]`` is True if Ctrl-C stopped it.
    """
    runs = expand_sweep(scene, source)
    _precheck(runs)
    os.makedirs(out, exist_ok=True)
    out_abs = os.path.abspath(out)
    stores = {r.id: os.path.join(out_abs, f"{r.id}.zarr") for r in runs}
    entries = {}
    for r in runs:
        state, step = store_state(stores[r.id], r.scene)  # foreign or mismatched stores fail here, before any run
        entries[r.id] = {"id": r.id, "store": f"{r.id}.zarr", "params": r.params, "replica": r.replica,
                         "seed": r.seed, "total_steps": total_steps(r.scene), "step": step,
                         "status": "done" if state == "complete" else ("partial" if state == "partial" else "pending"),
                         "action": None, "seconds": None, "device": None, "message": None}
    manifest = {"format": MANIFEST_FORMAT, "format_version": MANIFEST_VERSION, "scene": scene,
                "axes": {k: v for k, v in (scene.get(SWEEP_SECTION) or {}).items() if k != "replicas"},
                "replicas": (scene.get(SWEEP_SECTION) or {}).get("replicas", 1),
                "interrupted": False, "runs": list(entries.values())}
    path = os.path.join(out, MANIFEST)
    _write_json(path, manifest)
    todo = [r for r in runs if entries[r.id]["status"] != "done"]
    say = log or (lambda s: None)
    say(f"warpcell sweep: {len(runs)} runs, {len(runs) - len(todo)} complete, {len(todo)} to run; writing {out}")
    if not todo:
        return manifest
    if capacity is None:
        capacity = device_capacity(device or todo[0].scene["run"]["device"]) if max_batch > 1 else 1 << 62
    batches = pack_batches(todo, capacity, max_runs=max_batch)
    payload = [[(r.id, r.scene, stores[r.id]) for r in b] for b in batches]
    finished = [0]

    def record(results: list[dict]) -> None:
        for res in results:
            e = entries[res["id"]]
            for k in ("status", "action", "step", "seconds", "device", "message"):
                e[k] = res[k]
            if res["status"] != "pending":
                finished[0] += 1
                extra = f": {res['message']}" if res["message"] else ""
                say(f"[{finished[0]}/{len(todo)}] {res['id']}: {res['status']} ({res['action']}, "
                    f"step {res['step']}, {res['seconds']:.1f} s){extra}")
        _write_json(path, manifest)

    try:
        if client is None and workers is None and scheduler is None:
            for tasks in payload:
                results = runner(tasks, device)
                record(results)
                if any(r["status"] == "interrupted" for r in results):
                    manifest["interrupted"] = True
                    break
        else:
            own = None
            if client is None:
                client, own = _open_client(workers, scheduler)
            try:
                from distributed import as_completed

                futures = {client.submit(runner, tasks, device, pure=False, key=f"warpcell-sweep-{i}-{tasks[0][0]}"): tasks
                           for i, tasks in enumerate(payload)}
                for fut in as_completed(list(futures)):
                    try:
                        results = fut.result()
                    except Exception as e:  # the task itself died (worker lost too often, import error, ...)
                        msg = " ".join(f"{type(e).__name__}: {e}".split())[:300]
                        results = [{"id": t[0], "status": "failed", "action": None, "step": None, "seconds": 0.0,
                                    "device": None, "message": msg} for t in futures[fut]]
                    record(results)
            finally:
                if own is not None:
                    client.close()
                    own.close()
    except KeyboardInterrupt:
        manifest["interrupted"] = True
        _write_json(path, manifest)
        raise
    _write_json(path, manifest)
    return manifest
