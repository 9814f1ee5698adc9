#!/usr/bin/env bash
# One device-tool call: the engine's tests on CUDA (correctness first), then the benchmarks, most
# important first (a call that runs out of time still returns what finished; logs go to $OUT).
# Expects warp-lang and zarr in /tmp/site (../shared/gpu/stage-wheels.sh).
# There is no pip install there: /tmp/pkg mirrors the installed layout (kernels/ -> warpcell/kernels).
# Knobs (environment): NO_TESTS, NO_BENCH, TEST_TIMEOUT, CUDA_TESTS (the test files: default in scripts/gpu_common.sh), CELLS, STEPS, BENCH_ARGS (e.g. "--sync-every 250"), DET (off|on|both), PROFILE, BLOCK, PATCH,
# RESTART (t_run of scripts/restart_identity.py), PAPER_RUN (PAPER_ARGS: extra CLI arguments, PAPER_TAG: log name),
# TIMING (scripts/output_cost.py and scripts/run_timing.py on the paper scene), REPLICAS, BIG_CELLS, BLOCK_SWEEP,
# NCU (cell counts: Nsight Compute report of one step's kernels, scripts/profile_step.py),
# LANES_SWEEP (sets of kernels at widths of their own, bench.py --lanes: e.g. "- forces=224 forces=224,predict=160").
set -o pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
rm -rf /tmp/pkg && mkdir -p /tmp/pkg && cp -r warpcell tests scripts pyproject.toml /tmp/pkg/ && cp -r kernels /tmp/pkg/warpcell/kernels
cd /tmp/pkg || exit 1
export PYTHONPATH=/tmp/site:/tmp/pkg PYTHONUNBUFFERED=1
. scripts/gpu_common.sh
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv
[ -n "$NO_TESTS" ] || WARPCELL_TEST_DEVICE=cuda timeout "${TEST_TIMEOUT:-300}" python3 -m pytest -q -p no:cacheprovider \
  $CUDA_TESTS 2>&1 | tee "$OUT/cuda_tests.log"
bench() { python3 scripts/bench.py --device cuda --steps "${STEPS:-500}" $BENCH_ARGS "$@"; }
[ -n "$NO_BENCH" ] || bench --cells ${CELLS:-896 3584 14336 57344} ${BLOCK:+--block $BLOCK} ${PATCH:+--patch $PATCH} --deterministic "${DET:-off}" ${PROFILE:+--profile} \
  --csv "$OUT/bench.csv" 2>&1 | tee "$OUT/bench.log"
if [ -n "$RESTART" ]; then  # kill -9 + resume vs straight runs, both modes
  for det in "" --deterministic; do python3 scripts/restart_identity.py --scene paper --t-run "$RESTART" --device cuda $det; done 2>&1 \
    | grep -v "^warpcell: .*cells on\|^warpcell: done\|^warpcell: resuming" | tee "$OUT/restart.log"
fi
if [ -n "$PAPER_RUN" ]; then  # the paper scene end to end through the CLI, output included (issue 7's 5 s target)
  TIMEFORMAT="paper scene, full run through the CLI${PAPER_ARGS:+ ($PAPER_ARGS)}: %R s wall"
  { time python3 -m warpcell run paper --out /tmp/paper.zarr --device cuda --overwrite --quiet $PAPER_ARGS ; } 2>&1 \
    | tee "$OUT/paper_run$PAPER_TAG.log"
  du -sh /tmp/paper.zarr | tee -a "$OUT/paper_run$PAPER_TAG.log"
fi
if [ -n "$TIMING" ]; then  # where the paper run's wall goes, and what a frame and a checkpoint cost on this host
  python3 scripts/output_cost.py --concurrency 10 32 2>&1 | tee "$OUT/timing.log"
  python3 scripts/run_timing.py paper --device cuda --profile-start $PAPER_ARGS 2>&1 | grep -v "^Warp\|^Module\|^   *[A-Z\"]" | tee -a "$OUT/timing.log"
fi
[ -z "$REPLICAS" ] || bench --cells --replicas "$REPLICAS" 2>&1 | tee "$OUT/replicas.log"
[ -z "$BIG_CELLS" ] || bench --cells $BIG_CELLS ${PROFILE:+--profile} --max-seconds 5 --csv "$OUT/bench_big.csv" 2>&1 | tee "$OUT/bench_big.log"
[ -z "$BLOCK_SWEEP" ] || bench --cells 896 14336 --block $BLOCK_SWEEP --csv "$OUT/bench_block.csv" 2>&1 | tee "$OUT/bench_block.log"
[ -z "$LANES_SWEEP" ] || bench --cells 896 14336 --lanes $LANES_SWEEP --csv "$OUT/bench_lanes.csv" 2>&1 | tee "$OUT/bench_lanes.log"
for n in $NCU; do  # per-kernel hardware counters: occupancy, registers, throughput, stall reasons
  ncu --profile-from-start off --clock-control none --section SpeedOfLight --section Occupancy --section LaunchStats \
    --section WarpStateStats --section SchedulerStats --section MemoryWorkloadAnalysis --section ComputeWorkloadAnalysis \
    python3 scripts/profile_step.py --cells "$n" > "$OUT/ncu_$n.log" 2>&1; tail -5 "$OUT/ncu_$n.log"
done
