"""The driver end to end: restarts are bit-exact on CPU, kills lose nothing, bad input exits 2, blow-ups exit 3."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from warpcell import driver
from warpcell.checkpoint import load_checkpoint
from warpcell.scene import scene_to_toml, validate_scene
from warpcell.trajectory import STRESS_FIELDS, open_trajectory

SMALL = {
    "lattice": {"Lx": 48, "Ly": 48},
    "cells": {"N": 9},
    "model": {"R": 5.0, "lambda": 2.0, "zeta": 0.03, "K": 0.01, "J": 0.02},
    "numerics": {"dt": 0.1},
    "run": {"t_relax": 2.0, "t_run": 20.0, "device": "cpu"},
    "output": {"frame_every": 2.0, "checkpoint_every": 5.0},
}


def small_scene(**run):
    raw = {k: dict(v) for k, v in SMALL.items()}
    raw["run"].update(run)
    return validate_scene(raw)


def final_state(store):
    arrays, meta = load_checkpoint(os.path.join(store, "checkpoints"))
    return arrays, meta


def cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "warpcell", *args], capture_output=True, text=True, **kw)


def assert_same_run(a, b):
    (xa, ma), (xb, mb) = final_state(a), final_state(b)
    assert ma["step"] == mb["step"]
    for name in xa:
        np.testing.assert_array_equal(xa[name], xb[name], err_msg=name)  # bit for bit
    ta, tb = open_trajectory(a), open_trajectory(b)
    np.testing.assert_array_equal(ta.step, tb.step)
    for name in ("phi_sum", "vx", "Qxy"):
        np.testing.assert_array_equal(ta.field(name, slice(None)), tb.field(name, slice(None)))
    np.testing.assert_array_equal(ta.cell("theta", slice(None)), tb.cell("theta", slice(None)))


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    store = str(tmp_path_factory.mktemp("straight") / "run.zarr")
    scene = small_scene()
    sim = driver.start(scene, store)
    assert driver.run_to_end(sim, scene)
    return store, scene


def stop_and_resume(scene, store, checks=7, **resume):
    """A new run stopped at its 7th (``checks``) check (an arbitrary check boundary, not a checkpoint one),
    checkpointed there and resumed (``driver.resume``'s keywords ``resume``): the resumed simulation and its scene."""
    sim = driver.start(scene, store)
    calls = {"n": 0}

    def stop_after_a_while():
        calls["n"] += 1
        return calls["n"] == checks

    sim_done = sim.run(200, stop=stop_after_a_while)
    assert not sim_done
    driver.write_checkpoints(sim)
    del sim
    return driver.resume(store, **resume)


def test_clean_stop_and_resume_is_bit_exact(straight, tmp_path):
    ref, scene = straight
    store = str(tmp_path / "run.zarr")
    sim2, scene2 = stop_and_resume(scene, store)
    assert sim2.step_count == 70
    assert driver.run_to_end(sim2, scene2)
    assert_same_run(ref, store)


def test_a_run_without_stress_stores_the_rest_and_resumes(straight, tmp_path):
    """``output.stress = false``: the store lacks sigma_*, holds the other fields as the full run does, and the
    full run's stress is -P I - zeta Q of its own pressure and Q (docs/FORMAT.md's rebuild), which the lean store's
    ``field`` and ``to_xarray`` give; a stop and resume of such a run continues it bit for bit."""
    ref, scene = straight
    lean = validate_scene({**{k: dict(v) for k, v in scene.items()}, "output": {**scene["output"], "stress": False}})
    store = str(tmp_path / "lean.zarr")
    sim2, scene2 = stop_and_resume(lean, store)
    assert driver.run_to_end(sim2, scene2)
    full, lean_t = open_trajectory(ref), open_trajectory(store)
    assert lean_t.field_names == ("phi_sum", "Qxx", "Qxy", "vx", "vy", "pressure")
    np.testing.assert_array_equal(lean_t.step, full.step)
    for name in lean_t.field_names:
        np.testing.assert_array_equal(lean_t.field(name, slice(None)), full.field(name, slice(None)), err_msg=name)
    zeta = scene["model"]["zeta"]
    p, qxx, qxy = (full.field(n, slice(None)).astype(np.float64) for n in ("pressure", "Qxx", "Qxy"))
    for name, rebuilt in (("sigma_xx", -p - zeta * qxx), ("sigma_xy", -zeta * qxy), ("sigma_yy", -p + zeta * qxx)):
        stored = full.field(name, slice(None))
        np.testing.assert_allclose(stored, rebuilt, rtol=0, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(lean_t.field(name, slice(None)), stored, rtol=0, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(lean_t.field(name, 3), stored[3], rtol=0, atol=1e-6, err_msg=name)
    with pytest.raises(KeyError, match="no field 'sigma_zz'"):
        lean_t.field("sigma_zz")
    lean_ds, full_ds = lean_t.to_xarray(), full.to_xarray()
    for name in STRESS_FIELDS:  # lazily rebuilt there, as field does
        np.testing.assert_array_equal(lean_ds[name].values, lean_t.field(name, slice(None)), err_msg=name)
        assert lean_ds[name].dtype == full_ds[name].dtype and lean_ds[name].dims == full_ds[name].dims


def test_a_new_store_has_room_for_its_run_from_the_start(tmp_path):
    """driver.start makes the arrays as long as the run's frames (0, 2, ..., 20: eleven), so the writer never
    resizes them while it runs; readers see only the complete frames, and a run that stops early is trimmed."""
    from test_trajectory import array_lengths

    scene, store = small_scene(), str(tmp_path / "run.zarr")
    sim = driver.start(scene, store)
    assert array_lengths(store) == {11} and len(open_trajectory(store)) == 1
    assert driver.run_to_end(sim, scene)
    assert array_lengths(store) == {11} and len(open_trajectory(store, verify=True)) == 11
    stopped = str(tmp_path / "stopped.zarr")
    sim = driver.start(scene, stopped)
    assert not sim.run(200, stop=lambda: sim.step_count >= 60)
    driver.write_checkpoints(sim)
    assert array_lengths(stopped) == {len(open_trajectory(stopped))} == {4}  # frames at t = 0, 2, 4, 6


def test_kill_minus_nine_and_resume_is_bit_exact(straight, tmp_path):
    ref, scene = straight
    path = tmp_path / "scene.toml"
    path.write_text(scene_to_toml(scene))
    store = str(tmp_path / "killed.zarr")
    proc = subprocess.Popen([sys.executable, "-m", "warpcell", "run", str(path), "--out", store, "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpts = os.path.join(store, "checkpoints")
    deadline = time.time() + 120
    while time.time() < deadline and not (os.path.isdir(ckpts) and len([d for d in os.listdir(ckpts) if d.startswith("ckpt")]) >= 2):
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    _, meta = final_state(store)
    assert meta["step"] < 200, "the run should have been killed before its end"
    every = driver.steps_of(scene, scene["output"]["frame_every"], "frame_every")
    assert open_trajectory(store).step[-1] >= meta["step"] - meta["step"] % every  # the checkpoint's frames are stored
    assert _writer_exits(proc.pid), "the killed run's writer process outlived it"
    r = cli("resume", store, "--quiet")
    assert r.returncode == 0, r.stderr
    assert_same_run(ref, store)


def _writer_exits(parent: int, seconds: float = 5.0) -> bool:
    """Whether the writer process of ``parent`` (``warpcell.writer_process``) is gone within ``seconds``."""
    def alive():
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    argv = f.read().split(b"\0")
            except OSError:
                continue
            if b"warpcell.writer_process" in argv and str(parent).encode() in argv:
                return True
        return False

    deadline = time.time() + seconds
    while alive():
        if time.time() > deadline:
            return False
        time.sleep(0.05)
    return True


def test_sigint_writes_checkpoint_and_exits_130(tmp_path):
    scene = small_scene(t_run=2000.0)
    path = tmp_path / "scene.toml"
    path.write_text(scene_to_toml(scene))
    store = str(tmp_path / "int.zarr")
    proc = subprocess.Popen([sys.executable, "-m", "warpcell", "run", str(path), "--out", store, "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    while not os.path.isdir(os.path.join(store, "checkpoints")):
        time.sleep(0.05)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "warpcell resume" in err
    _, meta = final_state(store)
    assert 0 < meta["step"] < 20000
    assert open_trajectory(store).step[-1] <= meta["step"]


def test_blow_up_exits_3_and_keeps_good_frames_and_checkpoint(tmp_path):
    """dt = 2 is 1.6x the explicit limit 1/(8 gamma lambda) = 1.25: the run must stop, not write garbage."""
    path = tmp_path / "boom.toml"
    path.write_text(scene_to_toml(small_scene()))
    store = str(tmp_path / "boom.zarr")
    r = cli("run", str(path), "--out", store, "--quiet", "--set", "numerics.dt=2.0", "--set", "run.t_relax=0",
            "--set", "run.t_run=400", "--set", "output.checkpoint_every=4")
    assert r.returncode == 3, r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert "blow-up" in line and "cell" in line and "reduce dt" in line
    traj = open_trajectory(store)
    assert traj.n_frames >= 1
    assert np.all(np.isfinite(traj.field("phi_sum", slice(None))))
    arrays, meta = final_state(store)
    assert np.all(np.isfinite(arrays["phi"])) and np.all(np.abs(arrays["phi"]) < 1.5)
    assert meta["step"] <= traj.step[-1]


@pytest.mark.parametrize("content,match", [
    ("[model]\nlamda = 2\n", "lambda"),
    ("[lattice]\nLx = -4\n", "lattice.Lx"),
    ("\x00\x01garbage\xff", "scene"),
])
def test_bad_scene_exits_2_with_one_line(tmp_path, content, match):
    path = tmp_path / "bad.toml"
    path.write_bytes(content.encode("latin-1"))
    r = cli("run", str(path), "--out", str(tmp_path / "x.zarr"))
    assert r.returncode == 2
    lines = [l for l in r.stderr.splitlines() if l.startswith("warpcell:")]
    assert len(lines) == 1 and match in lines[0] and "Traceback" not in r.stderr
    assert not (tmp_path / "x.zarr").exists()


def test_existing_store_is_not_overwritten(straight, tmp_path):
    ref, scene = straight
    before = open_trajectory(ref).n_frames
    path = tmp_path / "scene.toml"
    path.write_text(scene_to_toml(scene))
    r = cli("run", str(path), "--out", ref)
    assert r.returncode == 2 and "resume" in r.stderr
    assert open_trajectory(ref).n_frames == before


def test_resume_of_foreign_store_exits_2(tmp_path):
    import zarr

    zarr.open_group(str(tmp_path / "foreign.zarr"), mode="w").create_array("a", shape=(3,), dtype="f4")
    r = cli("resume", str(tmp_path / "foreign.zarr"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    r = cli("info", str(tmp_path / "missing.zarr"))
    assert r.returncode == 2


def test_info_and_scenes(straight):
    ref, _ = straight
    r = cli("info", ref)
    assert r.returncode == 0 and "frames     11 complete" in r.stdout
    r = cli("scenes")
    assert r.returncode == 0 and "paper" in r.stdout and "bend" in r.stdout


def test_resume_on_wider_patches_keeps_every_cell_and_goes_on(tmp_path):
    """After a stop at a patch edge a run goes on with wider patches: every phi_i is unchanged on the lattice (the
    new nodes are 0), so the phi-made fields are the same bit for bit (the forces are not: the nodes just outside
    the old edge now carry a gradient), the run reaches its end, and its later checkpoints record the new patch."""
    from warpcell.parameters import from_mapping
    from warpcell.simulation import Simulation

    scene = small_scene()
    store = str(tmp_path / "wide.zarr")
    model, numerics = from_mapping(driver.params_from_scene(scene))
    P = numerics.patch_size(model)
    wide, wide_scene = stop_and_resume(scene, store, patch=P + 4)
    assert wide.state.patch == P + 4 and wide_scene["cells"]["patch"] == P + 4
    arrays, _ = final_state(store)  # the checkpoint it resumed from, on the old patches
    narrow = Simulation.from_patches(arrays["phi"], arrays["origin"], arrays["theta"], model, numerics, 48, 48)
    assert narrow.state.patch == P
    a, b = narrow.tissue_fields(), wide.tissue_fields()
    for name in ("phi_sum", "Qxx", "Qxy", "pressure"):
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    np.testing.assert_array_equal(narrow.cell_series()["area"], wide.cell_series()["area"])
    assert driver.run_to_end(wide, wide_scene)
    arrays, meta = final_state(store)
    assert arrays["phi"].shape[1:] == (P + 4, P + 4) and meta["scene"]["cells"]["patch"] == P + 4
    assert meta["step"] == 200 and open_trajectory(store).step[-1] == 200


def test_a_run_whose_patches_grow_resumes_bit_exact_before_and_after_the_growth(tmp_path):
    """``cells.patch_max``: 19 x 19 patches grow to 23 at step 60 (its 6th check), during the run. Stopped at step
    40 and resumed, the run grows at the same step; stopped at 120, it resumes on the grown patches, which its
    checkpoint records. Both end bit for bit as the run that never stopped."""
    raw = {k: dict(v) for k, v in SMALL.items()}
    raw["cells"].update(patch=19, patch_max=31)
    scene = validate_scene(raw)
    straight = str(tmp_path / "straight.zarr")
    sim = driver.start(scene, straight)
    grown = []
    sim.add_callback(lambda s: grown.append(s.step_count) if s.patch == 23 and not grown else None, 10)
    assert driver.run_to_end(sim, scene)
    assert sim.patch == 23 and grown == [60]
    for checks, patch_at_resume in ((4, 19), (12, 23)):
        store = str(tmp_path / f"stopped{checks}.zarr")
        resumed, resumed_scene = stop_and_resume(scene, store, checks=checks)
        assert resumed.patch == patch_at_resume and resumed_scene["cells"]["patch"] == patch_at_resume
        assert driver.run_to_end(resumed, resumed_scene)
        assert_same_run(straight, store)
        arrays, meta = final_state(store)
        assert arrays["phi"].shape[1:] == (23, 23) and meta["scene"]["cells"]["patch"] == 23


def test_a_checkpoint_scene_from_before_patch_max_resumes_on_patches_that_never_grow():
    old = small_scene()
    del old["cells"]["patch_max"]  # as stores written before session 40 hold it
    assert driver.params_from_scene(old)["patch_max"] == 0


def test_resume_refuses_to_narrow_the_patches(tmp_path):
    scene = small_scene(t_run=4.0)
    store = str(tmp_path / "narrow.zarr")
    sim = driver.start(scene, store)
    assert driver.run_to_end(sim, scene)
    del sim
    before = sorted(os.listdir(os.path.join(store, "checkpoints")))
    P = final_state(store)[0]["phi"].shape[1]
    for bad in (P - 2, P + 1):
        r = cli("resume", store, "--patch", str(bad))
        assert r.returncode == 2 and "Traceback" not in r.stderr and "widen" in r.stderr.splitlines()[-1], r.stderr
    assert sorted(os.listdir(os.path.join(store, "checkpoints"))) == before


def test_the_command_leaves_a_complete_store_as_it_exits_without_teardown(straight, tmp_path):
    """``warpcell run`` ends its process with ``os._exit`` (``cli.entry``): the writer child must have stored every
    frame and checkpoint first, so the command's store is the in-process run's, bit for bit."""
    ref, scene = straight
    path = tmp_path / "scene.toml"
    path.write_text(scene_to_toml(scene))
    store = str(tmp_path / "cli.zarr")
    r = cli("run", str(path), "--out", store, "--quiet")
    assert r.returncode == 0, r.stderr
    assert r.stdout.rstrip().endswith(f"trajectory in {store}")  # printed before the exit, not lost with it
    assert_same_run(ref, store)


def test_a_new_run_leaves_zarr_to_the_writer_processes(tmp_path):
    """The simulation's process of ``warpcell run`` never imports zarr (its import would be start-up time):
    the writer's children create the store and store every frame and checkpoint; the store is complete."""
    store = tmp_path / "run.zarr"
    code = ("import sys; sys.path.insert(0, 'tests'); from test_driver import small_scene; from warpcell import driver;"
            f"scene = small_scene(); sim = driver.start(scene, {str(store)!r}); assert driver.run_to_end(sim, scene);"
            "assert 'zarr' not in sys.modules, 'imported zarr'")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=os.path.dirname(os.path.dirname(__file__)))
    assert done.returncode == 0, done.stderr[-2000:]
    scene = small_scene()
    frames = driver.steps_of(scene, scene["run"]["t_run"], "") // driver.steps_of(scene, scene["output"]["frame_every"], "")
    assert len(open_trajectory(str(store), verify=True)) == frames + 1
    arrays, meta = final_state(str(store))
    assert meta["step"] == driver.steps_of(scene, scene["run"]["t_run"], "")


def test_a_store_the_writer_cannot_create_fails_start_with_its_own_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OSError):
        driver.start(small_scene(), str(blocker / "run.zarr"))  # a file where the store's parent should be
    done = cli("run", "bend", "--out", str(blocker / "run.zarr"))
    lines = [l for l in done.stderr.splitlines() if l.startswith("warpcell:")]
    assert done.returncode == 2 and len(lines) == 1 and "Not a directory" in lines[0] and "Traceback" not in done.stderr
