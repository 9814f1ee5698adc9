# Session 40's last resort, for a call of about 4 minutes: only the CUDA tests of the device defect finder and of the
# patch growth (call 2's first item), then the results packed.
source docs/results/h200-2026-12-21-session38/calls/prelude.sh
mkdir -p /tmp/res/tests
{ nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv; python3 -c "import warp; print(warp.__version__)"; date -u; } > /tmp/res/gpu.txt 2>&1
WARPCELL_TEST_DEVICE=cuda timeout ${BUDGET:-200} python3 -m pytest -q -p no:cacheprovider tests/test_defect_finder.py tests/test_patch_growth.py > /tmp/res/tests/finder.log 2>&1
pack call2_tests
