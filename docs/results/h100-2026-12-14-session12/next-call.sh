#!/usr/bin/env bash
# session 12, call 3 (main 2b): orders at 114 688 and 917 504; blocks; 14 336 bands; 896 indirect
cd "$(dirname "$0")/.."
date -u
rm -rf /tmp/ab/main && mkdir -p /tmp/ab && cp -r .gpu/main /tmp/ab/main && cp -r /tmp/ab/main/kernels /tmp/ab/main/warpcell/kernels
in_tree() { (cd /tmp/ab/main && PYTHONPATH=/tmp/site:/tmp/ab/main "$@"); }
B="python3 scripts/bench.py --device cuda --sync-every 250"
{
echo "== 114688 orders, 256 lanes"; in_tree timeout 150 $B --cells 114688 --steps 300 --order seeded indirect curve bands
date -u
for o in seeded curve; do echo "== 917504 $o"; in_tree timeout 100 $B --cells 917504 --steps 40 --max-seconds 5 --order $o; done
date -u
echo "== 14336 256 lanes"; in_tree timeout 60 $B --cells 14336 --steps 2000 --order curve bands
echo "== 114688 128 lanes"; in_tree timeout 90 $B --cells 114688 --steps 300 --order curve bands --block 128
echo "== 14336 128 lanes"; in_tree timeout 60 $B --cells 14336 --steps 2000 --order curve bands --block 128
echo "== 896 indirect"; in_tree timeout 60 $B --cells 896 --steps 2000 --order seeded indirect
echo "== 896 predict=160, two rounds"; in_tree timeout 60 $B --cells 896 --steps 2000 --lanes - predict=160 - predict=160
echo "== 100 replicas (batched: 89 600 cells, so in space order since session 12)"; in_tree timeout 120 $B --cells --replicas 100 --steps 200
} 2>&1 | grep -v "^Warp\|^Module" | tee $OUT/c.log
date -u
