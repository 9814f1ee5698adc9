#!/usr/bin/env bash
# Ran in session 22 (2026-12-15, H100): its files are in docs/results/h100-2026-12-15-session22/call-e/.
# Call E (written in session 15; session 16 put the lean RKL2 run first and added the small-file probe;
# session 17 added a lean RKL2 run with --profile-start, last of the paper runs: where the 1.35 s start goes),
# on main (.gpu/final: git archive HEAD warpcell kernels tests scripts pyproject.toml, kernels/
# copied to warpcell/kernels), most important first (a call cut short still returns its files): the paper run with
# RKL2-5 at dt = 2 and with Heun, with and without the stress fields (output.stress), in /tmp and in /dev/shm; the
# writer's costs on /tmp and /dev/shm; the whole CUDA test set; bench.py's rows at the defaults (bands, 128 lanes);
# the paper scene's speed vs accuracy (~400 s in all).
#   bash docs/results/session15-prepared/call-e.sh        (eight files under $OUT: the tool returns about eight)
# As the second staging call of scripts/stage_site.sh (session 18: two calls; its first as it prints), carry .gpu/s2,
# .gpu/final, .gpu/base and .gpu/tail (session 19, for the A/B after the paper runs). Make the three trees with
#   for t in final:HEAD base:d53d5fe tail:HEAD; do d=.gpu/${t%%:*}; rm -rf $d; mkdir -p $d
#     git archive ${t##*:} warpcell kernels tests scripts pyproject.toml | tar -x -C $d; done
#   patch -s -d .gpu/tail -p1 < docs/results/session19-prepared/tail-pairs.patch  # (git apply in a subfolder of the repository skips it silently)
#   for d in final base tail; do cp -r .gpu/$d/kernels .gpu/$d/warpcell/kernels; done
# then the second call's command is:
#   cp .gpu/s2/* /tmp/stage/ && (cd /tmp/stage && cat site.part.0* > site.tar.xz && sha256sum -c site.sha256 &&
#   mkdir -p /tmp/site && python3 -c "import tarfile; tarfile.open('site.tar.xz').extractall('/tmp/site')") &&
#   bash docs/results/session15-prepared/call-e.sh
# (or as the third of ../shared/gpu/stage-wheels.sh's calls, carrying .gpu/3 and .gpu/final, as its header printed)
cd "$(dirname "$0")/../../.."
mkdir -p "$OUT"
export PYTHONUNBUFFERED=1
in_tree() { (cd .gpu/final && PYTHONPATH=/tmp/site:$PWD "$@"); }
paper() { echo "== paper TMPDIR=${TMPDIR:-/tmp} $*"; in_tree timeout 60 python scripts/run_timing.py paper --device cuda "$@" 2>&1 | grep -v "^Module\|^Warp\|^   "; }
RKL2="--set numerics.integrator=rkl2 --set numerics.stages=5 --set numerics.dt=2"
LEAN="--set output.stress=false"; FULL="--set output.stress=true"  # explicit: the preset's default is lean since session 16
{ nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv; nproc; df -hT /tmp /dev/shm
  grep -H . /proc/sys/vm/dirty_* /sys/fs/cgroup/memory.max 2>/dev/null; } | tee "$OUT/gpu.txt"
date -u
. scripts/gpu_common.sh  # byte-compiles the staged packages once; CUDA_TESTS
{ paper $RKL2 $LEAN; paper $RKL2 $LEAN; paper $RKL2 $FULL; paper $LEAN; paper $LEAN; TMPDIR=/dev/shm paper $RKL2 $LEAN; TMPDIR=/dev/shm paper $RKL2 $FULL; paper $FULL; } > "$OUT/run_timing.log"  # the first RKL2 and the first Heun run compile
grep -E "^== |imports|frames handed|stepping|writer busy: append" "$OUT/run_timing.log"
in_tree timeout 60 python scripts/run_timing.py paper --device cuda $RKL2 $LEAN --profile-start 2>&1 | grep -v "^Module" >> "$OUT/run_timing.log"
date -u
# session 19: the kernels with fewer instructions per node (main, .gpu/final) against the tree before them (.gpu/base:
# d53d5fe) and the trial branch tail-pairs (.gpu/tail: rate kernels bounded to 64 registers), each in the installed
# layout; the trial's CUDA tests first; bench.py's steps/s, the trees alternating, into bench.log
[ -d .gpu/base ] && OUT=/tmp/ab-out ROUNDS=2 CELLS="896 14336" STEPS=2000 TESTS=$([ -d .gpu/tail ] && echo tail) \
  CUDA_TESTS="tests/test_reference.py tests/test_fused_sums.py tests/test_state.py" timeout 240 \
  bash scripts/gpu_ab.sh .gpu/base .gpu/final $([ -d .gpu/tail ] && echo .gpu/tail) \
  ; { echo "== A/B d53d5fe (base), main (final), tail-pairs (tail)"; cat /tmp/ab-out/ab.log
      tail -3 /tmp/ab-out/cuda_tests_tail.log 2>/dev/null; } > "$OUT/bench.log"
date -u
{ for d in /tmp /dev/shm; do echo "== TMPDIR=$d"; TMPDIR=$d in_tree timeout 40 python scripts/output_cost.py --repeat 10 --codecs 2>&1 | tail -2
    for lean in "" --no-stress; do TMPDIR=$d in_tree timeout 40 python scripts/output_cost.py --repeat 3 --sustained 301 $lean 2>&1 | tail -2; done; done
  echo "== frames through the process's writer from cuda arrays (session 18: fetched while the child stores)"
  in_tree timeout 40 python scripts/output_cost.py --repeat 3 --no-stress --through-writer 301 --device cuda 2>&1 | tail -1
  echo "== two output_cost.py processes at once (TMPDIR=/tmp): do two writer children scale?"
  for k in 1 2; do in_tree timeout 40 python scripts/output_cost.py --repeat 10 2>&1 | tail -1 & done; wait
  for d in /tmp /dev/shm; do in_tree python3 - "$d" <<'PY'
import os, sys, time, tempfile, numpy as np
from concurrent.futures import ThreadPoolExecutor
buf = np.random.default_rng(0).random(160000, dtype=np.float32).tobytes()  # one 400^2 float32 field
with tempfile.TemporaryDirectory(dir=sys.argv[1]) as d:
    for threads, rename in ((1, 1), (4, 1), (8, 1), (16, 1), (1, 1), (8, 0), (1, 0)):
        def put(k):
            p = f"{d}/{threads}-{rename}-{k}"; open(p + ".t" * rename, "wb").write(buf)
            if rename: os.replace(p + ".t", p)
        with ThreadPoolExecutor(threads) as pool:
            t = time.perf_counter()
            for r in range(40): list(pool.map(put, range(9 * r, 9 * r + 9)))
            print(f"{sys.argv[1]}: nine 640 kB files written{' and renamed' * rename}, {threads:2d} threads: {(time.perf_counter() - t) / 40 * 1e3:.2f} ms a frame")
    small = buf[:3584]  # a per-cell series of 896 float32: what a file costs apart from its bytes
    for threads in (1, 8):
        def put_small(k):
            os.makedirs(f"{d}/s{threads}/{k}", exist_ok=True); p = f"{d}/s{threads}/{k}/0"
            open(p + ".t", "wb").write(small); os.replace(p + ".t", p)
        with ThreadPoolExecutor(threads) as pool:
            t = time.perf_counter()
            for r in range(40): list(pool.map(put_small, range(21 * r, 21 * r + 21)))
            print(f"{sys.argv[1]}: 21 3.5 kB files, each in a new directory, written and renamed, {threads:2d} threads: {(time.perf_counter() - t) / 40 * 1e3:.2f} ms a frame")
PY
  done; } 2>&1 | tee "$OUT/output_cost.log"
date -u
in_tree env WARPCELL_TEST_DEVICE=cuda timeout 200 python3 -m pytest -q -p no:cacheprovider $CUDA_TESTS \
  > "$OUT/cuda_tests.log" 2>&1
echo "CUDA tests: $(tail -1 "$OUT/cuda_tests.log")"; grep -E "^(FAILED|ERROR)" "$OUT/cuda_tests.log" | head
date -u
{ in_tree timeout 90 python scripts/bench.py --device cuda --sync-every 250 --cells 896 14336 114688 --steps 2000 --max-seconds 3
} 2>&1 | grep -v "^Module\|^Warp\|^   " | tee -a "$OUT/bench.log"
date -u
in_tree timeout 120 python scripts/speed_accuracy.py --device cuda --scene paper --csv "$OUT/speed_accuracy_paper_gpu.csv" \
  --plot "$OUT/speed_accuracy_paper_gpu.png" > "$OUT/speed_accuracy_paper_gpu.log" 2>&1
grep -v Module "$OUT/speed_accuracy_paper_gpu.log" | tail -n 4
date -u
