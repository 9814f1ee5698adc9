#!/usr/bin/env bash
# Session 23, call B, prepared and not run (same warm machine as call A): Fig. 2 at the paper's size (896 cells on 400², 15 000 time
# units, patch 49), two replicas a point, eight runs at once on the one GPU.
set -uo pipefail
export PYTHONPATH=/tmp/site:$PWD
timeout 560 python3 scripts/figures/fig2_bend_splay.py --size paper --device cuda --replicas 2 --jobs 8 \
  --out "$OUT/fig2" 2>&1 | grep -v "^Module\|^Warp " | tee "$OUT/fig2.log"
