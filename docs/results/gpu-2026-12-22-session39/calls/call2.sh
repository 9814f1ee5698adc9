# Session 39, call 2, right after staging .gpu/s2: the CUDA tests of the finder and of the patch growth (session
# 40) and a sample's cost first; then, side by side, the sampling series at the paper size (gamma = 0.1, zeta =
# +-0.08, 3 000 time units at every 0.4 and 0.2) and Fig. 5's sweep at every 0.4 (kept in /tmp/runs_fig5, so that
# call 3's same command goes on from there).
source docs/results/h200-2026-12-21-session38/calls/prelude.sh
mkdir -p /tmp/res/tests /tmp/res/cost /tmp/res/fig5
{ nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv; python3 -c "import warp; print(warp.__version__)"; date -u; } > /tmp/res/gpu.txt 2>&1
WARPCELL_TEST_DEVICE=cuda timeout 200 python3 -m pytest -q -p no:cacheprovider tests/test_defect_finder.py tests/test_patch_growth.py > /tmp/res/tests/finder.log 2>&1
timeout 100 python3 scripts/sample_cost.py --size paper --patch 53 --device cuda --repeats 30 --t-warm 300 2>&1 | quiet > /tmp/res/cost/paper.log
for every in 0.4 0.2; do
  mkdir -p /tmp/res/series/e$every
  timeout $(left ${BUDGET:-545}) python3 scripts/figures/fig5_defects.py --size paper --gammas 0.1 --zetas 0.08 --t-run 3000 \
    --sample-every $every --replicas 1 --device cuda --jobs 2 --out /tmp/res/series/e$every \
    > /tmp/res/series/e$every/f.log 2>&1 &
done
timeout $(left ${BUDGET:-545}) python3 scripts/figures/fig5_defects.py --size paper --gammas 0.05,0.1 --patch 53 --replicas 1 \
  --sample-every 0.4 --device cuda --jobs 10 --runs-dir /tmp/runs_fig5 --out /tmp/res/fig5 > /tmp/res/fig5/fig5.log 2>&1
wait
ls /tmp/runs_fig5 | wc -l >> /tmp/res/fig5/fig5.log
pack call2
