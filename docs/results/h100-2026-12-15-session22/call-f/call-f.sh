#!/usr/bin/env bash
# Call F (session 22; it ran on a third H100 in 123 s, its files beside it): the paper preset at its new patch 49 on
# the GPU, where the whole process's time goes beyond run_timing.py's phases, and cli.entry's exit without teardown.
# As the second staging call of scripts/stage_site.sh (its first as it prints), carrying .gpu/s2 and .gpu/final:
#   rm -rf .gpu/final && mkdir -p .gpu/final && git archive HEAD warpcell kernels tests scripts pyproject.toml | tar -x -C .gpu/final
#   cp -r .gpu/final/kernels .gpu/final/warpcell/kernels
# then the call's command is:
#   cp .gpu/s2/* /tmp/stage/ && (cd /tmp/stage && cat site.part.0* > site.tar.xz && sha256sum -c site.sha256 &&
#   mkdir -p /tmp/site && python3 -c "import tarfile; tarfile.open('site.tar.xz').extractall('/tmp/site')") &&
#   bash docs/results/h100-2026-12-15-session22/call-f/call-f.sh
# The machine goes back after 30 s idle: make both calls one after the other.
cd "$(dirname "$0")/../../../.."
mkdir -p "$OUT"
export PYTHONUNBUFFERED=1
cd .gpu/final && export PYTHONPATH=/tmp/site:$PWD
. scripts/gpu_common.sh  # byte-compiles the staged packages once
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$OUT/gpu.txt"
RKL2="--set numerics.integrator=rkl2 --set numerics.stages=5 --set numerics.dt=2"
now() { date +%s.%N; }
since() { python3 -c "print(f'{$(now) - $1:.2f}')"; }
# 1. the user's command as a whole process (run 0 compiles this machine's kernels), then Heun once
{ for k in 0 1 2 3 4; do rm -rf /tmp/p.zarr; s=$(now)
    python3 -m warpcell run paper --out /tmp/p.zarr --device cuda $RKL2 --quiet > /tmp/cli.log 2>&1
    echo "warpcell run paper (RKL2-5, dt = 2), run $k: exit $?, wall $(since "$s") s, $(tail -1 /tmp/cli.log)"; done
  rm -rf /tmp/p.zarr; s=$(now); python3 -m warpcell run paper --out /tmp/p.zarr --device cuda --quiet > /tmp/cli.log 2>&1
  echo "warpcell run paper (Heun, dt = 0.2): exit $?, wall $(since "$s") s, $(tail -1 /tmp/cli.log)"
} | tee "$OUT/paper_wall.log"
# 2. run_timing.py's phases, with the interpreter's start and exit timed from outside (it exits the usual way)
for k in 1 2; do s=$(now); python3 scripts/run_timing.py paper --device cuda $RKL2 > /tmp/rt.log 2>&1; e=$(now)
  grep -E "imports|stepping|writer busy: append" /tmp/rt.log
  python3 -c "import re, sys; b, r = map(float, re.findall(r'at ([0-9.]+)', open('/tmp/rt.log').read())[-2:]);
print(f'interpreter start {b - $s:.2f} s, exit after main {$e - r:.2f} s, whole process {$e - $s:.2f} s')"
done 2>&1 | tee "$OUT/run_timing.log"
# 3. bench.py at the preset's patch 49: the new baseline rows
python3 scripts/bench.py --device cuda --cells 896 14336 114688 --sync-every 250 --csv "$OUT/bench.csv" 2>&1 |
  grep -v "^Module\|^Warp" | tee "$OUT/bench.log"
# 4. more of patch 49's edge values, RKL2-5 at dt = 2 this time (eight runs at once)
for k in 1 2 3 4 5 6 7 8; do (timeout 200 python3 scripts/preset_areas.py paper --t-end 15000 --device cuda \
  --every 15000 --set numerics.integrator=rkl2 numerics.stages=5 numerics.dt=2 cells.patch=49 2>&1 | grep -v "^Warp\|^Module\|^   " > "/tmp/edge_$k.log") & done; wait
for k in 1 2 3 4 5 6 7 8; do echo "rkl2 run $k: $(tail -1 /tmp/edge_$k.log)"; done | tee "$OUT/edge_rkl2_p49.log"
