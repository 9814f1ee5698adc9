# Session 39, call 3: Fig. 5's sweep finished from /tmp/runs_fig5 (call 2's command), then, side by side, the
# sampling series at gamma = 0.1, zeta = +-0.08 (3 000 time units at every 1, 0.4 and 0.2 = every step) and
# gamma = 0.01's Fig. 6 runs at patch 81 and dt 0.1.
source docs/results/h200-2026-12-21-session38/calls/prelude.sh
mkdir -p /tmp/res/fig5 /tmp/res/f6 /tmp/res/series
timeout $(left 250) python3 scripts/figures/fig5_defects.py --size paper --gammas 0.05,0.1 --patch 53 --replicas 1 \
  --device cuda --jobs 12 --runs-dir /tmp/runs_fig5 --out /tmp/res/fig5 > /tmp/res/fig5/fig5_call3.log 2>&1
for every in 1 0.4 0.2; do
  mkdir -p /tmp/res/series/e$every
  timeout $(left 560) python3 scripts/figures/fig5_defects.py --size paper --gammas 0.1 --zetas 0.08 --t-run 3000 \
    --sample-every $every --replicas 1 --device cuda --jobs 2 --out /tmp/res/series/e$every \
    > /tmp/res/series/e$every/f.log 2>&1 &
done
timeout $(left 560) python3 scripts/figures/fig6_flow.py --size paper --gammas 0.01 --zetas 0.01,0.08 --patch 81 \
  --dt 0.1 --phi-max 2.5 --replicas 1 --device cuda --jobs 4 --out /tmp/res/f6 > /tmp/res/f6/f.log 2>&1 &
wait
pack call3
