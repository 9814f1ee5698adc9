python3 -m compileall -q /tmp/site >/dev/null 2>&1
for t in tf; do rm -rf /tmp/pkg$t; cp -r .gpu/$t /tmp/pkg$t; cp -r /tmp/pkg$t/kernels /tmp/pkg$t/warpcell/kernels; done
export PYTHONUNBUFFERED=1
bench() { t=$1; shift; (cd /tmp/pkg$t && PYTHONPATH=/tmp/site:/tmp/pkg$t python3 scripts/bench.py --device cuda --sync-every 250 "$@"); }
run() { t=$1; shift; (cd /tmp/pkg$t && PYTHONPATH=/tmp/site:/tmp/pkg$t python3 -m warpcell run paper --out /tmp/paper.zarr --device cuda --quiet "$@"); }
date
(cd /tmp/pkgtf && PYTHONPATH=/tmp/site:/tmp/pkgtf WARPCELL_TEST_DEVICE=cuda timeout 200 python3 -m pytest -q -p no:cacheprovider tests/test_reference.py tests/test_physics.py tests/test_stability.py tests/test_batch.py tests/test_determinism.py tests/test_fused_sums.py tests/test_transfer.py) > $OUT/cuda_tests_tf.log 2>&1; tail -3 $OUT/cuda_tests_tf.log
date
for round in 1 2; do for t in main two tf; do echo "== $t round $round"; bench $t --cells 896 14336 --steps 2000; done; done 2>&1 | tee $OUT/bench_ab2.log | grep -v "^Warp\|^Module"
date
TIMEFORMAT="%R s wall"
{ for t in main tf main tf; do rm -rf /tmp/paper.zarr; echo "== $t paper, fresh store"; time run $t; done; } 2>&1 | tee $OUT/paper.log
date
