#!/usr/bin/env bash
# Session 14, call A, three trees in the installed layout (mkdir -p .gpu/X && git archive REV warpcell kernels tests
# scripts pyproject.toml | tar -x -C .gpu/X && cp -r .gpu/X/kernels .gpu/X/warpcell/kernels):
#   .gpu/main  = 631dbe6^ (RKL2 before its fused stages), .gpu/fused = ba8d3c8 (session 13: fused stages, the capture
#   fix), .gpu/last = 85d329f (RKL2's last stage ends the step in its kernel).
# The new kernel's CUDA tests; the paper run with RKL2-5 at dt = 2 (no run may stop: the capture fix) and with Heun;
# bench.py RKL2 at 896 cells, the three trees alternating; the writer's costs on this host; the paper scene's speed vs
# accuracy.      bash docs/results/h200-2026-12-14-session14/call-a.sh        (logs under $OUT)
cd "$(dirname "$0")/../../.."
mkdir -p "$OUT"
export PYTHONUNBUFFERED=1
in_tree() { local t=$1; shift; (cd .gpu/$t && PYTHONPATH=/tmp/site:$PWD "$@"); }
paper() { in_tree "$1" timeout 60 python scripts/run_timing.py paper --device cuda "${@:2}"; }
RKL2="--set numerics.integrator=rkl2 --set numerics.stages=5 --set numerics.dt=2"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
date -u
[ -e /tmp/site/.compiled ] || { python3 -m compileall -q /tmp/site >/dev/null 2>&1; touch /tmp/site/.compiled; }
in_tree last env WARPCELL_TEST_DEVICE=cuda timeout 150 python3 -m pytest -q -p no:cacheprovider tests/test_reference.py \
  -k "matches_reference or block_sizes or cell_order_changes" > "$OUT/cuda_tests_last.log" 2>&1
echo "CUDA tests of last: $(tail -1 "$OUT/cuda_tests_last.log")"; grep -E "^(FAILED|ERROR)" "$OUT/cuda_tests_last.log" | head
date -u
paper last > "$OUT/run_timing_heun.log" 2>&1  # a fresh machine: its kernels compile in the start
paper last $RKL2 > "$OUT/run_timing_rkl2_last.log" 2>&1
paper fused $RKL2 > "$OUT/run_timing_rkl2_fused.log" 2>&1
paper last $RKL2 > "$OUT/run_timing_rkl2_last_2.log" 2>&1
paper fused $RKL2 > "$OUT/run_timing_rkl2_fused_2.log" 2>&1
paper last > "$OUT/run_timing_heun_2.log" 2>&1
for f in "$OUT"/run_timing_*.log; do echo "== $(basename $f)"; grep -v Module "$f" | tail -n 7; done
date -u
ab() {  # name, time limit (s), rounds, cells, steps, bench.py arguments, trees
  echo "== $1"; OUT="$OUT/$1" ROUNDS="$3" CELLS="$4" STEPS="$5" BENCH_ARGS="$6" timeout "$2" bash .gpu/last/scripts/gpu_ab.sh "${@:7}"
}
ab rkl2-896 150 2 896 2000 "--integrator rkl2" .gpu/main .gpu/fused .gpu/last
ab heun-896 60 1 896 2000 "--integrator heun" .gpu/fused .gpu/last
date -u
in_tree last timeout 40 python scripts/output_cost.py --codecs 2>&1 | tail -2
date -u
in_tree last timeout 200 python scripts/speed_accuracy.py --device cuda --scene paper --csv "$OUT/speed_accuracy_paper_gpu.csv" \
  --plot "$OUT/speed_accuracy_paper_gpu.png" > "$OUT/speed_accuracy_paper_gpu.log" 2>&1
grep -v Module "$OUT/speed_accuracy_paper_gpu.log" | tail -n 30
date -u
