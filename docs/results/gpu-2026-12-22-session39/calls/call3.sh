# Session 39, call 3: Fig. 5's sweep at every 0.4 finished from /tmp/runs_fig5 (call 2's command).
source docs/results/h200-2026-12-21-session38/calls/prelude.sh
mkdir -p /tmp/res/fig5
timeout $(left 560) python3 scripts/figures/fig5_defects.py --size paper --gammas 0.05,0.1 --patch 53 --replicas 1 \
  --sample-every 0.4 --device cuda --jobs 12 --runs-dir /tmp/runs_fig5 --out /tmp/res/fig5 > /tmp/res/fig5/fig5_call3.log 2>&1
ls /tmp/runs_fig5 | wc -l >> /tmp/res/fig5/fig5_call3.log
pack call3
