#!/usr/bin/env bash
# Session 24, call A (after scripts/stage_site.sh's two staging calls; run from a tree with kernels/ copied into
# warpcell/kernels): the gather probe (tissue sums per site from tile lists vs the engine's per-node scatter) at
# 14 336 and 114 688 cells, then session 23's call A (the L2 ceiling at P = 49 with its sector split, the paper run's
# start, a per-kernel bench).
set -uo pipefail
export PYTHONPATH=/tmp/site:$PWD
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
python3 -c "import warp; print('warp', warp.__version__)" | tee -a "$OUT/gpu.txt"
for n in 14336 114688; do
  timeout 120 python3 scripts/gather_probe.py --cells $n 2>&1 | grep -v "^Module\|^Warp " | tee "$OUT/gather_$n.log"
done
bash docs/results/session23-prepared/call-a.sh
