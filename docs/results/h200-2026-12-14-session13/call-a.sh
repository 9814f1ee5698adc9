#!/usr/bin/env bash
# Session 13, call A: the paper run through the CLI's path (scripts/run_timing.py) with Heun at dt = 0.2 (the default)
# and with RKL2 (5 stages) at dt = 2, before and after RKL2's fused stages; speed vs accuracy on the paper scene; then
# session 12's order questions at 114 688 and 14 336 cells. After the three staging calls, carrying two trees:
#   .gpu/main  (RKL2 before its fused stages): git archive 631dbe6^ warpcell kernels tests scripts pyproject.toml | tar -x -C .gpu/main
#   .gpu/fused (main since 631dbe6):           git archive HEAD      warpcell kernels tests scripts pyproject.toml | tar -x -C .gpu/fused
#   bash docs/results/h200-2026-12-14-session13/call-a.sh        (logs under $OUT)
cd "$(dirname "$0")/../../.."
mkdir -p "$OUT"
for t in main fused; do [ -d .gpu/$t/warpcell/kernels ] || cp -r .gpu/$t/kernels .gpu/$t/warpcell/kernels; done  # installed layout
in_tree() { local t=$1; shift; (cd .gpu/$t && PYTHONPATH=/tmp/site:$PWD "$@"); }
paper() { in_tree "$1" timeout 60 python scripts/run_timing.py paper --device cuda "${@:2}"; }
RKL2="--set numerics.integrator=rkl2 --set numerics.stages=5 --set numerics.dt=2"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv > "$OUT/gpu.txt"
date -u
paper fused > "$OUT/run_timing_heun.log" 2>&1  # a fresh machine: its kernels compile in the start
paper main $RKL2 > "$OUT/run_timing_rkl2_main.log" 2>&1
paper fused $RKL2 > "$OUT/run_timing_rkl2_fused.log" 2>&1
tail -n 9 "$OUT"/run_timing_*.log
date -u
in_tree fused timeout 200 python scripts/speed_accuracy.py --device cuda --scene paper --csv "$OUT/speed_accuracy_paper_gpu.csv" \
  --plot "$OUT/speed_accuracy_paper_gpu.png" > "$OUT/speed_accuracy_paper_gpu.log" 2>&1
grep -v Module "$OUT/speed_accuracy_paper_gpu.log" | tail -n 4
paper fused $RKL2 > "$OUT/run_timing_rkl2_fused_2.log" 2>&1  # warm repeats
paper main $RKL2 > "$OUT/run_timing_rkl2_main_2.log" 2>&1
paper fused > "$OUT/run_timing_heun_2.log" 2>&1
tail -n 9 "$OUT"/run_timing_*_2.log
date -u
ab() {  # name, time limit (s), cells, steps, bench.py arguments
  echo "== $1"; OUT="$OUT/$1" ROUNDS=1 CELLS="$3" STEPS="$4" BENCH_ARGS="$5" timeout "$2" bash scripts/gpu_ab.sh .gpu/fused
}
ab orders-114688 150 114688 300 "--order seeded indirect curve bands"
ab bands-14336 60 14336 2000 "--order curve bands"
date -u
