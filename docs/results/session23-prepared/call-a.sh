#!/usr/bin/env bash
# Session 23, call A, prepared and not run (after scripts/stage_site.sh's two staging calls; run from a tree with kernels/ copied into
# warpcell/kernels): the L2 ceiling of a Heun step at the paper preset's patch (49), where the paper run's start goes
# at P = 49, and a per-kernel profile; most wanted first, as the device time left may cut it short.
set -uo pipefail
export PYTHONPATH=/tmp/site:$PWD
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
python3 -c "import warp; print('warp', warp.__version__)" | tee -a "$OUT/gpu.txt"
ceiling() {
  timeout 150 python3 scripts/l2_ceiling.py --cells $1 --csv "$OUT/ncu_$1.csv" 2>&1 | grep -v "^Module\|^Warp " | tee "$OUT/l2_$1.log"
}
ceiling 14336
grep -q "L2's peak" "$OUT/l2_14336.log" || timeout 150 ncu --profile-from-start off --clock-control none \
  --section SpeedOfLight --section MemoryWorkloadAnalysis python3 scripts/profile_step.py --cells 14336 > "$OUT/ncu_14336.log" 2>&1
timeout 90 python3 scripts/run_timing.py paper --device cuda --profile-start --set numerics.integrator=rkl2 \
  --set numerics.stages=5 --set numerics.dt=2 2>&1 | grep -v "^Module" | tee "$OUT/run_timing.log"
ceiling 114688
timeout 120 python3 scripts/bench.py --device cuda --cells 896 14336 --profile --csv "$OUT/bench.csv" 2>&1 \
  | grep -v "^Module" | tee "$OUT/bench.log"
