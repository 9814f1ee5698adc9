#!/usr/bin/env bash
# Session 26's GPU call (after scripts/stage_site.sh's two staging calls; run from a tree with kernels/ copied into
# warpcell/kernels), most wanted first: deterministic mode's new fixed-point lattice sums checked on CUDA (the
# determinism tests, then kill -9 + resume of the paper scene bit for bit), then its cost beside the default, then
# session 24's call A as far as the time allows.
set -uo pipefail
export PYTHONPATH=/tmp/site:$PWD
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
python3 -c "import warp; print('warp', warp.__version__)" | tee -a "$OUT/gpu.txt"
WARPCELL_TEST_DEVICE=cuda timeout 120 python3 -m pytest -q -p no:cacheprovider tests/test_determinism.py 2>&1 \
  | tail -15 | tee "$OUT/cuda_determinism.log"
timeout 150 python3 scripts/restart_identity.py --scene paper --t-run 100 --device cuda --deterministic 2>&1 \
  | grep -v "^Module\|^Warp " | tee "$OUT/restart_identity_deterministic.log"
timeout 120 python3 scripts/bench.py --device cuda --cells 896 14336 --deterministic both --csv "$OUT/bench_det.csv" 2>&1 \
  | grep -v "^Module\|^Warp " | tee "$OUT/bench_det.log"
bash docs/results/session24/call-a.sh
