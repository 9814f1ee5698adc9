#!/usr/bin/env bash
# Session 14, call D, on main as it lands (.gpu/final: git archive HEAD warpcell kernels tests scripts pyproject.toml,
# kernels/ copied to warpcell/kernels): the paper run with Heun and with RKL2-5
# at dt = 2, each with and without the stress fields (output.stress); bench.py's rows at the new defaults (bands,
# 128 lanes); the writer's costs on this host's /tmp and /dev/shm. (Cut to fit the session's last 600 s of device time:
# no CUDA tests, which call A ran on the same kernels, and no speed vs accuracy.)
#   bash docs/results/h200-2026-12-14-session14/call-d.sh        (logs under $OUT: eight files at most come back)
cd "$(dirname "$0")/../../.."
mkdir -p "$OUT"
export PYTHONUNBUFFERED=1
in_tree() { (cd .gpu/final && PYTHONPATH=/tmp/site:$PWD "$@"); }
paper() { echo "== paper $*"; in_tree timeout 60 python scripts/run_timing.py paper --device cuda "$@" 2>&1 | grep -v "^Module\|^Warp\|^   "; }
RKL2="--set numerics.integrator=rkl2 --set numerics.stages=5 --set numerics.dt=2"
LEAN="--set output.stress=false"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
date -u
[ -e /tmp/site/.compiled ] || { python3 -m compileall -q /tmp/site >/dev/null 2>&1; touch /tmp/site/.compiled; }
date -u
{ paper; paper $RKL2 $LEAN; paper $RKL2; paper $RKL2 $LEAN; paper $LEAN; } > "$OUT/run_timing.log"  # the first two compile
grep -E "^== |imports|frames handed|stepping|writer busy: append" "$OUT/run_timing.log"
date -u
{ in_tree timeout 100 python scripts/bench.py --device cuda --sync-every 250 --cells 896 14336 114688 --steps 2000 --max-seconds 3
  in_tree timeout 100 python scripts/bench.py --device cuda --sync-every 250 --cells 14336 --steps 2000 --max-seconds 3 \
    --block 128 256 --order bands curve
} 2>&1 | grep -v "^Module\|^Warp\|^   " | tee "$OUT/bench.log"
date -u
for d in /tmp /dev/shm; do echo "== TMPDIR=$d"; TMPDIR=$d in_tree timeout 40 python scripts/output_cost.py --repeat 10 2>&1 | tail -1; done | tee "$OUT/output_cost.log"
date -u
in_tree timeout 60 python scripts/bench.py --device cuda --sync-every 250 --cells 917504 --steps 40 --max-seconds 3 2>&1 | grep "^N=" | tee -a "$OUT/bench.log"
date -u
