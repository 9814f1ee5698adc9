#!/usr/bin/env bash
# Session 27's GPU call, widened in session 28 (after scripts/stage_site.sh's two staging calls; run from a tree with
# kernels/ copied into warpcell/kernels), most wanted first: the whole CUDA test set of scripts/gpu_common.sh (last run
# in session 22; session 26's deterministic mode and every kernel change since are in it), then deterministic mode's
# kill -9 + resume of the paper scene bit for bit and its cost beside the default, then Nsight Compute's L2 sectors by
# operation at 14 336 cells, which check l2_ceiling.requested_bytes' model directly, then session 24's gather probe.
set -uo pipefail
export PYTHONPATH=/tmp/site:$PWD
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
python3 -c "import warp; print('warp', warp.__version__)" | tee -a "$OUT/gpu.txt"
. scripts/gpu_common.sh
WARPCELL_TEST_DEVICE=cuda timeout 200 python3 -m pytest -q -p no:cacheprovider $CUDA_TESTS 2>&1 \
  | tail -25 | tee "$OUT/cuda_tests.log"
timeout 100 python3 scripts/restart_identity.py --scene paper --t-run 100 --device cuda --deterministic 2>&1 \
  | grep -v "^Module\|^Warp " | tee "$OUT/restart_identity_deterministic.log"
timeout 80 python3 scripts/bench.py --device cuda --cells 896 14336 --deterministic both --csv "$OUT/bench_det.csv" 2>&1 \
  | grep -v "^Module\|^Warp " | tee "$OUT/bench_det.log"
timeout 120 python3 scripts/l2_ceiling.py --cells 14336 --csv "$OUT/ncu_14336.csv" 2>&1 | grep -v "^Module\|^Warp " \
  | tee "$OUT/l2_14336.log"
timeout 60 python3 scripts/gather_probe.py --cells 14336 2>&1 | grep -v "^Module\|^Warp " | tee "$OUT/gather_14336.log"
