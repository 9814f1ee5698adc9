if [ ! -e /tmp/site/warp ]; then echo "fresh machine: no /tmp/site"; exit 1; fi
cd .gpu/final && export PYTHONPATH=/tmp/site:$PWD && mkdir -p $OUT
k=0; for p in 45 45 45 45 45 45 45 45 45 45 49 49 49 49 49 49; do k=$((k+1)); (timeout 280 python3 scripts/preset_areas.py paper --t-end 15000 --device cuda --every 15000 --set cells.patch=$p 2>&1 | grep -v "^Warp\|^Module\|^   " > $OUT/edge_p${p}_$k.log) & done; wait
for f in $OUT/edge_*.log; do echo "$(basename $f): $(tail -1 $f)"; done
