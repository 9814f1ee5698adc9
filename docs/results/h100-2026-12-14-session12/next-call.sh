#!/usr/bin/env bash
# Prepared in session 12, not yet run: orders at 114 688 and 917 504 cells, 128 lanes in order, bands at 14 336,
# the indirection at 896, predict=160, the 100-replica batch. Two device calls (each under the 600 s limit), after the
# three staging calls, carrying .gpu/main (here: mkdir -p .gpu/main && git archive HEAD warpcell kernels tests
# scripts pyproject.toml | tar -x -C .gpu/main):
#   export PYTHONPATH=/tmp/site:$PWD && bash docs/results/h100-2026-12-14-session12/next-call.sh 1   (then ... 2)
# Each line is one scripts/gpu_ab.sh run of that tree; its log goes to $OUT/<name>/ab.log.
cd "$(dirname "$0")/../../.."
ab() {  # name, time limit (s), cells, steps, bench.py arguments
  echo "== $1"; OUT="$OUT/$1" ROUNDS=1 CELLS="$3" STEPS="$4" BENCH_ARGS="$5" timeout "$2" bash scripts/gpu_ab.sh .gpu/main
}
date -u
if [ "${1:-1}" = 1 ]; then
  ab orders-114688 150 114688 300 "--order seeded indirect curve bands"
  ab seeded-917504 100 917504 40 "--max-seconds 5 --order seeded"
  ab curve-917504 100 917504 40 "--max-seconds 5 --order curve"
  ab bands-14336 60 14336 2000 "--order curve bands"
else
  ab lanes128-114688 90 114688 300 "--order curve bands --block 128"
  ab lanes128-14336 60 14336 2000 "--order curve bands --block 128"
  ab indirect-896 60 896 2000 "--order seeded indirect"
  ab predict160-896 60 896 2000 "--lanes - predict=160 - predict=160"
  ab replicas-100 150 896 200 "--replicas 100"  # a batch of 100 paper scenes: 89 600 cells, in space order
fi
date -u
