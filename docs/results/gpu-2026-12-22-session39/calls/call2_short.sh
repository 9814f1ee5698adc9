# Session 39, call 2 as run with what device time was left after the failed starts: the finder's CUDA tests, a
# sample's cost, and the paper-size sampling series (gamma = 0.1, zeta = +-0.08, 3 000 time units) at every 0.4.
source docs/results/h200-2026-12-21-session38/calls/prelude.sh
mkdir -p /tmp/res/tests /tmp/res/cost /tmp/res/series/e0.4
{ nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv; python3 -c "import warp; print(warp.__version__)"; date -u; } > /tmp/res/gpu.txt 2>&1
WARPCELL_TEST_DEVICE=cuda timeout 200 python3 -m pytest -q -p no:cacheprovider tests/test_defect_finder.py tests/test_patch_growth.py > /tmp/res/tests/finder.log 2>&1
timeout 100 python3 scripts/sample_cost.py --size paper --device cuda --repeats 30 --t-warm 300 2>&1 | quiet > /tmp/res/cost/paper.log
timeout $(left ${BUDGET:-300}) python3 scripts/figures/fig5_defects.py --size paper --gammas 0.1 --zetas 0.08 --t-run 3000 \
  --sample-every 0.4 --replicas 1 --device cuda --jobs 2 --out /tmp/res/series/e0.4 > /tmp/res/series/e0.4/f.log 2>&1
pack call2
