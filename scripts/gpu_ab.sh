#!/usr/bin/env bash
# A/B of source trees on one GPU, in one device-tool call: each tree's steps/s at the same scenes, the trees
# alternating round by round (two machines of one kind differ by a few per cent: compare within a call).
#
#   here:      for b in main trig-fill; do mkdir -p .gpu/$b && git archive $b warpcell kernels tests scripts pyproject.toml | tar -x -C .gpu/$b; done
#   on the device (after ../shared/gpu/stage-wheels.sh's three calls; carry .gpu/main, .gpu/trig-fill, ...):
#              TESTS=trig-fill bash scripts/gpu_ab.sh .gpu/main .gpu/trig-fill
#
# Knobs (environment): DEVICE (cuda; cpu for a smoke test here), CELLS (default "896 14336"), STEPS (2000), ROUNDS (2), BENCH_ARGS (more bench.py arguments,
# e.g. "--lanes - forces=224"), TESTS (tree names whose CUDA tests run first), CUDA_TESTS (their test files: default in
# scripts/gpu_common.sh), PROFILE (per-kernel GPU times of each tree after the rounds). Logs go to $OUT: ab.log,
# profile.log, cuda_tests_<tree>.log.
set -o pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
export PYTHONUNBUFFERED=1
. "$(dirname "$0")/gpu_common.sh"
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv | tee "$OUT/gpu.txt"
names=()
for tree in "$@"; do  # each tree in the installed layout (kernels/ -> warpcell/kernels), as gpu_check.sh does
  name=$(basename "$tree"); names+=("$name")
  rm -rf "/tmp/ab/$name" && mkdir -p /tmp/ab && cp -r "$tree" "/tmp/ab/$name" && cp -r "/tmp/ab/$name/kernels" "/tmp/ab/$name/warpcell/kernels"
done
in_tree() { local name=$1; shift; (cd "/tmp/ab/$name" && PYTHONPATH="/tmp/site:/tmp/ab/$name" "$@"); }
bench() { in_tree "$1" python3 scripts/bench.py --device "${DEVICE:-cuda}" --sync-every 250 "${@:2}"; }
for name in $TESTS; do
  in_tree "$name" env WARPCELL_TEST_DEVICE=cuda timeout 240 python3 -m pytest -q -p no:cacheprovider $CUDA_TESTS \
    > "$OUT/cuda_tests_$name.log" 2>&1
  echo "CUDA tests of $name: $(tail -1 "$OUT/cuda_tests_$name.log")"
done
for round in $(seq "${ROUNDS:-2}"); do
  for name in "${names[@]}"; do
    echo "== $name round $round"
    bench "$name" --cells ${CELLS:-896 14336} --steps "${STEPS:-2000}" $BENCH_ARGS
  done
done 2>&1 | grep --line-buffered -v "^Warp\|^Module" | tee "$OUT/ab.log"
[ -z "$PROFILE" ] || for name in "${names[@]}"; do
  echo "== $name"; bench "$name" --cells ${CELLS:-896 14336} --steps 500 --profile $BENCH_ARGS
done 2>&1 | grep --line-buffered -v "^Warp\|^Module" | tee "$OUT/profile.log"
