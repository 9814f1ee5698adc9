# Fig. 7 at mu = 10 (the paper's scene), then Fig. 4b's passive drift over seeds
source docs/results/h200-2026-12-21-session38/calls/prelude.sh
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv > /tmp/res/gpu.txt
git log -1 --format=%h > /tmp/res/tree.txt 2>/dev/null || true
mkdir -p /tmp/res/fig7
timeout $(left 360) python3 scripts/figures/fig7_gaps.py --size paper --mu 10 --patch 53 --phi-max 2.5 \
  --gammas 0.01,0.05,0.1 --zetas 0.01,0.04,0.08 --replicas 1 --device cuda --jobs 9 --runs-dir /tmp/runs_fig7 \
  --out /tmp/res/fig7 > /tmp/res/fig7/fig7_paper_mu10.log 2>&1; echo "fig7 rc=$? at $(left 0)"
tail -12 /tmp/res/fig7/fig7_paper_mu10.log | quiet
for v in "" "--width 12" "--t-relax 100" "--patch 41"; do
  n=fig4b${v// /}; mkdir -p /tmp/res/$n
  timeout $(( $(left 540) < 100 ? $(left 540) : 100 )) python3 scripts/figures/fig4_activity_threshold.py --size paper \
    --panels b --Ks 2e-5 --Js '' --multiples 0.001,1,2 --replicas 3 --device cuda --jobs 9 $v \
    --runs-dir /tmp/runs_$n --out /tmp/res/$n > /tmp/res/$n/$n.log 2>&1; echo "$n rc=$? at $(left 0)"
  tail -2 /tmp/res/$n/$n.log | quiet
done
pack call2
