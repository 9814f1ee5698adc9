# The sampling series of README.md, from anywhere: bash run.sh w12 2 1 0.4 0.2, or bash run.sh w24 2 0.4 0.2
# (w12: 92 cells on 128², width 12, 1 000 time units, about 5 minutes a value on 2 cores; w24: 207 cells on 192²,
# width 24, 600 time units, about 10 minutes a value). Writes every<value>.log, .csv and .png into fig5_sampling_<w>/.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
case "$1" in
  w12) scene="--lattice 128 --t-run 1000" ;;
  w24) scene="--lattice 192 --width 24 --t-run 600" ;;
  *) echo "run.sh: the first argument is the series, w12 or w24" >&2; exit 2 ;;
esac
dir="$here/fig5_sampling_$1"
shift
mkdir -p "$dir"
cd "$here/../../.."
for every in "$@"; do
  out=$(mktemp -d)
  python3 scripts/figures/fig5_defects.py --size small $scene --gammas 0.1 --zetas 0.08 --replicas 1 \
    --sample-every "$every" --out "$out" > "$dir/every$every.log" 2>&1
  mv "$out/fig5_defects.csv" "$dir/every$every.csv" && mv "$out/fig5_defects.png" "$dir/every$every.png"
  rmdir "$out"
done
