#!/usr/bin/env bash
# Session 29's GPU call: the most wanted first, each later step only while the 600 s of a call leave room for it.
#  1. main's whole CUDA test set (scripts/gpu_common.sh; last run in session 22) and
#  2. the A/B of the float tissue sums' layouts, steps/s alternating round by round: main (one 4-vector a site),
#     sums-split (two planes of pairs), sums-scalar (four scalar planes); both by scripts/gpu_ab.sh, which also
#     lays the trees out in /tmp/ab for the steps after it,
#  3. deterministic mode's kill -9 + resume of the paper scene on CUDA, bit for bit (session 26's fixed point),
#  4. Nsight Compute's L2 sectors by operation at 14 336 cells, main then sums-split,
#  5. sums-split's CUDA tests of the kernels it changes.
# BUDGET (default 575): the seconds this script may take, less what the call spent before it.
# Here: bash docs/results/session29/trees.sh (builds .gpu/ab). Device call 1, carry [".gpu/s1"]:
#   mkdir -p /tmp/stage && cp .gpu/s1/* /tmp/stage/
# call 2 at once (the machine goes back 30 s after a call), carry [".gpu/s2", ".gpu/ab"]:
#   cp .gpu/s2/* /tmp/stage/ && (cd /tmp/stage && cat site.part.0* > site.tar.xz && sha256sum -c site.sha256 &&
#   mkdir -p /tmp/site && python3 -c "import tarfile; tarfile.open('site.tar.xz').extractall('/tmp/site')") &&
#   cd .gpu/ab && BUDGET=545 bash call.sh
# With less than ~600 s of device time for call 2, end it instead with main's CUDA tests and one round of the A/B
# (session 30):  cd .gpu/ab && TESTS=main CELLS=14336 ROUNDS=1 timeout T bash main/scripts/gpu_ab.sh main sums-split
# With less than ~300 s, main's CUDA tests of the reductions alone (session 31):
#   cd .gpu/ab && TESTS=main ROUNDS=0 CUDA_TESTS="tests/test_determinism.py tests/test_fused_sums.py tests/test_reference.py" \
#   timeout 250 bash main/scripts/gpu_ab.sh main
set -uo pipefail
export PYTHONUNBUFFERED=1
BUDGET=${BUDGET:-575}
left() { [ $((${1} + SECONDS)) -lt $BUDGET ]; }
in_tree() { local t=$1; shift; (cd "/tmp/ab/$t" && PYTHONPATH="/tmp/site:/tmp/ab/$t" "$@"); }
TESTS=main CELLS="896 14336" STEPS=2000 ROUNDS=2 timeout $((BUDGET - 100)) \
  bash main/scripts/gpu_ab.sh main sums-split sums-scalar
left 90 && in_tree main timeout 90 python3 scripts/restart_identity.py --scene paper --t-run 100 --device cuda \
  --deterministic 2>&1 | grep -v "^Module\|^Warp " | tee "$OUT/restart_identity_deterministic.log"
for t in main sums-split; do
  left 80 && in_tree $t timeout 80 python3 scripts/l2_ceiling.py --cells 14336 --csv "$OUT/ncu_14336_$t.csv" 2>&1 \
    | grep -v "^Module\|^Warp " | tee "$OUT/l2_14336_$t.log"
done
left 150 && in_tree sums-split env WARPCELL_TEST_DEVICE=cuda timeout $((BUDGET - SECONDS)) python3 -m pytest -q \
  -p no:cacheprovider tests/test_reference.py tests/test_fused_sums.py tests/test_determinism.py 2>&1 | tail -15 \
  | tee "$OUT/cuda_tests_sums-split.log"
echo "call done at $SECONDS s"
