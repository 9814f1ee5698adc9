# The sampling series of ../README.md, from anywhere: bash run.sh 2 1 0.4 0.2 (about 5 minutes a value on 2 cores).
# Writes every<value>.log, .csv and .png beside this file.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../../../.."
for every in "$@"; do
  out=$(mktemp -d)
  python3 scripts/figures/fig5_defects.py --size small --lattice 128 --t-run 1000 --gammas 0.1 --zetas 0.08 \
    --replicas 1 --sample-every "$every" --out "$out" > "$here/every$every.log" 2>&1
  mv "$out/fig5_defects.csv" "$here/every$every.csv" && mv "$out/fig5_defects.png" "$here/every$every.png"
  rmdir "$out"
done
