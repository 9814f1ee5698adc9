"""Kill -9 trials for checkpoint writes (used by tests/test_checkpoint.py and
scripts/kill_checkpoint_trials.py).

As a script: ``python tests/ckpt_kill.py DIR`` saves checkpoints k = 0, 1, 2, ... into DIR
forever, printing ``ready`` once and ``saved k`` after each save returns.
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
import time

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
N, P = 24, 31


def content(k: int) -> tuple[dict, dict]:
    """Arrays and meta of checkpoint k (known content derived from k)."""
    phi = (np.arange(N * P * P, dtype=np.float32).reshape(N, P, P) * 1e-3 + k).astype(np.float32)
    origins = (np.arange(2 * N, dtype=np.int32).reshape(N, 2) + k).astype(np.int32)
    theta = np.linspace(0.0, 1.0, N) + 0.001 * k
    meta = {"step": k, "time": 0.5 * k, "scene": {"run": {"seed": k}}, "dtype": "float32"}
    return {"phi": phi, "origins": origins, "theta": theta}, meta


def check(arrays: dict, meta: dict) -> int:
    """Assert that a loaded checkpoint matches its own step; return the step."""
    k = meta["step"]
    want, wmeta = content(k)
    assert meta == wmeta, (meta, wmeta)
    assert set(arrays) == set(want)
    for name, a in want.items():
        assert arrays[name].dtype == a.dtype and np.array_equal(arrays[name], a), name
    return k


def writer(directory: str) -> None:
    sys.path.insert(0, REPO)
    import zarr  # noqa: F401  (import before "ready": the kill window covers the saves only)
    import zarr.codecs  # noqa: F401
    import zarr.storage  # noqa: F401

    from warpcell.checkpoint import save_checkpoint

    print("ready", flush=True)
    k = 0
    while True:
        arrays, meta = content(k)
        save_checkpoint(directory, arrays, meta)
        print(f"saved {k}", flush=True)
        k += 1


def run_trial(directory: str, rng: random.Random, min_delay: float = 0.05, max_delay: float = 0.7) -> dict:
    """Start a writer, SIGKILL it after a random delay, load and verify. Returns a record."""
    sys.path.insert(0, REPO)
    from warpcell.checkpoint import list_checkpoints, load_checkpoint, save_checkpoint
    from warpcell.errors import StoreError

    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, os.path.abspath(__file__), directory],
                            stdout=subprocess.PIPE, text=True, env=env, cwd=REPO)
    line = proc.stdout.readline()
    assert line.strip() == "ready", line
    delay = rng.uniform(min_delay, max_delay)
    time.sleep(delay)
    proc.kill()  # SIGKILL
    out, _ = proc.communicate()
    saved = [int(l.split()[1]) for l in out.splitlines() if l.startswith("saved ")]
    last = saved[-1] if saved else None
    try:
        arrays, meta = load_checkpoint(directory)
    except StoreError as e:
        # only acceptable when no save had returned before the kill
        assert last is None, f"lost checkpoint {last}: {e}"
        return {"delay": delay, "last": None, "loaded": None}
    k = check(arrays, meta)
    # LATEST is replaced before save_checkpoint returns, so nothing completed is lost;
    # the one in flight may have been committed just before the kill.
    if last is not None:
        assert last <= k <= last + 1, (last, k)
    else:
        assert k == 0, k
    # the directory stays usable: a new save succeeds and cleans up leftovers
    arrays2, meta2 = content(k + 1)
    save_checkpoint(directory, arrays2, meta2)
    assert check(*load_checkpoint(directory)) == k + 1
    names = os.listdir(directory)
    assert len(list_checkpoints(directory)) <= 2, names
    assert not [n for n in names if n.endswith(".tmp") or n.startswith(".trash-")], names
    return {"delay": delay, "last": last, "loaded": k}


if __name__ == "__main__":
    writer(sys.argv[1])
