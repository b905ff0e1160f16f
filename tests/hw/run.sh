#!/usr/bin/env bash
# Real drivers in the loop: boots the installed Debian kernel under qemu (TCG) with the
# host's root shared read-only over 9p, loads real V4L2, libcamera (vimc), DRM/KMS (vkms,
# bochs, virtio-gpu) and GPIO (gpio-sim) drivers, and runs tests/hw/guest-tests.sh there
# against the project's unchanged binary. See docs/hw-tests.md.
#
#   tests/hw/run.sh [BINARY]        (default: $AM_HW_BINARY, else build/release/app/avatar-mirror)
#
# Environment: AM_HW_OUT (scratch, default build/hw), AM_HW_TIMEOUT (seconds for the
# guest, default 900), AM_HW_LINUX_SOURCE (a linux-source-X.Y.tar.xz to use instead of
# the installed one; it must be the same upload as the kernel); for development only,
# ignored when CI=true: AM_HW_ONLY, AM_HW_MIN_FPS, AM_HW_KMS_LOOPS, AM_HW_SANDBOX=0 (the
# mirror without the unit's sandbox; by default it runs under am-sandbox, see make_sandbox).
# Prerequisites: scripts/setup-hw.sh. Ends with one line `N passed, M failed` over the
# checks of tests/hw/checks.list (one not reported is a failure); exits non-zero when a
# check fails, the guest does not finish or qemu times out.
set -euo pipefail

repo=$(cd "$(dirname "$0")/../.." && pwd)
binary=$(realpath -m "${1:-${AM_HW_BINARY:-$repo/build/release/app/avatar-mirror}}")
out=$(realpath -m "${AM_HW_OUT:-$repo/build/hw}")
guest_timeout=${AM_HW_TIMEOUT:-900}
results="$out/results"
only=${AM_HW_ONLY:-}
min_fps=${AM_HW_MIN_FPS:-}
kms_loops=${AM_HW_KMS_LOOPS:-}
vkms_unpatched=${AM_HW_VKMS_UNPATCHED:-0}  # 1: Linux's own vkms, to reproduce its deadlock
sandbox=${AM_HW_SANDBOX:-1}
ci=false
if [ "${CI:-}" = true ]; then
  ci=true
  if [ -n "$only$min_fps$kms_loops" ] || [ "$vkms_unpatched" != 0 ] || [ "$sandbox" != 1 ]; then
    echo "hw: CI=true: ignoring AM_HW_ONLY='$only' AM_HW_MIN_FPS='$min_fps' AM_HW_KMS_LOOPS='$kms_loops' AM_HW_VKMS_UNPATCHED='$vkms_unpatched' AM_HW_SANDBOX='$sandbox'" >&2
  fi
  only="" min_fps="" kms_loops="" vkms_unpatched=0 sandbox=1
fi

die() {
  echo "hw: $*" >&2
  echo "0 passed, 1 failed"
  exit 1
}

step() {
  local name="$1" start=$SECONDS
  shift
  echo "hw: -- $name"
  "$@"
  echo "hw: -- $name: $((SECONDS - start)) s"
}

check_prerequisites() {
  local tool
  for tool in qemu-system-x86_64 modprobe modinfo cpio gzip make tar; do
    command -v "$tool" >/dev/null || die "'$tool' is missing: run scripts/setup-hw.sh"
  done
  [ -x /bin/busybox ] || die "/bin/busybox is missing: run scripts/setup-hw.sh (busybox-static)"
  [ -x "$binary" ] || die "no binary at $binary: build it first (scripts/build.sh release) or pass its path"
  case "$binary" in
    /run/* | /proc/* | /sys/* | /dev/*)
      die "the binary must be on the shared root, not under a guest tmpfs: $binary" ;;
  esac
}

# The kernel to boot: the newest in /lib/modules that has its image and its headers.
find_kernel() {
  local k
  kernel=""
  for k in $(ls -1 /lib/modules | sort -rV); do
    if [ -f "/boot/vmlinuz-$k" ] && [ -e "/lib/modules/$k/build/Makefile" ]; then
      kernel=$k
      break
    fi
  done
  [ -n "$kernel" ] || die "no kernel with image and headers in /lib/modules: run scripts/setup-hw.sh"
  kernel_series=$(echo "$kernel" | sed -E 's/^([0-9]+\.[0-9]+).*/\1/')
  kernel_version=$(dpkg-query -W -f='${Version}' "linux-image-$kernel" 2>/dev/null || echo unknown)
  echo "hw: kernel $kernel ($kernel_version)"
}

# linux-source-X.Y of the same upload as the kernel: the sources of the test drivers.
find_kernel_source() {
  if [ -n "${AM_HW_LINUX_SOURCE:-}" ]; then
    source_tarball=$AM_HW_LINUX_SOURCE
    source_version="given ($source_tarball)"
  else
    source_tarball="/usr/src/linux-source-$kernel_series.tar.xz"
    source_version=$(dpkg-query -W -f='${Version}' "linux-source-$kernel_series" 2>/dev/null || true)
    [ -n "$source_version" ] || die "linux-source-$kernel_series is not installed: run scripts/setup-hw.sh"
    [ "$source_version" = "$kernel_version" ] ||
      die "linux-source-$kernel_series is $source_version but the kernel is $kernel_version; upgrade both"
  fi
  [ -f "$source_tarball" ] || die "no kernel source tarball at $source_tarball"
}

# vkms, vimc, gpio-sim and irq_sim as out-of-tree modules, from linux-source. Cached in
# $out/modules/$kernel while the kernel and the source stay the same.
build_modules() {
  moddir="$out/modules/$kernel"
  local stamp="$moddir/.built" want
  want="$kernel_version $source_version $(cat "$repo"/tests/hw/modules/* | md5sum) unpatched=$vkms_unpatched"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    echo "hw: test drivers already built for $kernel"
    return
  fi
  rm -rf "$moddir" "$out/src"
  mkdir -p "$moddir" "$out/src"
  local top="linux-source-$kernel_series"
  tar -xJf "$source_tarball" -C "$out/src" \
    "$top/drivers/gpu/drm/vkms" "$top/drivers/media/test-drivers/vimc" \
    "$top/drivers/gpio/gpio-sim.c" "$top/drivers/gpio/gpiolib.h" "$top/kernel/irq/irq_sim.c" ||
    die "cannot extract the test drivers from $source_tarball"
  local s="$out/src/$top"
  cp "$s"/drivers/gpu/drm/vkms/*.[ch] "$s"/drivers/media/test-drivers/vimc/*.[ch] \
    "$s/drivers/gpio/gpio-sim.c" "$s/drivers/gpio/gpiolib.h" "$s/kernel/irq/irq_sim.c" "$moddir/"
  # irq_sim is built in only when a driver selects it; as a module it may not use the
  # unexported irq_to_desc, and it needs a licence to link against GPL symbols.
  sed -i 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq_safe(irqnum);/' "$moddir/irq_sim.c"
  grep -q 'generic_handle_irq_safe(irqnum)' "$moddir/irq_sim.c" ||
    die "irq_sim.c of $kernel_series no longer has the line to patch; update build_modules"
  printf '\n#include <linux/module.h>\nMODULE_LICENSE("GPL");\n' >>"$moddir/irq_sim.c"
  # vkms's vblank timer can deadlock both CPUs when its vblank is switched off (the
  # patch's header says how); that froze whole test runs.
  if [ "$vkms_unpatched" != 1 ]; then
    patch -s -d "$moddir" -p1 <"$repo/tests/hw/modules/vkms-vblank-deadlock.patch" ||
      die "vkms_crtc.c of $kernel_series no longer takes tests/hw/modules/vkms-vblank-deadlock.patch; update it"
  fi
  cp "$repo/tests/hw/modules/Kbuild" "$moddir/Kbuild"
  make -s -C "/lib/modules/$kernel/build" M="$moddir" -j2 modules >"$out/modules-build.log" 2>&1 ||
    { tail -n 30 "$out/modules-build.log" >&2; die "building the test drivers failed (log: $out/modules-build.log)"; }
  local m
  for m in vkms vimc gpio-sim irq_sim; do
    [ -f "$moddir/$m.ko" ] || die "the build made no $m.ko"
  done
  echo "$want" >"$stamp"
}

# busybox and the modules that mount the 9p root; init switches into guest-init.sh.
make_initramfs() {
  local dir="$out/initramfs" m path
  rm -rf "$dir"
  mkdir -p "$dir/bin" "$dir/modules"
  cp /bin/busybox "$dir/bin/busybox"
  : >"$dir/modules.list"
  # modprobe --show-depends lists each module after the ones it needs.
  for m in virtio_pci 9pnet_virtio 9p; do
    modprobe -S "$kernel" --show-depends "$m" | awk '$1 == "insmod" { print $2 }'
  done | awk '!seen[$0]++' | while read -r path; do
    case "$path" in
      *.ko) cp "$path" "$dir/modules/" ;;
      *.ko.xz) xz -dc "$path" >"$dir/modules/$(basename "${path%.xz}")" ;;
      *.ko.zst) zstd -qdc "$path" >"$dir/modules/$(basename "${path%.zst}")" ;;
      *) die "unexpected module file $path" ;;
    esac
    basename "${path%.*}" | sed 's/\.ko$//; s/$/.ko/' >>"$dir/modules.list"
  done
  [ -s "$dir/modules.list" ] || die "modprobe listed no modules for 9p over virtio"
  sed "s|@GUEST_INIT@|$repo/tests/hw/guest-init.sh|" "$repo/tests/hw/initramfs-init" >"$dir/init"
  chmod +x "$dir/init"
  (cd "$dir" && find . | cpio -o -H newc --quiet | gzip -1) >"$out/initramfs.gz"
  echo "hw: initramfs with $(wc -l <"$dir/modules.list") modules: $(tr '\n' ' ' <"$dir/modules.list")"
}

# The unit's sandbox for the guest, which has no systemd to apply it: the system-call
# filter, socket families, /proc options and umask read from systemd/avatar-mirror.service
# itself (its @groups expanded by this systemd's own tables), and am-sandbox, which applies
# them, drops every capability and execs the mirror. Both on the shared root.
make_sandbox() {
  sandbox_bin="" sandbox_list=""
  if [ "$sandbox" != 1 ]; then
    echo "hw: AM_HW_SANDBOX=$sandbox: the mirror runs without the unit's sandbox"
    return
  fi
  [ -f /usr/include/seccomp.h ] || die "libseccomp-dev is missing: run scripts/setup-hw.sh"
  sandbox_bin="$out/am-sandbox" sandbox_list="$out/sandbox.list"
  cc -O2 -Wall -Wextra -Werror -o "$sandbox_bin" "$repo/tests/hw/am-sandbox.c" -lseccomp ||
    die "building tests/hw/am-sandbox.c failed"
  python3 "$repo/tests/hw/seccomp-list.py" "$repo/systemd/avatar-mirror.service" "$sandbox_list" |
    sed 's/^/hw: /' || die "reading the unit's sandbox failed"
  # The sandbox must let the mirror start at all (a filter that kills it at start-up is
  # seen here in a second rather than as every check failing). Its /proc mount needs root.
  if [ "$(id -u)" -ne 0 ]; then
    echo "hw: not root: the mirror's start under am-sandbox is left to the guest"
    return
  fi
  "$sandbox_bin" "$sandbox_list" "$binary" --help >"$out/sandbox-help.txt" 2>&1 ||
    die "the mirror under am-sandbox fails at start-up (exit $?): $(tail -n 2 "$out/sandbox-help.txt" | tr '\n' ' ')"
}

# The guest reads its parameters from the writable share and leaves its results there.
prepare_results() {
  rm -rf "$results"
  mkdir -p "$results"
  cat >"$results/env.sh" <<EOF
AM_REPO='$repo'
AM_BINARY='$binary'
AM_KERNEL='$kernel'
AM_MODULES='$moddir'
AM_HW_ONLY='$only'
AM_HW_MIN_FPS='$min_fps'
AM_HW_KMS_LOOPS='$kms_loops'
AM_CI='$ci'
AM_SANDBOX='$sandbox_bin'
AM_SANDBOX_LIST='$sandbox_list'
EOF
}

# A guest whose kernel stops (both vCPUs spinning with interrupts off) cannot report
# anything itself: the guest writes a heartbeat every few seconds, and when it is older
# than $freeze_s the vCPUs' registers and stacks are read from qemu's monitor
# (qemu-state.py, into frozen-N.txt) and qemu is stopped instead of waiting for the time-out.
freeze_s=${AM_HW_FREEZE_S:-60}
boot_guest() {
  local rc=0 qpid now beat
  frozen=""
  rm -f "$out/monitor.sock" "$results/heartbeat"
  timeout --foreground -k 10 "$guest_timeout" qemu-system-x86_64 \
    -accel tcg -cpu "${AM_HW_QEMU_CPU:-qemu64}" -smp 2 -m 1536 -nographic -no-reboot -nic none \
    -vga std -device virtio-gpu-pci \
    -kernel "/boot/vmlinuz-$kernel" -initrd "$out/initramfs.gz" \
    -append "console=ttyS0 rdinit=/init panic=1 quiet loglevel=4 vt.global_cursor_default=0" \
    -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
    -virtfs "local,path=$results,mount_tag=results,security_model=none" \
    -monitor "unix:$out/monitor.sock,server=on,wait=off" \
    </dev/null >>"$out/console.log" 2>&1 &
  qpid=$!
  while kill -0 "$qpid" 2>/dev/null; do
    sleep 5
    [ -f "$results/heartbeat" ] || continue
    [ -f "$results/finished" ] && continue
    now=$(date +%s)
    beat=$(stat -c %Y "$results/heartbeat")
    if [ $((now - beat)) -gt "$freeze_s" ]; then
      boots_frozen=$((boots_frozen + 1))
      frozen="$out/frozen-$boots_frozen.txt"
      echo "hw: no heartbeat from the guest for $((now - beat)) s: reading its CPUs from qemu's monitor" >&2
      python3 "$repo/tests/hw/qemu-state.py" "$out/monitor.sock" "$results/kallsyms.txt" "$frozen" \
        >"$frozen.summary" 2>&1 || echo "hw: reading the CPUs failed: $(tail -n 1 "$frozen.summary")" >&2
      sed 's/^/hw:   /' "$frozen.summary" >&2
      kill -TERM "$qpid" 2>/dev/null
      break
    fi
  done
  wait "$qpid" || rc=$?
  qemu_rc=$rc
  if [ -n "$frozen" ]; then
    echo "hw: the guest froze (state: $frozen)" >&2
  elif [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ]; then
    echo "hw: the guest did not finish within $guest_timeout s (console: $out/console.log)" >&2
  elif [ "$rc" -ne 0 ]; then
    echo "hw: qemu exited with $rc (console: $out/console.log)" >&2
  fi
}

# After a frozen guest: the unit it was in fails (each of its checks not reported), and a
# new guest runs the units not yet started.
resume_after_freeze() {
  local unit c started summary
  unit=$(grep -o 'unit [^ ]*: start' "$results/guest.log" | tail -n 1 | sed 's/unit \(.*\): start/\1/' || true)
  started=$(grep -o 'unit [^ ]*: start' "$results/guest.log" | sed 's/unit \(.*\): start/\1/' | tr '\n' ' ' || true)
  summary=$(tr '\n' ';' <"$frozen.summary" | cut -c1-400 || true)
  for c in $(awk -v u="$unit" '!/^#/ && NF == 2 && $2 == u { print $1 }' "$repo/tests/hw/checks.list"); do
    grep -q "^[A-Z]* $c: " "$results/checks.txt" 2>/dev/null ||
      echo "FAIL $c: the guest kernel froze during unit $unit ($(basename "$frozen"): $summary)" >>"$results/checks.txt"
  done
  case $unit in
    vblankstress)
      echo "vblank stress: FAIL: the guest kernel froze ($summary)" >>"$results/loop.txt" ;;
    loop.*)
      echo "$unit" | awk -F. -v s="$summary" '{ printf "loop %s %s atomic=%s FAIL: the guest kernel froze (%s)\n", $2, $3, $4, s }' >>"$results/loop.txt" ;;
  esac
  echo "AM_HW_SKIP_UNITS='$started'" >>"$results/env.sh"
  echo "hw: a new guest for the units after $unit" >&2
}

# The checks this run must report: tests/hw/checks.list, or the groups of AM_HW_ONLY.
expected_checks() {
  awk '!/^#/ && NF == 2 { print $1, $2 }' "$repo/tests/hw/checks.list" | while read -r name unit; do
    if [ -z "$only" ] || [[ " $only " == *" ${unit%%.*} "* ]]; then echo "$name"; fi
  done
}

report() {
  local passed=0 failed=0 name line reported="$results/checks.txt" last_unit
  echo "hw: guest log: $results/guest.log, console: $out/console.log"
  [ -f "$reported" ] || : >"$reported"
  last_unit=$(grep -o 'unit [^ ]*: start' "$results/guest.log" 2>/dev/null | tail -n 1 | sed 's/unit \(.*\): start/\1/' || true)
  for name in $(expected_checks); do
    line=$(grep -m1 -E "^(PASS|FAIL) $(printf '%s' "$name" | sed 's/[.]/[.]/g'): " "$reported" || true)
    if [ -z "$line" ]; then
      if [ ! -f "$results/finished" ]; then
        line="FAIL $name: not run: the guest stopped (qemu exit $qemu_rc) during unit ${last_unit:-?}"
      else
        line="FAIL $name: not reported"
      fi
    fi
    echo "$line"
    case $line in PASS*) passed=$((passed + 1)) ;; *) failed=$((failed + 1)) ;; esac
  done
  # A failure outside the list (a setup step) still fails the run.
  while read -r line; do
    name=$(echo "$line" | sed -E 's/^FAIL ([^:]*):.*/\1/')
    # Not grep -q: its early exit would end expected_checks with SIGPIPE, and under
    # pipefail a listed check would then be counted a second time.
    expected_checks | grep -xF "$name" >/dev/null && continue
    echo "$line"
    failed=$((failed + 1))
  done < <(grep '^FAIL ' "$reported")
  if [ ! -f "$results/finished" ]; then
    echo "FAIL guest: the test script did not finish (qemu exit $qemu_rc); last console lines:"
    tail -n 15 "$out/console.log" 2>/dev/null | sed 's/^/    /' || true
    failed=$((failed + 1))
  elif [ "$qemu_rc" -ne 0 ]; then
    echo "FAIL guest: qemu exited with $qemu_rc"
    failed=$((failed + 1))
  fi
  if [ -s "$results/loop.txt" ]; then
    local loop_failed
    loop_failed=$(grep -c ' FAIL:' "$results/loop.txt" || true)
    echo "hw: KMS loops: $(grep -c ' PASS:' "$results/loop.txt") passed, $loop_failed failed (results/loop.txt)"
    failed=$((failed + loop_failed))
  fi
  echo "hw: whole run $SECONDS s"
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ] && { [ "$passed" -gt 0 ] || [ -s "$results/loop.txt" ]; }
}

main() {
  mkdir -p "$out"
  step "prerequisites" check_prerequisites
  step "kernel" find_kernel
  step "kernel source" find_kernel_source
  step "test drivers" build_modules
  step "initramfs" make_initramfs
  step "sandbox" make_sandbox
  prepare_results
  qemu_rc=0
  boots_frozen=0
  : >"$out/console.log"
  step "guest" boot_guest
  while [ -n "$frozen" ] && [ "$boots_frozen" -le "${AM_HW_MAX_FREEZES:-3}" ]; do
    resume_after_freeze
    step "guest (again)" boot_guest
  done
  report
}

main "$@"
