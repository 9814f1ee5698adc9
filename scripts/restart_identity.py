"""Is a killed-and-resumed run identical to one that never stopped?  And are two runs identical?

    python scripts/restart_identity.py [--scene paper] [--t-run 100] [--device cuda] [--deterministic]

Three runs of one scene, each through the CLI in its own process: A and A' run straight through;
K is SIGKILLed after a random delay and then resumed (``warpcell resume``) from its last
checkpoint. Every frame of every field and the final checkpoint are compared bit for bit.
On CUDA the float atomics on the lattice are applied in any order, so without
``numerics.deterministic`` even A and A' may differ; with it, all three must be equal.
Prints one line per comparison and the wall time of the straight runs (the mode's cost).
"""

from __future__ import annotations

import argparse
import os
import random
import subprocess
import sys
import tempfile
import time

import numpy as np
import zarr

from warpcell.checkpoint import load_checkpoint


def cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "warpcell", *args]


def arrays_of(store: str) -> dict[str, np.ndarray]:
    """Every array of a trajectory store plus the final checkpoint's arrays."""
    out = {}

    def walk(group, prefix):
        for name, arr in group.arrays():
            out[prefix + name] = arr[...]
        for name, sub in group.groups():
            walk(sub, prefix + name + "/")

    walk(zarr.open_group(store, mode="r"), "")
    ckpt, meta = load_checkpoint(os.path.join(store, "checkpoints"))
    out.update({f"checkpoint/{k}": v for k, v in ckpt.items()})
    out["checkpoint/step"] = np.array(meta["step"])
    return out


def first_checkpoint_after_start(store: str) -> bool:
    try:
        return load_checkpoint(os.path.join(store, "checkpoints"))[1]["step"] > 0
    except Exception:  # not written yet, or being written
        return False


def compare(a: str, b: str) -> tuple[bool, float]:
    """(bitwise equal, largest absolute difference over all float arrays)."""
    x, y = arrays_of(a), arrays_of(b)
    if x.keys() != y.keys():
        return False, float("inf")
    equal, worst = True, 0.0
    for k in x:
        if x[k].shape != y[k].shape:
            return False, float("inf")
        if not np.array_equal(x[k], y[k], equal_nan=x[k].dtype.kind == "f"):
            equal = False
            if x[k].dtype.kind == "f":
                worst = max(worst, float(np.nanmax(np.abs(x[k].astype(float) - y[k].astype(float)))))
    return equal, worst


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="paper")
    ap.add_argument("--t-run", type=float, default=100.0)
    ap.add_argument("--device", default="auto")
    ap.add_argument("--deterministic", action="store_true")
    ap.add_argument("--seed", type=int, default=7, help="seed of the kill delay")
    a = ap.parse_args()
    sets = ["--set", f"run.t_run={a.t_run}", "--set", f"numerics.deterministic={'true' if a.deterministic else 'false'}",
            "--set", "output.frame_every=10", "--set", "output.checkpoint_every=20", "--set", "run.t_relax=20"]
    with tempfile.TemporaryDirectory() as d:
        walls = []
        for name in ("A", "A2"):
            t0 = time.perf_counter()
            subprocess.run(cli("run", a.scene, "--out", f"{d}/{name}", "--device", a.device, "--quiet", *sets), check=True)
            walls.append(time.perf_counter() - t0)
        p = subprocess.Popen(cli("run", a.scene, "--out", f"{d}/K", "--device", a.device, "--quiet", *sets))
        t0 = time.perf_counter()
        while p.poll() is None and not first_checkpoint_after_start(f"{d}/K"):
            time.sleep(0.05)
        time.sleep(random.Random(a.seed).uniform(0.1, 0.4) * walls[1])
        delay = time.perf_counter() - t0
        if p.poll() is not None:
            print("the run K ended before it could be killed: raise --t-run")
            return 1
        p.kill()
        p.wait()
        killed_at = load_checkpoint(f"{d}/K/checkpoints")[1]["step"]
        subprocess.run(cli("resume", f"{d}/K", "--device", a.device, "--quiet"), check=True)
        mode = "deterministic" if a.deterministic else "default"
        print(f"scene {a.scene}, t_run {a.t_run:g}, device {a.device}, mode {mode}: straight runs {walls[0]:.1f} s, {walls[1]:.1f} s "
              f"(incl. start-up and relaxation); K killed after {delay:.1f} s, resumed from step {killed_at}")
        ok = True
        for x, y, what in (("A", "A2", "rerun"), ("A", "K", "kill -9 + resume")):
            equal, worst = compare(f"{d}/{x}", f"{d}/{y}")
            print(f"  {what:18s} bit-identical: {equal}  max |diff| {worst:.3g}")
            ok &= equal
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
