#!/usr/bin/env bash
# Installs what the aarch64 cross build (CMake preset "aarch64") needs on a Debian 12
# "bookworm" x86-64 host: Debian's cross compiler (crossbuild-essential-arm64), qemu-user
# to run the tests, and the arm64 -dev packages the firmware links, installed multiarch
# (dpkg --add-architecture arm64) under /usr/lib/aarch64-linux-gnu. Idempotent: does
# nothing when everything is there. Packages by name only, from Debian's archive.
#
# Multi-Arch: same packages must have the same version for amd64 and arm64, so apt may
# upgrade the amd64 copies of shared libraries (libc6, zlib1g, ...) to the archive's
# current point release while installing their arm64 twins. That is an ordinary
# bookworm update; on a freshly set-up machine the versions already agree.
set -euo pipefail

host_packages=(
  crossbuild-essential-arm64 qemu-user qemu-user-binfmt
  cmake ninja-build pkg-config mold libeigen3-dev nlohmann-json3-dev  # headers only (Architecture: all)
)
# The firmware's libraries (cmake/Dependencies.cmake), GoogleTest, and Mesa's EGL with
# llvmpipe so that the GL tests can run under qemu. No OpenCV and no Google Benchmark:
# they are test/bench references only (the tests that compare against OpenCV are left
# out of the aarch64 build, see docs/cross-build.md).
arm64_packages=(
  libtomlplusplus-dev libstb-dev libyuv-dev
  libavformat-dev libavcodec-dev libswscale-dev libavutil-dev
  libegl-dev libgles-dev libgbm-dev libdrm-dev libegl-mesa0 libgl1-mesa-dri
  libcamera-dev libgpiod-dev libturbojpeg0-dev libsystemd-dev libtinyobjloader-dev libtinygltf-dev
  libgtest-dev libgmock-dev
)

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi

wanted=("${host_packages[@]}")
for p in "${arm64_packages[@]}"; do wanted+=("$p:arm64"); done

missing=()
for p in "${wanted[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup-cross: all ${#wanted[@]} packages are installed"
else
  export DEBIAN_FRONTEND=noninteractive
  apt_opts=(-o DPkg::Lock::Timeout=600)
  if ! dpkg --print-foreign-architectures | grep -qx arm64; then
    echo "setup-cross: adding the arm64 architecture to dpkg"
    $sudo dpkg --add-architecture arm64
  fi
  echo "setup-cross: installing ${#missing[@]} packages: ${missing[*]}"
  $sudo apt-get "${apt_opts[@]}" update -qq
  $sudo apt-get "${apt_opts[@]}" install -y -q --no-install-recommends "${missing[@]}"
fi

# Tests start avatar-mirror and avatar-tool as child processes; under qemu-user an
# aarch64 child runs only through the kernel's binfmt_misc. systemd-binfmt registers
# qemu-user-binfmt's entry at boot; on machines without systemd (containers, CI VMs)
# register that same entry here.
binfmt=/proc/sys/fs/binfmt_misc
if [ ! -e "$binfmt/qemu-aarch64" ]; then
  if [ ! -e "$binfmt/register" ]; then
    $sudo mount -t binfmt_misc binfmt_misc "$binfmt"
  fi
  $sudo sh -c "cat /usr/lib/binfmt.d/qemu-aarch64.conf > $binfmt/register"
  echo "setup-cross: registered qemu-aarch64 with binfmt_misc"
fi
