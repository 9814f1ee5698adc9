# Sourced by gpu_check.sh and gpu_ab.sh on the device machine: what both do before their own work.
# CUDA_TESTS: the test files that exercise the kernels and their transfers (WARPCELL_TEST_DEVICE=cuda); set it
# to run fewer where device time is short (e.g. CUDA_TESTS="tests/test_reference.py tests/test_fused_sums.py").
CUDA_TESTS=${CUDA_TESTS:-"tests/test_reference.py tests/test_physics.py tests/test_stability.py tests/test_batch.py
  tests/test_determinism.py tests/test_fused_sums.py tests/test_transfer.py tests/test_defect_finder.py
  tests/test_patch_growth.py"}
# byte-compile the staged packages once, as pip leaves an install (stage-wheels installs with --no-compile):
# otherwise every process compiles zarr's and warp's sources again, and import and start-up times count that
[ -e /tmp/site/.compiled ] || { python3 -m compileall -q /tmp/site >/dev/null 2>&1; touch /tmp/site/.compiled; }
