# session 8 call 3: CUDA tests of the final tree (128 lanes per cell for the small test scenes), bench final vs base, paper runs
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv | tee $OUT/gpu.txt
python3 -m compileall -q /tmp/site >/dev/null 2>&1
for t in base final; do rm -rf /tmp/pkg$t; cp -r .gpu/$t /tmp/pkg$t; cp -r /tmp/pkg$t/kernels /tmp/pkg$t/warpcell/kernels; done
export PYTHONUNBUFFERED=1
bench() { t=$1; shift; (cd /tmp/pkg$t && PYTHONPATH=/tmp/site:/tmp/pkg$t python3 scripts/bench.py --device cuda --sync-every 250 "$@"); }
run() { t=$1; shift; (cd /tmp/pkg$t && PYTHONPATH=/tmp/site:/tmp/pkg$t python3 -m warpcell run paper --out /tmp/paper.zarr --device cuda --quiet "$@"); }
date
(cd /tmp/pkgfinal && PYTHONPATH=/tmp/site:/tmp/pkgfinal WARPCELL_TEST_DEVICE=cuda timeout 240 python3 -m pytest -q -p no:cacheprovider tests/test_reference.py tests/test_physics.py tests/test_stability.py tests/test_batch.py tests/test_determinism.py tests/test_fused_sums.py tests/test_transfer.py) > $OUT/cuda_tests.log 2>&1; tail -3 $OUT/cuda_tests.log
date
for round in 1 2; do for t in base final; do echo "== $t round $round"; bench $t --cells 896 14336 --steps 2000; done; done 2>&1 | tee $OUT/bench_final.log | grep -v "^Warp\|^Module"
(echo "== final profile"; bench final --cells 896 14336 --steps 500 --profile) > $OUT/profile_final.log 2>&1
TIMEFORMAT="%R s wall"
{ for t in base final base final; do rm -rf /tmp/paper.zarr; echo "== $t paper, fresh store"; time run $t; done; } 2>&1 | tee $OUT/paper_final.log
(cd /tmp/pkgfinal && PYTHONPATH=/tmp/site:/tmp/pkgfinal python3 scripts/run_timing.py paper --device cuda --profile-start 2>&1 | grep -v "^Warp\|^Module\|^   *[A-Z\"]" | tail -12) | tee $OUT/timing_final.log
date
