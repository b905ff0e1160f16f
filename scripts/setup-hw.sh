#!/usr/bin/env bash
# Installs the Debian packages the hardware-in-the-loop tests (tests/hw/run.sh) need:
# qemu, a Debian kernel with its headers and the matching linux-source (to build the test
# drivers Debian does not ship: vkms, vimc, gpio-sim, irq_sim), busybox for the
# initramfs, and the device tools used inside the guest. Idempotent: packages already
# installed are left as they are. Nothing comes from anywhere but Debian's archive.
set -euo pipefail

packages=(
  qemu-system-x86 linux-image-amd64 linux-headers-amd64 busybox-static kmod
  v4l-utils libdrm-tests gpiod libcamera-tools libcamera-ipa
  xz-utils make gcc bc flex bison libelf-dev cpio systemd udev
  # am-sandbox: the unit's system-call filter for the mirror in the guest
  libseccomp-dev
)

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
# The guest boots with an initramfs of its own (tests/hw/run.sh): skip the minutes-long
# update-initramfs run for the host that installing a kernel image would trigger.
export INITRD=No
# Other jobs may be installing packages at the same time: wait for the lock.
apt_opts=(-o DPkg::Lock::Timeout=600 -q)

installed() {
  dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"
}

install_missing() {
  local missing=() p
  for p in "$@"; do
    installed "$p" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    return 0
  fi
  echo "setup-hw: installing ${#missing[@]} packages: ${missing[*]}"
  if [ "${updated:-0}" -eq 0 ]; then
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get "${apt_opts[@]}" update -qq
    updated=1
  fi
  $sudo env DEBIAN_FRONTEND=noninteractive INITRD=No apt-get "${apt_opts[@]}" install -y --no-install-recommends "${missing[@]}"
}

# linux-source-X.Y must be the same upload as the installed kernel: take the version
# of the image linux-image-amd64 depends on, never a hard-coded one.
kernel_source_package() {
  local kver upstream
  kver=$(ls -1 /lib/modules | sort -V | tail -n 1)
  upstream=$(echo "$kver" | sed -E 's/^([0-9]+\.[0-9]+).*/\1/')
  echo "linux-source-$upstream"
}

check_versions() {
  local kver img src
  kver=$(ls -1 /lib/modules | sort -V | tail -n 1)
  img=$(dpkg-query -W -f='${Version}' "linux-image-$kver" 2>/dev/null || true)
  src=$(dpkg-query -W -f='${Version}' "$(kernel_source_package)" 2>/dev/null || true)
  if [ -z "$img" ] || [ "$img" != "$src" ]; then
    echo "setup-hw: kernel $kver is version '$img' but $(kernel_source_package) is '$src';" \
         "they must be the same upload (apt-get upgrade both)" >&2
    exit 1
  fi
  echo "setup-hw: kernel $kver, $(kernel_source_package) $src"
}

updated=0
install_missing "${packages[@]}"
install_missing "$(kernel_source_package)"
check_versions
