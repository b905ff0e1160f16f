#!/usr/bin/env bash
# Cross-builds the firmware and its tests for aarch64 (CMake preset "aarch64", warnings as
# errors) and runs the tests that need no GPU under qemu-aarch64 through ctest. Needs
# scripts/setup-cross.sh first. Extra arguments go to ctest (e.g. -R Lk). Prints the time
# of each part. It builds the programs and the test executables that run here; the GL
# tests (golden images, headless runs) also pass under qemu with Mesa's softpipe but take
# about 10 minutes more: cmake --build --preset aarch64 (every target), then
# ctest --preset aarch64-gl. HeadPose.DoesNotDrift (120 frames, 56 s under qemu) is left to
# the host's runs, as under ASan: HeadPose.FollowsTurnsOfFortyFiveDegreesAndNods runs 90
# frames of the same turns and nods through the same code here.
set -euo pipefail
cd "$(dirname "$0")/.."

for tool in aarch64-linux-gnu-g++ qemu-aarch64 cmake ninja; do
  if ! command -v "$tool" >/dev/null; then
    echo "cross-test: $tool is missing; run scripts/setup-cross.sh first" >&2
    exit 1
  fi
done
if [ ! -e /proc/sys/fs/binfmt_misc/qemu-aarch64 ]; then
  echo "cross-test: qemu-aarch64 is not registered with binfmt_misc (the tests that start" \
       "avatar-mirror would fail); run scripts/setup-cross.sh first" >&2
  exit 1
fi

start=$SECONDS
cmake --preset aarch64 -DAM_WERROR=ON >/dev/null
# The executables whose tests the aarch64 preset runs. test_integration holds only GL-labelled
# tests, which it leaves out; test_render's CPU-only tests (label "render": meshes, RBF,
# glTF, prepared avatars) are left to the host's release and ASan runs, to keep CI's time.
cmake --build --preset aarch64 --target avatar-mirror avatar-tool test_core test_vision test_hal \
  test_app test_tools fuzz_config fuzz_y4m fuzz_uri fuzz_status fuzz_gltf fuzz_avatar_asset
built=$SECONDS
echo "cross-test: aarch64 build: $((built - start)) s"

status=0
ctest --preset aarch64 "$@" || status=$?
echo "cross-test: aarch64 tests under qemu: $((SECONDS - built)) s"
echo "cross-test: total: $((SECONDS - start)) s"
exit $status
