#!/usr/bin/env bash
# session 12, second call: 114 688 cells both orders, lanes at 896, block at 14 336, paper run timing
cd "$(dirname "$0")/.."
date -u
[ -d /tmp/ab/launch-order ] || { mkdir -p /tmp/ab && cp -r .gpu/launch-order /tmp/ab/launch-order && cp -r /tmp/ab/launch-order/kernels /tmp/ab/launch-order/warpcell/kernels; }
in_tree() { (cd /tmp/ab/launch-order && PYTHONPATH=/tmp/site:/tmp/ab/launch-order "$@"); }
B="python3 scripts/bench.py --device cuda --sync-every 250"
{
echo "== 114688 seeded/curve"; in_tree timeout 200 $B --cells 114688 --steps 300 --order seeded curve
echo "== 14336 block 128 256 curve"; in_tree timeout 90 $B --cells 14336 --steps 2000 --order curve --block 128 256
echo "== 896 lanes"; in_tree timeout 90 $B --cells 896 --steps 2000 --lanes - predict=160
} 2>&1 | grep -v "^Warp\|^Module" | tee $OUT/b.log
echo "== paper run timing"; in_tree timeout 120 python3 scripts/run_timing.py paper --device cuda --profile-start > $OUT/run_timing.log 2>&1; tail -40 $OUT/run_timing.log
date -u
