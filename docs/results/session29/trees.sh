#!/usr/bin/env bash
# The trees of call.sh, from main's HEAD and the two patches beside this script (run in the repository root).
set -euo pipefail
here=docs/results/session29
rm -rf .gpu/ab && mkdir -p .gpu/ab/main
git archive HEAD warpcell kernels tests scripts pyproject.toml | tar -x -C .gpu/ab/main
cp -r .gpu/ab/main .gpu/ab/sums-split && (cd .gpu/ab/sums-split && patch -s -p1 < "../../../$here/sums-split.patch")
cp -r .gpu/ab/sums-split .gpu/ab/sums-scalar && (cd .gpu/ab/sums-scalar && patch -s -p1 < "../../../$here/sums-scalar.patch")
cp "$here/call.sh" .gpu/ab/
