# sourced at the start of every call after staging
export PYTHONPATH=/tmp/site:$PWD
rm -rf warpcell/kernels && cp -r kernels warpcell/kernels
mkdir -p /tmp/res
t0=$(date +%s)
left() { echo $(( $1 - ($(date +%s) - t0) )); }
pack() { tar -C /tmp/res -cf "$OUT/$1.tar" . ; ls -la "$OUT"; }
quiet() { grep -v "^Module\|^Warp " ; }
