# session 9 call A: CUDA tests of main (Update.OMEGA), A/B main / two-nodes / read-only / both, registers
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv | tee $OUT/gpu.txt
python3 -m compileall -q /tmp/site >/dev/null 2>&1
for t in main two ro both fil; do rm -rf /tmp/pkg$t; cp -r .gpu/$t /tmp/pkg$t; cp -r /tmp/pkg$t/kernels /tmp/pkg$t/warpcell/kernels; done
export PYTHONUNBUFFERED=1
bench() { t=$1; shift; (cd /tmp/pkg$t && PYTHONPATH=/tmp/site:/tmp/pkg$t python3 scripts/bench.py --device cuda --sync-every 250 "$@"); }
date
(cd /tmp/pkgmain && PYTHONPATH=/tmp/site:/tmp/pkgmain WARPCELL_TEST_DEVICE=cuda timeout 200 python3 -m pytest -q -p no:cacheprovider tests/test_reference.py tests/test_physics.py tests/test_stability.py tests/test_batch.py tests/test_determinism.py tests/test_fused_sums.py tests/test_transfer.py) > $OUT/cuda_tests_main.log 2>&1; tail -3 $OUT/cuda_tests_main.log
date
for round in 1 2; do for t in main two ro both fil; do echo "== $t round $round"; bench $t --cells 896 14336 --steps 2000; done; done 2>&1 | tee $OUT/bench_ab.log | grep -v "^Warp\|^Module"
date
for t in two both; do (echo "== $t profile"; bench $t --cells 896 --steps 500 --profile) ; done > $OUT/profile.log 2>&1
(for t in main two; do echo "== $t 256 lanes at 896"; bench $t --cells 896 --steps 2000 --block 256; done) 2>&1 | tee $OUT/block256.log | grep -v "^Warp\|^Module"
for t in main two; do (cd /tmp/pkg$t && PYTHONPATH=/tmp/site:/tmp/pkg$t timeout 60 ncu --profile-from-start off --clock-control none --section LaunchStats --section Occupancy --section SpeedOfLight python3 scripts/profile_step.py --cells 896) > $OUT/ncu_$t.log 2>&1; grep -E "^  [a-z_]+.*\(|Registers Per|Achieved Occ|Duration|Waves Per" $OUT/ncu_$t.log | head -40; done
date
