#!/usr/bin/env bash
# Installs every Debian package that the build, the host demo, the tests and the
# benchmarks need (Debian 12 "bookworm"; also Raspberry Pi OS bookworm). Idempotent:
# packages already installed are left as they are. Nothing comes from anywhere else.
set -euo pipefail

packages=(
  # build
  build-essential cmake ninja-build pkg-config git mold
  # firmware libraries
  libeigen3-dev libtomlplusplus-dev libstb-dev libyuv-dev nlohmann-json3-dev
  libavformat-dev libavcodec-dev libswscale-dev libavutil-dev
  libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri libgbm-dev libdrm-dev
  libcamera-dev libgpiod-dev libturbojpeg0-dev libsystemd-dev libtinyobjloader-dev
  libtinygltf-dev  # its header only: render compiles the implementation (render/CMakeLists.txt)
  # tests and benchmarks (references and tools, never linked into the firmware)
  googletest libgtest-dev libgmock-dev libbenchmark-dev ffmpeg
  libopencv-core-dev libopencv-imgproc-dev libopencv-video-dev libopencv-objdetect-dev opencv-data
  libdlib-dev libdlib-data
  valgrind
  # checks (lintian: scripts/package-test.sh)
  clang-format lintian
)

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages are installed"
  exit 0
fi
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
