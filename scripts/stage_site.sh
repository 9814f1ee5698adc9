#!/usr/bin/env bash
# Stages warp-lang and zarr for the GPU machine in two device calls instead of ../shared/gpu/stage-wheels.sh's three:
# the wheels unpacked into one site directory (warp's examples and tests left out), as a tar under xz -9 (100 MB,
# where the warp wheel's zip is 150 MB), split into a 52 MiB part and the rest: the device tool carries 64 MiB,
# the tree included, and at 60 MiB the first part no longer fitted beside the tree (session 37). One call fewer is
# one start fewer that can fail, and one fewer gap in which a warm machine can be taken back. Run from the project's
# root, after stage-wheels.sh has written .gpu/1-3 (about 3 minutes on two cores):
#   bash scripts/stage_site.sh
# It writes .gpu/s1 and .gpu/s2 (git-ignored with .gpu/) and prints the two calls.
set -euo pipefail
root=$(git rev-parse --show-toplevel)
cd "$root"
[ -f .gpu/3/warp.name ] || { echo "stage_site.sh: no .gpu/3/warp.name; run bash ../shared/gpu/stage-wheels.sh first" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat .gpu/1/warp.part.0* .gpu/2/warp.part.0* .gpu/3/warp.part.0* > "$work/$(cat .gpu/3/warp.name)"
(cd "$work" && sha256sum -c "$root/.gpu/3/warp.sha256" >/dev/null)
python3 - "$work" .gpu/3/*.whl <<'PY'
import sys, zipfile, pathlib, shutil
work = pathlib.Path(sys.argv[1])
for wheel in [*work.glob("*.whl"), *map(pathlib.Path, sys.argv[2:])]:
    zipfile.ZipFile(wheel).extractall(work / "site")
for unused in ("examples", "tests"):
    shutil.rmtree(work / "site" / "warp" / unused)
PY
tar -C "$work/site" -cf - . | xz -9 -T0 > "$work/site.tar.xz"
rm -rf .gpu/s1 .gpu/s2 && mkdir -p .gpu/s1 .gpu/s2
(cd "$work" && sha256sum site.tar.xz > site.sha256 && split -b 52M -d site.tar.xz site.part.)
mv "$work/site.part.00" .gpu/s1/ && mv "$work/site.part.01" "$work/site.sha256" .gpu/s2/
du -sh .gpu/s1 .gpu/s2
cat <<'TXT'

Two device calls in a row (the machine stays warm ~30 s between calls; /tmp lasts while it is warm):
 1. carry [".gpu/s1"]   command: mkdir -p /tmp/stage && cp .gpu/s1/* /tmp/stage/
 2. carry [".gpu/s2", ...what the work needs]   command:
    cp .gpu/s2/* /tmp/stage/ && (cd /tmp/stage && cat site.part.0* > site.tar.xz && sha256sum -c site.sha256 &&
    mkdir -p /tmp/site && python3 -c "import tarfile; tarfile.open('site.tar.xz').extractall('/tmp/site')") && <the work>
Every later call on the same warm machine starts with:  export PYTHONPATH=/tmp/site:$PWD
TXT
