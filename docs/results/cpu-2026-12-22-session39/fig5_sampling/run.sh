cd /work/main
for every in "$@"; do
  python3 scripts/figures/fig5_defects.py --size small --lattice 128 --t-run 1000 --gammas 0.1 --zetas 0.08 \
    --replicas 1 --sample-every $every --out /tmp/series/e$every > /tmp/series/e$every.log 2>&1
done
