#!/usr/bin/env bash
# Session 13, call B (right after call A, on the same warm machine, with its .gpu/fused tree): session 12's second call (128 lanes in order,
# the indirection at 896 cells, predict=160 twice, the 100-replica batch), then the 10^6-cell row in both orders.
#   export PYTHONPATH=/tmp/site:$PWD && bash docs/results/h200-2026-12-14-session13/call-b.sh
cd "$(dirname "$0")/../../.."
date -u
ab() {  # name, time limit (s), cells, steps, bench.py arguments
  echo "== $1"; OUT="$OUT/$1" ROUNDS=1 CELLS="$3" STEPS="$4" BENCH_ARGS="$5" timeout "$2" bash scripts/gpu_ab.sh .gpu/fused
}
ab lanes128-14336 60 14336 2000 "--order curve bands --block 128"
ab indirect-896 60 896 2000 "--order seeded indirect"
ab predict160-896 60 896 2000 "--lanes - predict=160 - predict=160"
ab replicas-100 120 896 200 "--replicas 100"
ab lanes128-114688 90 114688 300 "--order curve bands --block 128"
ab curve-917504 90 917504 40 "--max-seconds 5 --order curve"
ab seeded-917504 90 917504 40 "--max-seconds 5 --order seeded"
date -u
