#!/usr/bin/env bash
# Prepared in session 12, not yet run: orders at 114 688 and 917 504 cells, 128 lanes in order, bands at 14 336,
# the indirection at 896, predict=160, the 100-replica batch. Two device calls (each under the 600 s limit), after the
# three staging calls, carrying .gpu/main (here: mkdir -p .gpu/main && git archive HEAD warpcell kernels tests
# scripts pyproject.toml | tar -x -C .gpu/main) and this file:
#   export PYTHONPATH=/tmp/site:$PWD && bash docs/results/h100-2026-12-14-session12/next-call.sh 1   (then ... 2)
cd "$(dirname "$0")/../../.."
part=${1:-1}
date -u
rm -rf /tmp/ab/main && mkdir -p /tmp/ab && cp -r .gpu/main /tmp/ab/main && cp -r /tmp/ab/main/kernels /tmp/ab/main/warpcell/kernels
in_tree() { (cd /tmp/ab/main && PYTHONPATH=/tmp/site:/tmp/ab/main "$@"); }
B="python3 scripts/bench.py --device cuda --sync-every 250"
{
if [ "$part" = 1 ]; then
  echo "== 114688 orders, 256 lanes"; in_tree timeout 150 $B --cells 114688 --steps 300 --order seeded indirect curve bands
  for o in seeded curve; do echo "== 917504 $o"; in_tree timeout 100 $B --cells 917504 --steps 40 --max-seconds 5 --order $o; done
  echo "== 14336 256 lanes"; in_tree timeout 60 $B --cells 14336 --steps 2000 --order curve bands
else
  echo "== 114688 128 lanes"; in_tree timeout 90 $B --cells 114688 --steps 300 --order curve bands --block 128
  echo "== 14336 128 lanes"; in_tree timeout 60 $B --cells 14336 --steps 2000 --order curve bands --block 128
  echo "== 896 indirect"; in_tree timeout 60 $B --cells 896 --steps 2000 --order seeded indirect
  echo "== 896 predict=160, two rounds"; in_tree timeout 60 $B --cells 896 --steps 2000 --lanes - predict=160 - predict=160
  echo "== 100 replicas (batched: 89 600 cells, in space order since session 12)"
  in_tree timeout 120 $B --cells --replicas 100 --steps 200
fi
} 2>&1 | grep -v "^Warp\|^Module" | tee "$OUT/next-call-$part.log"
date -u
