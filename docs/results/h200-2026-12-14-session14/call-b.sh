#!/usr/bin/env bash
# Session 14, call B (after call A, on the same warm machine, with its .gpu/last tree): curve vs bands, two rounds, at
# 14 336 and 114 688 cells (session 13's open question), then session 12's second call and the 10^6-cell rows.
#   bash docs/results/h200-2026-12-14-session14/call-b.sh        (logs under $OUT)
cd "$(dirname "$0")/../../.."
export PYTHONUNBUFFERED=1
date -u
ab() {  # name, time limit (s), rounds, cells, steps, bench.py arguments
  echo "== $1"; OUT="$OUT/$1" ROUNDS="$3" CELLS="$4" STEPS="$5" BENCH_ARGS="$6" timeout "$2" bash .gpu/last/scripts/gpu_ab.sh .gpu/last
}
ab bands-14336 70 2 14336 2000 "--order curve bands"
ab bands-114688 130 2 114688 300 "--order curve bands"
ab lanes128-14336 45 1 14336 2000 "--order curve bands --block 128"
ab indirect-896 40 1 896 2000 "--order seeded indirect"
ab replicas-100 100 1 896 200 "--replicas 100"
ab curve-917504 90 1 917504 40 "--max-seconds 5 --order curve"
date -u
