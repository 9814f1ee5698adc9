# session 10 call 3: CUDA tests of tf4 (trig-first + fill-pairs + forces-four), then the A/B of four trees
date
TESTS="tf4" ROUNDS=2 bash scripts/gpu_ab.sh .gpu/main .gpu/trig-fill .gpu/forces-four .gpu/tf4
mv $OUT/ab.log $OUT/ab_trees.log
date
