#!/usr/bin/env bash
# One device-tool call: the engine's tests on CUDA (correctness first), then the throughput benchmark.
# Expects warp-lang and zarr in /tmp/site (../shared/gpu/stage-wheels.sh); writes logs to $OUT.
# There is no pip install there: /tmp/pkg mirrors the installed layout (kernels/ -> warpcell/kernels).
set -o pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
rm -rf /tmp/pkg && mkdir -p /tmp/pkg && cp -r warpcell tests scripts pyproject.toml /tmp/pkg/ && cp -r kernels /tmp/pkg/warpcell/kernels
cd /tmp/pkg || exit 1
export PYTHONPATH=/tmp/site:/tmp/pkg PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv
[ -n "$NO_TESTS" ] || WARPCELL_TEST_DEVICE=cuda timeout "${TEST_TIMEOUT:-300}" python3 -m pytest -q -p no:cacheprovider \
  tests/test_reference.py tests/test_physics.py tests/test_stability.py tests/test_batch.py tests/test_determinism.py 2>&1 | tee "$OUT/cuda_tests.log"
python3 scripts/bench.py --device cuda --cells ${CELLS:-896 3584 14336 57344} --steps "${STEPS:-500}" ${BLOCK:+--block $BLOCK} \
  --replicas "${REPLICAS:-0}" --deterministic "${DET:-off}" ${PROFILE:+--profile} --csv "$OUT/bench.csv" 2>&1 | tee "$OUT/bench.log"
if [ -n "$RESTART" ]; then  # kill -9 + resume vs straight runs, both modes (scripts/restart_identity.py)
  for det in "" --deterministic; do python3 scripts/restart_identity.py --scene paper --t-run "$RESTART" --device cuda $det; done 2>&1 | grep -v "^warpcell: .*cells on\|^warpcell: done\|^warpcell: resuming" | tee "$OUT/restart.log"
fi
if [ -n "$PAPER_RUN" ]; then  # the paper scene end to end through the CLI, output included (issue 7's 5 s target)
  TIMEFORMAT="paper scene, full run through the CLI: %R s wall"
  { time python3 -m warpcell run paper --out /tmp/paper.zarr --device cuda --overwrite --quiet ; } 2>&1 | tee "$OUT/paper_run.log"
  du -sh /tmp/paper.zarr | tee -a "$OUT/paper_run.log"
fi
