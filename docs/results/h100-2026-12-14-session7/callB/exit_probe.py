"""Where a CLI run's exit goes on the GPU host: the writer's close, then the process's own teardown."""
import os, sys, time
from warpcell import cli, output
mode = sys.argv[1]
rc = cli.main(["run", "paper", "--out", f"/tmp/probe_{mode}.zarr", "--overwrite", "--quiet", "--device", "cuda",
               "--set", "run.t_run=200"])
t = time.perf_counter()
output._close_writer(); output._WRITER = None
print(f"{mode}: writer closed in {time.perf_counter() - t:.3f} s; exiting at {time.time():.3f}", flush=True)
if mode == "osexit":
    os._exit(rc)
sys.exit(rc)
