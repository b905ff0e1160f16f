#!/usr/bin/env bash
# Builds the release preset (warnings as errors) and runs every test through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh release
ctest --preset release "$@"
