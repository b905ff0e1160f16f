#!/usr/bin/env bash
# The host demo: builds the release preset and runs the mirror on the bundled real face
# clip (simulated camera, headless display). Leaves out/mirror/out.y4m and PNG snapshots.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh release
rm -rf out/mirror
build/release/app/avatar-mirror --config config/host.toml "$@"
echo "demo: $(ls out/mirror/*.png | wc -l) PNG snapshots and out/mirror/out.y4m" \
     "($(du -h out/mirror/out.y4m | cut -f1)); play it with: ffplay out/mirror/out.y4m"
