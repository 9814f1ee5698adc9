#!/usr/bin/env bash
# Session 15, call F: call E cut to the ~140 s of device time left (the tree and the staging as call-e.sh's): the
# paper run with RKL2-5 at dt = 2, with and without the stress fields (the first run compiles), one lean run in
# /dev/shm, then the file-write probe of call E on /tmp and /dev/shm.
#   bash docs/results/session15-prepared/call-f.sh        (logs under $OUT)
cd "$(dirname "$0")/../../.."
mkdir -p "$OUT"
export PYTHONUNBUFFERED=1
in_tree() { (cd .gpu/final && PYTHONPATH=/tmp/site:$PWD "$@"); }
paper() { echo "== paper TMPDIR=${TMPDIR:-/tmp} $*"; in_tree timeout 60 python scripts/run_timing.py paper --device cuda "$@" 2>&1 | grep -v "^Module\|^Warp\|^   "; }
RKL2="--set numerics.integrator=rkl2 --set numerics.stages=5 --set numerics.dt=2"
LEAN="--set output.stress=false"
{ nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv; df -hT /tmp /dev/shm; } | tee "$OUT/gpu.txt"
[ -e /tmp/site/.compiled ] || { python3 -m compileall -q /tmp/site >/dev/null 2>&1; touch /tmp/site/.compiled; }
{ paper $RKL2 $LEAN; paper $RKL2; paper $RKL2 $LEAN; TMPDIR=/dev/shm paper $RKL2 $LEAN; } > "$OUT/run_timing.log"
grep -E "^== |imports|frames handed|stepping|writer busy: (append|checkpoint)" "$OUT/run_timing.log"
sed -n '/^import os, sys/,/^PY$/p' docs/results/session15-prepared/call-e.sh | head -n -1 > /tmp/probe.py
for d in /tmp /dev/shm; do in_tree timeout 20 python3 /tmp/probe.py "$d"; done 2>&1 | tee "$OUT/probe.log"
