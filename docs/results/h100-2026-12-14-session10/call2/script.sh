# session 10 call 4: per-kernel widths at the paper scene, main's tree
date
BENCH_ARGS="--lanes - forces=192 forces=224 forces=224,predict=160" CELLS=896 ROUNDS=2 bash scripts/gpu_ab.sh .gpu/main
mv $OUT/ab.log $OUT/ab_lanes.log
PROFILE=1 BENCH_ARGS="--lanes - forces=224,predict=160" CELLS=896 ROUNDS=0 bash scripts/gpu_ab.sh .gpu/main
date
