#!/usr/bin/env bash
# Session 24, call A (after scripts/stage_site.sh's two staging calls; run from a tree with kernels/ copied into
# warpcell/kernels), most wanted first, as the device time left may cut it short: the gather probe at 14 336 cells,
# the L2 ceiling at P = 49 with its sector split, the probe at 114 688 cells, then the rest of session 23's call A.
set -uo pipefail
export PYTHONPATH=/tmp/site:$PWD
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
python3 -c "import warp; print('warp', warp.__version__)" | tee -a "$OUT/gpu.txt"
probe() {
  timeout 150 python3 scripts/gather_probe.py --cells $1 2>&1 | grep -v "^Module\|^Warp " | tee "$OUT/gather_$1.log"
}
ceiling() {
  timeout 150 python3 scripts/l2_ceiling.py --cells $1 --csv "$OUT/ncu_$1.csv" 2>&1 | grep -v "^Module\|^Warp " | tee "$OUT/l2_$1.log"
}
probe 14336
ceiling 14336
probe 114688
timeout 90 python3 scripts/run_timing.py paper --device cuda --profile-start --set numerics.integrator=rkl2 \
  --set numerics.stages=5 --set numerics.dt=2 2>&1 | grep -v "^Module" | tee "$OUT/run_timing.log"
ceiling 114688
