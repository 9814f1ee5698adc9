#!/usr/bin/env bash
# Call E's first block alone, for a short device budget (session 21): the paper run, lean RKL2-5 at dt = 2 (twice:
# the first compiles) and lean Heun (twice), on main (.gpu/final), as the second call of scripts/stage_site.sh.
cd "$(dirname "$0")/../../.."
mkdir -p "$OUT"; export PYTHONUNBUFFERED=1
in_tree() { (cd .gpu/final && PYTHONPATH=/tmp/site:$PWD "$@"); }
paper() { echo "== paper $*"; in_tree timeout 60 python scripts/run_timing.py paper --device cuda "$@" 2>&1 | grep -v "^Module\|^Warp\|^   "; }
RKL2="--set numerics.integrator=rkl2 --set numerics.stages=5 --set numerics.dt=2"; LEAN="--set output.stress=false"
nvidia-smi --query-gpu=name,driver_version --format=csv | tee "$OUT/gpu.txt"; date -u
. scripts/gpu_common.sh
{ paper $RKL2 $LEAN; paper $RKL2 $LEAN; paper $LEAN; paper $LEAN; } > "$OUT/run_timing.log"
grep -E "^== |imports|frames handed|stepping|writer busy: append|wall|total" "$OUT/run_timing.log"
