#!/usr/bin/env bash
# session 12: launch-order decisive A/B, CUDA tests, ncu both orders
cd "$(dirname "$0")/.." 
date -u
BENCH_ARGS="--order seeded curve" CELLS="896 14336" STEPS=2000 ROUNDS=2 timeout 200 bash scripts/gpu_ab.sh .gpu/launch-order
echo "ab rc=$?"; date -u
CUDA_TESTS="tests/test_reference.py tests/test_fused_sums.py" TESTS=launch-order ROUNDS=0 timeout 200 bash scripts/gpu_ab.sh .gpu/launch-order
echo "tests rc=$?"; tail -5 $OUT/cuda_tests_launch-order.log; date -u
NCU=$(command -v ncu || ls /usr/local/cuda*/bin/ncu 2>/dev/null | head -1)
echo "ncu=$NCU"
for o in seeded curve; do
  (cd /tmp/ab/launch-order && PYTHONPATH=/tmp/site:/tmp/ab/launch-order timeout 70 $NCU --profile-from-start off --clock-control none \
     --section SpeedOfLight --section MemoryWorkloadAnalysis python3 scripts/profile_step.py --cells 14336 --order $o) > $OUT/ncu_$o.log 2>&1
  echo "ncu $o rc=$?"
done
date -u
