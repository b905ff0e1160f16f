#!/usr/bin/env bash
# Configures and builds one CMake preset (default: release) with warnings as errors.
#   scripts/build.sh [PRESET] [--target T...]   (default: every target of the preset)
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
shift || true
cmake --preset "$preset" -DAM_WERROR=ON >/dev/null
cmake --build --preset "$preset" "$@"
