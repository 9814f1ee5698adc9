"""Sweeps: [sweep] expansion, batching, device pinning, an in-process sweep, the same sweep on a
Dask LocalCluster (bit-identical), and resume of a partly done sweep (only missing runs run)."""

import json
import os
import shutil

import numpy as np
import pytest
import warp as wp

from warpcell import driver
from warpcell.checkpoint import load_checkpoint
from warpcell.errors import SceneError
from warpcell.scene import apply_overrides, loads_scene, scene_to_toml, validate_scene
from warpcell.simulation import Simulation
from warpcell.sweep import (
    Run,
    batch_signature,
    device_for_worker,
    estimate_run_bytes,
    expand_sweep,
    pack_batches,
    run_sweep,
    store_state,
    worker_index,
)

TINY = """
[lattice]
Lx = 32
Ly = 32
[cells]
N = 4
[model]
R = 5.0
lambda = 2.0
zeta = 0.01
[numerics]
dt = 0.2
[run]
t_relax = 1.0
t_run = 4.0
seed = 7
device = "cpu"
[output]
frame_every = 1.0
checkpoint_every = 3.0
check_every = 5
[sweep]
replicas = 2
"model.zeta" = [0.01, 0.02]
"""


def tiny():
    return loads_scene(TINY, "tiny.toml")


# --------------------------------------------------------------------------- expansion


def test_lists_ranges_log_replicas_seeds_ids():
    s = loads_scene("""
[run]
seed = 10
[sweep]
replicas = 3
"model.zeta" = [-0.02, 0.02]
model.gamma = {start = 0.01, stop = 0.05, num = 5}
"model.K" = {start = 1e-4, stop = 1e-2, num = 3, log = true}
""")
    runs = expand_sweep(s)
    assert len(runs) == 2 * 5 * 3 * 3
    assert s["sweep"]["model.gamma"] == [0.01, 0.02, 0.03, 0.04, 0.05]
    assert s["sweep"]["model.K"] == [1e-4, 1e-3, 1e-2]
    ids = [r.id for r in runs]
    assert len(set(ids)) == len(ids)
    assert ids[0] == "zeta=-0.02_gamma=0.01_K=0.0001_r0" and ids[-1] == "zeta=0.02_gamma=0.05_K=0.01_r2"
    for r in runs:
        assert r.seed == 10 + r.replica
        assert "sweep" not in r.scene
        assert r.scene == validate_scene(r.scene)
        for name, v in r.params.items():
            sec, key = name.split(".")
            assert r.scene[sec][key] == v
    # the scene (and its sweep) round-trips through TOML; replicas extend without renaming
    assert loads_scene(scene_to_toml(s)) == s
    more = expand_sweep(apply_overrides(s, ["sweep.replicas=4"]))
    assert set(ids) < {r.id for r in more}


def test_no_sweep_is_one_run():
    s = loads_scene("[model]\nzeta = 0.03\n")
    (run,) = expand_sweep(s)
    assert run.id == "r0" and run.params == {} and run.scene == s


def test_close_values_get_enough_digits_and_shared_key_names_are_qualified():
    s = loads_scene('[sweep]\n"model.zeta" = [0.0100000001, 0.0100000002]\n"run.seed" = [1, 2]\n')
    ids = [r.id for r in expand_sweep(s)]
    assert ids[0] == "zeta=0.0100000001_seed=1_r0" and len(set(ids)) == 4


@pytest.mark.parametrize("text, needle", [
    ('"model.zeat" = [1]', "did you mean 'model.zeta'"),
    ("zeta = [1]", "did you mean 'model.zeta'"),
    ('"mdl.zeta" = [1]', "did you mean 'model.zeta'"),
    ("model.zeat = [1]", "did you mean 'model.zeta'"),
    ("replica = 2", "did you mean 'replicas'"),
    ("replicas = 0", "replicas = 0"),
    ('"model.R" = [1, -1]', "model.R = -1 is out of range"),
    ('"model.R" = []', "empty"),
    ('"model.R" = [1, 1]', "twice"),
    ('"model.R" = 3', "expected a list"),
    ('"model.R" = {start = 1, stop = 2}', "no 'num'"),
    ('"model.R" = {start = 1, stop = 2, num = 3, lg = true}', "did you mean 'log'"),
    ('"model.R" = {start = 0, stop = 2, num = 3, log = true}', "log range needs"),
    ('"cells.N" = {start = 1, stop = 2, num = 3}', "non-integer"),
    ('"numerics.integrator" = {start = 1, stop = 2, num = 3}', "give a list"),
    ('"numerics.integrator" = ["heun", "rk4"]', "not allowed"),
])
def test_bad_sweeps_are_one_line_errors(text, needle):
    with pytest.raises(SceneError) as e:
        loads_scene(f"[sweep]\n{text}\n", "s.toml")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("s.toml") and needle in msg, msg


def test_each_resulting_scene_is_validated():
    s = loads_scene('[lattice]\nLx = 20\nLy = 20\n[sweep]\n"cells.patch" = [11, 21]\n', "s.toml")
    with pytest.raises(SceneError, match=r"run patch=21_r0.*cells.patch = 21 is larger"):
        expand_sweep(s, "s.toml")


# --------------------------------------------------------------------------- batches, devices


def test_memory_estimate_matches_benchmarks():
    s = validate_scene({"lattice": {"Lx": 400, "Ly": 400}, "cells": {"N": 896}})  # R 8, lambda 4: P = 41
    per_cell = estimate_run_bytes(s) / 896
    assert 36e3 < per_cell < 40e3  # docs/BENCHMARKS.md: ~38 KB per cell


def test_memory_estimate_of_a_run_whose_patches_may_grow_is_that_of_the_widest():
    def scene(**cells):
        return validate_scene({"lattice": {"Lx": 400, "Ly": 400}, "cells": {"N": 896, **cells}})

    assert estimate_run_bytes(scene(patch_max=49)) == estimate_run_bytes(scene(patch=49)) > estimate_run_bytes(scene())


def _device_bytes(*objects) -> int:
    """Bytes of the distinct Warp arrays held by ``objects`` and by their attributes, two levels deep."""
    seen, total = set(), 0

    def visit(o, depth):
        nonlocal total
        if isinstance(o, wp.array):
            if o.ptr not in seen:
                seen.add(o.ptr)
                total += o.capacity
        elif isinstance(o, (list, tuple)):
            for x in o:
                visit(x, depth)
        elif depth < 2 and hasattr(o, "__dict__"):
            for x in vars(o).values():
                visit(x, depth + 1)

    for o in objects:
        visit(o, 0)
    return total


@pytest.mark.parametrize("integrator, deterministic", [("heun", False), ("rkl2", False), ("heun", True)])
def test_memory_estimate_counts_what_a_run_allocates(integrator, deterministic):
    s = validate_scene({"lattice": {"Lx": 100, "Ly": 100}, "cells": {"N": 56},
                        "numerics": {"integrator": integrator, "deterministic": deterministic}})
    sim = Simulation.seeded(56, 100, 100, driver.params_from_scene(s), device="cpu")
    sim.step(1)  # the workspace holds all it will: the state, the stepper's buffers and its lattice sums
    allocated = _device_bytes(sim.state, sim.stepper.ws)
    assert abs(estimate_run_bytes(s) - allocated) < 0.02 * allocated


def test_pack_batches_capacity_signature_order():
    runs = expand_sweep(loads_scene('[sweep]\nreplicas = 3\n"model.zeta" = [0.0, 0.01, 0.02]\n'))
    size = estimate_run_bytes(runs[0].scene)
    batches = pack_batches(runs, capacity=2 * size)
    # zeta = 0 compiles a different kernel (no active term): never batched with zeta != 0
    for b in batches:
        assert len(b) <= 2 and len({batch_signature(r.scene) for r in b}) == 1
    assert [r.id for b in batches for r in b] == sorted((r.id for r in runs), key=[r.id for r in runs].index)
    assert sum(len(b) for b in batches) == 9
    assert all(len(b) == 1 for b in pack_batches(runs, capacity=10 * size, max_runs=1))
    big = pack_batches(runs, capacity=100 * size)
    assert [len(b) for b in big] == [3, 6]
    assert [len(b) for b in pack_batches(runs, capacity=1)] == [1] * 9  # too big: one per batch


def test_device_for_worker():
    assert [device_for_worker("cuda", i, 4) for i in range(6)] == ["cuda:0", "cuda:1", "cuda:2", "cuda:3", "cuda:0", "cuda:1"]
    assert device_for_worker("auto", 1, 2) == "cuda:1"
    assert device_for_worker("auto", 1, 0) == "cpu"
    assert device_for_worker("cuda:3", 0, 4) == "cuda:3"
    assert device_for_worker("cpu", 5, 4) == "cpu"
    assert device_for_worker(None, 2, 4) is None
    assert device_for_worker("cuda", None, 4) == "cuda"
    assert [worker_index(n) for n in (0, 3, "7", "SLURMCluster-12-1", "tcp://x", None)] == [0, 3, 7, 1, None, None]


# --------------------------------------------------------------------------- running


def final(store):
    return load_checkpoint(os.path.join(store, "checkpoints"))


def assert_same(a, b):
    (xa, ma), (xb, mb) = final(a), final(b)
    assert ma["step"] == mb["step"] == 20
    assert set(xa) == set(xb)
    for k in xa:
        np.testing.assert_array_equal(xa[k], xb[k], err_msg=k)  # bit for bit


@pytest.fixture(scope="module")
def inprocess(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("sweep") / "inproc")
    m = run_sweep(tiny(), out, log=None)
    return out, m


def test_inprocess_sweep(inprocess):
    out, m = inprocess
    ids = [r.id for r in expand_sweep(tiny())]
    assert ids == ["zeta=0.01_r0", "zeta=0.01_r1", "zeta=0.02_r0", "zeta=0.02_r1"]
    disk = json.load(open(os.path.join(out, "sweep.json")))
    assert disk["format"] == "warpcell-sweep" and not disk["interrupted"]
    assert [r["id"] for r in disk["runs"]] == ids
    assert all(r["status"] == "done" and r["action"] == "started" and r["step"] == 20 for r in disk["runs"])
    assert disk["runs"][3]["params"] == {"model.zeta": 0.02} and disk["runs"][3]["seed"] == 8
    for rid in ids:
        store = os.path.join(out, f"{rid}.zarr")
        assert store_state(store, next(r.scene for r in expand_sweep(tiny()) if r.id == rid)) == ("complete", 20)
    # replicas differ (seeds), parameters differ
    a = final(os.path.join(out, "zeta=0.01_r0.zarr"))[0]["phi"]
    assert not np.array_equal(a, final(os.path.join(out, "zeta=0.01_r1.zarr"))[0]["phi"])
    # the same as a plain driver run of that scene
    run = expand_sweep(tiny())[2]
    solo = os.path.join(os.path.dirname(out), "solo.zarr")
    sim = driver.start(run.scene, solo)
    assert driver.run_to_end(sim, run.scene)
    stored = final(os.path.join(out, f"{run.id}.zarr"))[0]
    for k, v in sim.checkpoint_arrays().items():
        np.testing.assert_array_equal(stored[k], v, err_msg=k)


def test_dask_localcluster_matches_inprocess(inprocess, tmp_path):
    distributed = pytest.importorskip("distributed")
    out, _ = inprocess
    dout = str(tmp_path / "dask")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        m = run_sweep(tiny(), dout, client=client, log=None, max_batch=2, capacity=1 << 40)
        workers = {r["device"] for r in m["runs"]}
    assert workers == {"cpu"}
    assert all(r["status"] == "done" and r["action"] == "started" for r in m["runs"])
    for r in m["runs"]:
        assert_same(os.path.join(out, r["store"]), os.path.join(dout, r["store"]))


def test_resume_runs_only_the_missing(inprocess, tmp_path):
    out, _ = inprocess
    part = str(tmp_path / "part")
    shutil.copytree(out, part)
    runs = {r.id: r for r in expand_sweep(tiny())}
    # one run never started; one killed mid-run (checkpoint at step 15, frames beyond it)
    shutil.rmtree(os.path.join(part, "zeta=0.02_r0.zarr"))
    killed = os.path.join(part, "zeta=0.01_r1.zarr")
    shutil.rmtree(killed)
    sc = runs["zeta=0.01_r1"].scene
    sim = driver.start(sc, killed)
    sim.run(17)  # checkpoint at 15, frames at 15 and 16 (lost work)
    assert store_state(killed, sc) == ("partial", 15)
    untouched = {rid: os.stat(os.path.join(part, f"{rid}.zarr", "checkpoints", "LATEST")).st_mtime_ns
                 for rid in ("zeta=0.01_r0", "zeta=0.02_r1")}
    m = run_sweep(tiny(), part, log=None)
    actions = {r["id"]: r["action"] for r in m["runs"]}
    assert actions == {"zeta=0.01_r0": None, "zeta=0.01_r1": "resumed", "zeta=0.02_r0": "started", "zeta=0.02_r1": None}
    assert all(r["status"] == "done" for r in m["runs"])
    for rid, t in untouched.items():
        assert os.stat(os.path.join(part, f"{rid}.zarr", "checkpoints", "LATEST")).st_mtime_ns == t
    for rid in runs:
        assert_same(os.path.join(out, f"{rid}.zarr"), os.path.join(part, f"{rid}.zarr"))
    # a third time: nothing to do
    m = run_sweep(tiny(), part, log=None)
    assert all(r["action"] is None and r["status"] == "done" for r in m["runs"])


def test_mismatched_or_foreign_store_refused_before_running(inprocess, tmp_path):
    from warpcell.errors import StoreError

    out, _ = inprocess
    other = str(tmp_path / "other")
    shutil.copytree(out, other)
    changed = apply_overrides(tiny(), ["model.gamma=0.06"])
    with pytest.raises(StoreError, match="different scene"):
        run_sweep(changed, other, log=None)
    os.makedirs(tmp_path / "foreign" / "zeta=0.01_r0.zarr")
    (tmp_path / "foreign" / "zeta=0.01_r0.zarr" / "notes.txt").write_text("mine")
    with pytest.raises(StoreError, match="not a warpcell trajectory"):
        run_sweep(tiny(), str(tmp_path / "foreign"), log=None)


def test_cli_sweep(tmp_path, capsys):
    from warpcell.cli import main

    scene = tmp_path / "tiny.toml"
    scene.write_text(TINY)
    out = str(tmp_path / "cli")
    assert main(["sweep", str(scene), "--out", out, "--set", "sweep.replicas=1", "--quiet"]) == 0
    assert sorted(os.listdir(out)) == ["sweep.json", "zeta=0.01_r0.zarr", "zeta=0.02_r0.zarr"]
    assert main(["sweep", str(scene), "--out", out, "--set", "sweep.replicas=1"]) == 0
    assert "2 runs, 2 complete, 0 to run" in capsys.readouterr().out
    assert main(["sweep", str(scene), "--out", out, "--set", "sweep.model.zeat=[1]"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "did you mean 'model.zeta'" in err
    assert main(["run", str(scene), "--out", str(tmp_path / "x.zarr")]) == 2
    assert "warpcell sweep" in capsys.readouterr().err
