set -x
cp .gpu/s2/* /tmp/stage/ && (cd /tmp/stage && cat site.part.0* > site.tar.xz && sha256sum -c site.sha256 && mkdir -p /tmp/site && python3 -c "import tarfile; tarfile.open('site.tar.xz').extractall('/tmp/site')") || exit 1
set +x
cd .gpu/final && export PYTHONPATH=/tmp/site:$PWD && mkdir -p $OUT
python3 -m compileall -q /tmp/site >/dev/null 2>&1
for k in 1 2 3 4 5 6; do (rm -rf /tmp/pk$k.zarr; python3 -m warpcell run paper --out /tmp/pk$k.zarr --device cuda > /tmp/pk$k.log 2>&1; echo "rc=$?" >> /tmp/pk$k.log) & done; wait
for k in 1 2 3 4 5 6; do
  echo "== run $k: $(grep -v '^Warp\|^Module\|^   ' /tmp/pk$k.log | tail -3 | tr '\n' ' ')"
  if ! grep -q "rc=0" /tmp/pk$k.log; then
    (cd /tmp && tar czf $OUT/fail$k.tgz pk$k.zarr/checkpoints pk$k.zarr/zarr.json pk$k.zarr/cell* pk$k.zarr/time pk$k.zarr/step pk$k.zarr/x pk$k.zarr/y)
  fi
done
ls -la $OUT
for p in 45 49 51; do python3 scripts/bench.py --device cuda --cells 896 --steps 3000 --patch $p 2>&1 | grep "^N="; done
