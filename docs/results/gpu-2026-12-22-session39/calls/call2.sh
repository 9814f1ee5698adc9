# Session 39, call 2, right after staging .gpu/s2: the finder's CUDA tests, a sample's cost, then Fig. 5's sweep
# at sample_every 2 (kept in /tmp/runs_fig5, so that call 3's same command goes on where this one stopped).
source docs/results/h200-2026-12-21-session38/calls/prelude.sh
mkdir -p /tmp/res/tests /tmp/res/cost /tmp/res/fig5
{ nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv; python3 -c "import warp; print(warp.__version__)"; date -u; } > /tmp/res/gpu.txt 2>&1
WARPCELL_TEST_DEVICE=cuda timeout 150 python3 -m pytest -q -p no:cacheprovider tests/test_defect_finder.py > /tmp/res/tests/finder.log 2>&1
timeout 120 python3 scripts/sample_cost.py --size paper --patch 53 --device cuda --repeats 30 2>&1 | quiet > /tmp/res/cost/paper.log
timeout $(left 545) python3 scripts/figures/fig5_defects.py --size paper --gammas 0.05,0.1 --patch 53 --replicas 1 \
  --device cuda --jobs 12 --runs-dir /tmp/runs_fig5 --out /tmp/res/fig5 > /tmp/res/fig5/fig5.log 2>&1
ls /tmp/runs_fig5 | wc -l >> /tmp/res/fig5/fig5.log
pack call2
