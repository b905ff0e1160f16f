#!/usr/bin/env bash
# Runs inside the qemu guest (started by guest-init.sh): loads the real drivers and checks
# the project's unchanged binary against them. Every check writes one line
# `PASS name: numbers` or `FAIL name: why` to $results/checks.txt; run.sh counts them.
#   guest-tests.sh RESULTS_DIR      (RESULTS_DIR/env.sh: AM_REPO, AM_BINARY, AM_MODULES)
set -uo pipefail  # no -e: a failing check is recorded and the next one still runs
# Job control: each unit below runs as a background job in its own process group, so a
# unit that hangs is killed whole (its tools and mirror runs with it) and the next unit
# still runs.
set -m

results=$1
# shellcheck source=/dev/null
. "$results/env.sh"
bin=$AM_BINARY
# The mirror runs under the unit's system-call filter, socket families, /proc and no
# capabilities (am-sandbox with the list run.sh wrote from systemd/avatar-mirror.service),
# so that a filter that breaks a device fails here; AM_HW_SANDBOX=0 (not under CI) runs
# it bare.
mirror_cmd=("$bin")
[ -n "${AM_SANDBOX:-}" ] && mirror_cmd=("$AM_SANDBOX" "$AM_SANDBOX_LIST" "$bin")
work=$results/work
checks=$results/checks.txt
mkdir -p "$work"
skip_units=${AM_HW_SKIP_UNITS:-}  # set by run.sh for a new guest after a frozen one
[ -n "$skip_units" ] || : >"$checks"
list=$AM_REPO/tests/hw/checks.list
# Development knobs; under CI the full, fixed suite runs with the default limits.
only=${AM_HW_ONLY:-}  # a space-separated subset of the groups below
min_fps=${AM_HW_MIN_FPS:-3}
kms_loops=${AM_HW_KMS_LOOPS:-30}
if [ "${AM_CI:-}" = true ]; then
  only="" min_fps=3
fi

note() { echo "guest: [${SECONDS}s] $*"; echo "[${SECONDS}s] $*" >"$work/last-step"; }
pass() { echo "PASS $1: $2" | tee -a "$checks"; }
fail() { echo "FAIL $1: $2" | tee -a "$checks"; }
reported() { grep -q "^[A-Z]* $1: " "$checks"; }
now_ms() { echo $(($(date +%s%N) / 1000000)); }
# check NAME CONDITION-COMMAND DETAILS: PASS or FAIL with the details either way.
check() {
  local name=$1 cond=$2 details=$3
  if eval "$cond"; then pass "$name" "$details"; else fail "$name" "$details [wanted: $cond]"; fi
}

# --- helpers ---------------------------------------------------------------------------

load() {  # load a module of the installed kernel, or a test driver built by run.sh
  local m=$1
  shift
  if [ -f "$AM_MODULES/$m.ko" ]; then
    local dep
    for dep in $(modinfo -F depends "$AM_MODULES/$m.ko" | tr ',' ' '); do
      [ -f "$AM_MODULES/$dep.ko" ] && { load "$dep" || return 1; continue; }
      modprobe "$dep" || return 1
    done
    grep -q "^${m//-/_} " /proc/modules || insmod "$AM_MODULES/$m.ko" "$@"
  else
    modprobe "$m" "$@"
  fi
}

# The numbers of the mirror's closing line, as shell variables: captured processed ...
done_numbers() {  # LOG
  local line
  line=$(grep -o 'done: captured .*' "$1" | tail -n 1)
  captured=$(echo "$line" | sed -nE 's/.*captured ([0-9]+).*/\1/p')
  processed=$(echo "$line" | sed -nE 's/.*processed ([0-9]+).*/\1/p')
  rendered=$(echo "$line" | sed -nE 's/.*rendered ([0-9]+).*/\1/p')
  dropped=$(echo "$line" | sed -nE 's/.*dropped ([0-9]+).*/\1/p')
  corrupt=$(echo "$line" | sed -nE 's/.*corrupt ([0-9]+).*/\1/p')
  stalls=$(echo "$line" | sed -nE 's/.*stalls ([0-9]+).*/\1/p')
  reconnects=$(echo "$line" | sed -nE 's/.*reconnects ([0-9]+).*/\1/p')
  : "${captured:=-1}" "${processed:=-1}" "${rendered:=-1}" "${dropped:=-1}" "${corrupt:=-1}"
  : "${stalls:=-1}" "${reconnects:=-1}"
}

# Highest "N fps rendered" (or processed) of the stats lines: a steady-state rate.
stats_fps() {  # LOG rendered|processed
  grep -o "[0-9.]* fps $2" "$1" | awk '{ if ($1 > m) m = $1 } END { printf "%.1f", m + 0 }'
}

# Run the mirror in the foreground: mirror LOG TIMEOUT_S ARGS...; sets rc and the numbers.
mirror() {
  local log=$1 limit=$2
  shift 2
  note "avatar-mirror $*"
  local t0=$SECONDS
  timeout -k 5 "$limit" "${mirror_cmd[@]}" "$@" >"$log" 2>&1
  rc=$?
  elapsed=$((SECONDS - t0))
  done_numbers "$log"
  sed 's/^/    | /' "$log" | tail -n 25
}

# Start the mirror in the background: mirror_bg LOG ARGS...; sets mpid.
mirror_bg() {
  local log=$1
  shift
  note "avatar-mirror $* (background)"
  "${mirror_cmd[@]}" "$@" >"$log" 2>&1 &
  mpid=$!
}
# Stop it with SIGTERM (a clean stop on request) and collect its numbers; stop_ms is the
# time from SIGTERM to the exit. A mirror that does not exit within 30 s is killed; one
# that survives SIGKILL (stuck in the kernel) is left behind, with its state captured,
# instead of waiting for it forever.
mirror_stop() {  # LOG
  local t0 i
  open_devices "$mpid" "$(basename "$1" .log)" >>"$work/open-devices.txt"
  t0=$(now_ms)
  kill -TERM "$mpid" 2>/dev/null
  for i in $(seq 1 300); do
    kill -0 "$mpid" 2>/dev/null || break
    sleep 0.1
  done
  stop_ms=$(($(now_ms) - t0))
  if kill -0 "$mpid" 2>/dev/null; then
    note "the mirror did not exit within 30 s of SIGTERM: capturing its state, killing it"
    stuck_state "$work/stuck-$(basename "$1" .log)-sigterm.txt" "$mpid"
    kill -KILL "$mpid"
    for i in $(seq 1 50); do
      kill -0 "$mpid" 2>/dev/null || break
      sleep 0.1
    done
  fi
  if kill -0 "$mpid" 2>/dev/null; then
    note "the mirror survived SIGKILL (stuck in the kernel); not waiting for it"
    rc=137
  else
    wait "$mpid"
    rc=$?
  fi
  done_numbers "$1"
  sed 's/^/    | /' "$1" | tail -n 25
}

# The character devices a process has open: "RUN PATH MAJOR CLASS", CLASS being the
# major's name in /proc/devices (what a unit's DeviceAllow=char-CLASS allows).
open_devices() {  # PID RUN
  local fd path major
  for fd in /proc/"$1"/fd/*; do
    path=$(readlink "$fd" 2>/dev/null) || continue
    [ -c "$path" ] || continue
    major=$((0x$(stat -L -c %t "$fd" 2>/dev/null || echo 0)))
    echo "$2 $path $major $(awk -v m="$major" '/^Character devices:/ { c = 1; next } /^$/ { c = 0 } c && $1 == m { print $2 }' /proc/devices)"
  done | sort -u
}

# Reads a file that may block (a debugfs file whose read takes the modeset locks) for
# at most SECONDS; a reader stuck in the kernel is left behind.
read_bounded() {  # FILE SECONDS
  local tmp i
  tmp=$(mktemp)
  cat "$1" >"$tmp" 2>&1 &
  local pid=$!
  for i in $(seq 1 $(($2 * 10))); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null; then
    kill -KILL "$pid" 2>/dev/null
    echo "(reading $1 did not finish within $2 s)"
  fi
  cat "$tmp"
  rm -f "$tmp"
}

# A process and all its descendants (`timeout` puts its command in a process group of its
# own, so the unit's process group alone would miss those).
tree_pids() {  # PID
  local p f kids=" $1 " changed=1
  local -A parent=()
  for p in /proc/[0-9]*; do
    f=$(sed 's/.*) //' "$p/stat" 2>/dev/null) || continue
    # shellcheck disable=SC2086
    set -- $f  # state ppid ...
    parent[${p#/proc/}]=${2:-0}
  done
  while [ $changed -eq 1 ]; do
    changed=0
    for p in "${!parent[@]}"; do
      if [[ "$kids" != *" $p "* && "$kids" == *" ${parent[$p]} "* ]]; then
        kids+="$p "
        changed=1
      fi
    done
  done
  echo $kids
}

# What a process that stopped making progress is doing: each thread's state, wchan and
# kernel stack, the mirror's last stats line, the CRTCs' atomic state in DRM debugfs and
# the kernel's list of blocked tasks (sysrq w).
stuck_state() {  # FILE PID...
  local out=$1 p t log
  shift
  {
    echo "== $(date -u +%T) guest ${SECONDS}s, last step: $(cat "$work/last-step" 2>/dev/null)"
    for p in "$@"; do
      [ -d "/proc/$p" ] || { echo "== pid $p: gone"; continue; }
      echo "== pid $p: $(tr '\0' ' ' <"/proc/$p/cmdline")"
      for t in /proc/"$p"/task/*; do
        echo "-- task ${t##*/} $(cat "$t/comm" 2>/dev/null): $(grep '^State:' "$t/status" 2>/dev/null | cut -f2), wchan $(cat "$t/wchan" 2>/dev/null)"
        sed 's/^/     /' "$t/stack" 2>/dev/null
      done
      log=$(readlink "/proc/$p/fd/2" 2>/dev/null)
      if [ -f "$log" ]; then
        echo "-- $log: last stats line: $(grep 'stats:' "$log" | tail -n 1)"
        tail -n 5 "$log" | sed 's/^/     /'
      fi
    done
    local d
    for d in /sys/kernel/debug/dri/[0-9]; do
      [ -f "$d/state" ] || continue
      echo "== $d ($(cut -d' ' -f1 "$d/name")): state"
      read_bounded "$d/state" 3 | grep -vE '^\s*$' | sed 's/^/     /' | head -n 60
    done
    echo w >/proc/sysrq-trigger
    sleep 0.5
    echo "== blocked tasks (sysrq w), last kernel lines"
    dmesg | tail -n 80 | sed 's/^/     /'
  } >>"$out" 2>&1
  note "state captured in $out"
}

wait_for() {  # SECONDS COMMAND: poll until COMMAND (a string, eval'ed) succeeds
  local deadline=$((SECONDS + $1))
  while [ $SECONDS -lt $deadline ]; do
    eval "$2" && return 0
    sleep 0.2
  done
  return 1
}

config() {  # NAME TOML-BODY: write a config file, print its path
  printf '%s\n' "$2" >"$work/$1.toml"
  echo "$work/$1.toml"
}

# Count VIDIOC_STREAMON calls the V4L2 core logged for /dev/video0 (dev_debug).
streamons() { dmesg | grep -c 'VIDIOC_STREAMON' || true; }

# --- V4L2 on vivid ---------------------------------------------------------------------

vivid_setup() {
  load vivid n_devs=1 node_types=0x1 || { fail v4l2.vivid "modprobe vivid failed"; return 1; }
  wait_for 5 '[ -c /dev/video0 ]' || { fail v4l2.vivid "no /dev/video0"; return 1; }
  v4l2-ctl -d /dev/video0 --list-formats >"$work/vivid-formats.txt" 2>&1
  v4l2-ctl -d /dev/video0 --all >"$work/vivid-all.txt" 2>&1
  note "vivid formats: $(grep -o "'[A-Z0-9 ]*'" "$work/vivid-formats.txt" | tr -d "'" | tr '\n' ' ')"
  # Log the V4L2 ioctls of the node (stream on/off visible in dmesg).
  echo 1 >/sys/class/video4linux/video0/dev_debug
  reported v4l2.vivid || pass v4l2.vivid "/dev/video0: $(v4l2-ctl -d /dev/video0 --info | sed -n 's/.*Card type *: //p')"
}

test_v4l2() {
  vivid_setup || return
  local cfg fmt fourcc
  cfg=$(config v4l2 $'[camera]\ntimeout_ms = 1500\nrestart_delay_ms = 300\n[log]\nstats_every_s = 1')

  for fmt in yuyv nv12 i420 mjpeg; do
    case $fmt in yuyv) fourcc=YUYV ;; nv12) fourcc=NV12 ;; i420) fourcc=YU12 ;; mjpeg) fourcc=MJPG ;; esac
    if ! grep -q "'$fourcc'" "$work/vivid-formats.txt"; then
      note "vivid does not offer $fourcc: format=$fmt not tested"
      continue
    fi
    mirror "$work/v4l2-$fmt.log" 60 --config "$cfg" --camera "v4l2:/dev/video0?format=$fmt" \
      --display none --frames 40 --track-csv "$work/v4l2-$fmt.csv"
    local rows
    rows=$(($(wc -l <"$work/v4l2-$fmt.csv" 2>/dev/null || echo 1) - 1))
    check "v4l2.capture.$fmt" '[ $rc -eq 0 ] && [ $processed -eq 40 ] && [ $rows -eq 40 ] && [ $corrupt -eq 0 ]' \
      "exit $rc, captured $captured, processed $processed, tracker rows $rows, corrupt $corrupt, $(grep -m1 -o '640x480 .* fps' "$work/v4l2-$fmt.log"), ${elapsed} s with start-up"
  done

  # A damaged buffer (vivid's inject_v4l2_buf_flag_error) is counted corrupt and dropped;
  # no frames (100 % dropped buffers) is a stall: the app stops and restarts the stream;
  # an unbound device is a disconnect, and the app reopens it when it is bound again.
  local before after
  before=$(streamons)
  mirror_bg "$work/v4l2-faults.log" --config "$cfg" --camera v4l2:/dev/video0 --display none
  wait_for 30 'grep -q "fps processed" "$work/v4l2-faults.log"'
  v4l2-ctl -d /dev/video0 --set-ctrl=inject_v4l2_buf_flag_error=1
  sleep 0.5
  v4l2-ctl -d /dev/video0 --set-ctrl=inject_v4l2_buf_flag_error=1
  sleep 1
  v4l2-ctl -d /dev/video0 --set-ctrl=percentage_of_dropped_buffers=100
  wait_for 10 'grep -q "no frame for" "$work/v4l2-faults.log"'
  v4l2-ctl -d /dev/video0 --set-ctrl=percentage_of_dropped_buffers=0
  sleep 2
  local stall_before_unbind after_stall
  stall_before_unbind=$(grep -c 'no frame for' "$work/v4l2-faults.log")
  after_stall=$(streamons)
  local dev
  dev=$(basename "$(readlink -f /sys/class/video4linux/video0/device)")
  echo "$dev" >/sys/bus/platform/drivers/vivid/unbind
  wait_for 10 'grep -q "disconnected" "$work/v4l2-faults.log"'
  sleep 1
  echo "$dev" >/sys/bus/platform/drivers/vivid/bind
  wait_for 10 '[ -c /dev/video0 ]'
  echo 1 >/sys/class/video4linux/video0/dev_debug 2>/dev/null
  wait_for 15 'grep -q "back" "$work/v4l2-faults.log"'
  sleep 3
  mirror_stop "$work/v4l2-faults.log"
  after=$(streamons)
  local after_back
  after_back=$(sed -n '/: back/,$p' "$work/v4l2-faults.log" | grep -o '[0-9.]* fps processed' | awk '$1 > 0' | wc -l)
  check v4l2.corrupt '[ $corrupt -ge 1 ]' "corrupt frames dropped: $corrupt"
  # The first start and at least one restart before the unbind: two STREAMONs or more.
  check v4l2.stall-restart '[ $stall_before_unbind -ge 1 ] && [ $stalls -ge 1 ] && [ $((after_stall - before)) -ge 2 ]' \
    "stalls $stalls (100 % dropped buffers), STREAMON calls in the kernel log $before -> $after_stall before the unbind, $after at the end"
  check v4l2.unbind-reconnect '[ $rc -eq 0 ] && [ $reconnects -ge 1 ] && [ $after_back -ge 1 ]' \
    "exit $rc ${stop_ms} ms after SIGTERM, reconnects $reconnects, stats lines with frames after the rebind $after_back, captured $captured"
}


# --- DRM/KMS on vkms, bochs and virtio-gpu ---------------------------------------------

# The DRM minor of a driver, from debugfs (vkms has no bus driver link in sysfs).
drm_minor() {  # DRIVER
  local n
  for n in /sys/kernel/debug/dri/*/name; do
    if grep -q "^$1 " "$n"; then basename "$(dirname "$n")"; fi
  done | sort -n | head -n 1 | grep .
}

kms_setup() {
  # vkms first: card0 (and the console's framebuffer); then the emulated PCI cards.
  load vkms || { fail kms.vkms "loading vkms failed"; return 1; }
  load bochs || note "bochs did not load"
  load virtio_gpu || note "virtio_gpu did not load"
  sleep 1
  ls -l /dev/dri >"$work/dri.txt" 2>&1
  for d in /sys/kernel/debug/dri/*/name; do note "$d: $(cat "$d")"; done
  save_kallsyms
}

# Stats lines that saw frames rendered.
rendering() { grep -o '[0-9.]* fps rendered' "$1" | awk '$1 > 0' | wc -l; }

# CRCs of the frames vkms scans out, for SECONDS: one "frame crc" line per vblank.
crc_capture() {  # MINOR SECONDS FILE
  timeout -k 1 "$2" cat "/sys/kernel/debug/dri/$1/crtc-0/crc/data" >"$3.raw" 2>/dev/null
  # Each entry comes with a NUL; only whole lines count (the read is cut off by the time-out).
  tr -d '\000' <"$3.raw" | awk 'NF == 2 && length($1) == 10 && length($2) == 10 { print $1, $2 }' >"$3"
  true
}
crc_count() { wc -l <"$1"; }
crc_distinct() { awk '{ print $2 }' "$1" | sort -u | wc -l; }
crc_dominant() { awk '{ n[$2]++ } END { for (c in n) if (n[c] > m) m = n[c]; print m + 0 }' "$1"; }
crc_last() { tail -n 1 "$1" | awk '{ print $2 }'; }

crtc_state() {  # MODULE: modetest's CRTC table (id, fb, position, size, mode)
  modetest -M "$1" -p 2>/dev/null | sed -n '/^CRTCs:/,/^Planes:/p' | grep -v '^Planes:' |
    grep -v '^\s*props:' | grep -vE '^\s+[0-9]+ [A-Z_]+:|flags:|values:|enums:|value:|^\s*$' | head -n 4
}

test_kms_vkms() {
  local minor card
  minor=$(drm_minor vkms) || { fail kms.vkms "no vkms DRM device in debugfs"; return; }
  card=/dev/dri/card$minor
  # A camera picture that moves (vivid's moving colour bars) or does not (no movement, no
  # text overlay); 320x180 because vivid's webcam gives 60 fps only at that size.
  local cfg
  cfg=$(config kms "$kms_config")
  v4l2-ctl -d /dev/video0 --set-ctrl=osd_text_mode=2,horizontal_movement=6,vertical_movement=3
  crtc_state vkms >"$work/kms-crtc-before.txt"
  crc_capture "$minor" 2 "$work/crc-before.txt"
  mirror_bg "$work/kms-vkms.log" --config "$cfg" --camera v4l2:/dev/video0 --display "kms:?card=$card&mode=640x480"
  wait_for 60 '[ $(rendering "$work/kms-vkms.log") -ge 2 ]'
  crc_capture "$minor" 4 "$work/crc-moving.txt"
  v4l2-ctl -d /dev/video0 --set-ctrl=horizontal_movement=3
  sleep 3
  crc_capture "$minor" 4 "$work/crc-static.txt"
  v4l2-ctl -d /dev/video0 --set-ctrl=osd_text_mode=0
  mirror_stop "$work/kms-vkms.log"
  sleep 1
  crtc_state vkms >"$work/kms-crtc-after.txt"
  crc_capture "$minor" 2 "$work/crc-after.txt"
  local fps mode moving moving_n static static_n
  fps=$(stats_fps "$work/kms-vkms.log" rendered)
  mode=$(grep -o 'display kms.* page flips.*' "$work/kms-vkms.log" | head -n 1)
  moving=$(crc_distinct "$work/crc-moving.txt"); moving_n=$(crc_count "$work/crc-moving.txt")
  static=$(crc_distinct "$work/crc-static.txt"); static_n=$(crc_count "$work/crc-static.txt")
  check kms.vkms.run '[ $rc -eq 0 ] && [ $rendered -ge 20 ]' \
    "exit $rc ${stop_ms} ms after SIGTERM, rendered $rendered, processed $processed; $mode"
  local vblank_hz
  # The CRC lines carry vkms's vblank counter: their rate over the 4 s window (60 Hz;
  # 54-58 Hz measured, the guest's timers run slow under TCG on a loaded host).
  local first last
  first=$(head -n 1 "$work/crc-moving.txt" | awk '{ print $1 }'); last=$(tail -n 1 "$work/crc-moving.txt" | awk '{ print $1 }')
  vblank_hz=$(( (${last:-0} - ${first:-0}) / 4 ))
  check kms.vkms.fps '[ ${fps%.*} -ge $min_fps ] && [ ${fps%.*} -le 61 ] && [ $vblank_hz -ge 45 ] && [ $vblank_hz -le 65 ]' \
    "$fps fps rendered and page-flipped (best stats line), vkms vblank rate $vblank_hz Hz, camera 60 fps; present ms mean/max of the last line: $(grep -o 'present [0-9./]*' "$work/kms-vkms.log" | tail -n 1)"
  local moving_top static_top
  moving_top=$(crc_dominant "$work/crc-moving.txt"); static_top=$(crc_dominant "$work/crc-static.txt")
  # Moving: many pictures, none on screen for most of the window. Still: one picture for
  # at least 90 % of the vblanks (a few 1-4 vblank transients are seen under TCG).
  check kms.vkms.crc-moving '[ $moving_n -ge 120 ] && [ $moving -ge 5 ] && [ $((moving_top * 2)) -lt $moving_n ]' \
    "moving picture: $moving distinct CRCs in $moving_n vblanks (4 s), the commonest on $moving_top"
  check kms.vkms.crc-static '[ $static_n -ge 120 ] && [ $((static_top * 10)) -ge $((static_n * 9)) ]' \
    "still picture: one CRC on $static_top of $static_n vblanks (4 s), $static distinct"
  local before_crc after_crc
  before_crc=$(crc_last "$work/crc-before.txt"); after_crc=$(crc_last "$work/crc-after.txt")
  check kms.vkms.restore 'cmp -s "$work/kms-crtc-before.txt" "$work/kms-crtc-after.txt" && [ "$before_crc" = "$after_crc" ]' \
    "CRTC before: $(head -n 3 "$work/kms-crtc-before.txt" | tail -n 1 | tr -s ' '); after: $(head -n 3 "$work/kms-crtc-after.txt" | tail -n 1 | tr -s ' '); scanout CRC before $before_crc, after $after_crc"
}

test_kms_card() {  # DRIVER
  local minor
  local drv=$1
  minor=$(drm_minor "$drv") || { fail "kms.$drv" "no $drv DRM device"; return; }
  local cfg
  cfg=$(config kms "$kms_config")
  mirror_bg "$work/kms-$1.log" --config "$cfg" --camera v4l2:/dev/video0 --display "kms:?card=/dev/dri/card$minor&mode=640x480"
  wait_for 60 '[ $(rendering "$work/kms-$drv.log") -ge 3 ]'
  mirror_stop "$work/kms-$1.log"
  local fps mode
  fps=$(stats_fps "$work/kms-$1.log" rendered)
  mode=$(grep -o 'display kms.* page flips.*' "$work/kms-$1.log" | head -n 1)
  check "kms.$drv" '[ $rc -eq 0 ] && [ $rendered -ge 5 ]' \
    "exit $rc ${stop_ms} ms after SIGTERM, rendered $rendered, $fps fps; $mode"
}

# Multisampling off and, for the rate and CRC checks, the mirrored camera picture alone
# (avatar.scene = camera): Mesa's software rasteriser under TCG draws the lit avatar at
# about 1 fps, far below what the flip checks need. test_kms_avatar draws the avatar.
kms_config=$'[camera]\nwidth = 320\nheight = 180\nfps = 60\ntimeout_ms = 3000\n[display]\nsamples = 0\n[avatar]\nscene = "camera"\n[log]\nstats_every_s = 1'
avatar_config=$'[camera]\nwidth = 320\nheight = 180\ntimeout_ms = 3000\n[display]\nsamples = 0\n[log]\nstats_every_s = 1'

# The avatar itself through GBM + EGL + GLES on vkms: it renders and page-flips.
test_kms_avatar() {
  local minor cfg mode
  minor=$(drm_minor vkms) || { fail kms.vkms.avatar "no vkms DRM device"; return; }
  cfg=$(config kms-avatar "$avatar_config")
  mirror_bg "$work/kms-avatar.log" --config "$cfg" --camera v4l2:/dev/video0 --display "kms:?card=/dev/dri/card$minor&mode=640x480"
  wait_for 120 '[ $(rendering "$work/kms-avatar.log") -ge 3 ]'
  mirror_stop "$work/kms-avatar.log"
  mode=$(grep -o 'display kms.* page flips.*' "$work/kms-avatar.log" | head -n 1)
  check kms.vkms.avatar '[ $rc -eq 0 ] && [ $rendered -ge 2 ]' \
    "exit $rc ${stop_ms} ms after SIGTERM, avatar rendered and flipped $rendered times; $mode"
}
kms_prepare() {
  [ -c /dev/video0 ] || vivid_setup || return
  [ -n "$(drm_minor vkms 2>/dev/null)" ] || kms_setup
}

# The KMS runs again and again (AM_HW_ONLY=kmsloop, AM_HW_KMS_LOOPS times; not under
# CI): each of vkms, bochs and virtio-gpu, atomic and legacy, started, until its first
# flipped frames, with a CRC capture and a camera control change on vkms as in
# kms.vkms.run, then SIGTERM. One line per run in loop.txt; a run that makes no progress
# gets its state captured (stuck_state) and its own unit time limit.
loop_once() {  # ITERATION DRIVER ATOMIC
  local i=$1 drv=$2 atomic=$3 minor log cfg first=-1 t0 crcs=0
  log=$work/loop-$drv-$atomic.log
  minor=$(drm_minor "$drv") || { echo "loop $i $drv atomic=$atomic FAIL no $drv device" >>"$results/loop.txt"; return; }
  # The camera at 15 fps: the tracker then leaves more of the guest's CPUs to start-up.
  cfg=$(config kms-loop "${kms_config/fps = 60/fps = 15}")
  mirror_bg "$log" --config "$cfg" --camera v4l2:/dev/video0 --display "kms:?card=/dev/dri/card$minor&mode=640x480&atomic=$atomic"
  t0=$(now_ms)
  if wait_for 60 'grep -q "[1-9][0-9.]* fps rendered" "$log"'; then
    first=$(($(now_ms) - t0))
  else
    note "loop $i $drv atomic=$atomic: no frame flipped within 60 s"
    stuck_state "$work/stuck-loop-$i-$drv-$atomic.txt" "$mpid"
  fi
  if [ "$drv" = vkms ]; then
    crc_capture "$minor" 1 "$work/crc-loop.txt"
    crcs=$(crc_count "$work/crc-loop.txt")
    v4l2-ctl -d /dev/video0 --set-ctrl=horizontal_movement=$((i % 3 + 3))
  fi
  mirror_stop "$log"
  local verdict=PASS
  # SIGTERM to exit: the render thread finishes the frame it draws (llvmpipe rasterises
  # in eglSwapBuffers: 0.3-1.5 s a frame under TCG), then the display is given back.
  [ "$rc" -eq 0 ] && [ "$first" -ge 0 ] && [ "$rendered" -ge 1 ] && [ "$stop_ms" -lt 4000 ] || verdict=FAIL
  echo "loop $i $drv atomic=$atomic $verdict: exit $rc, first flipped frames after $first ms, rendered $rendered, SIGTERM to exit $stop_ms ms, CRCs $crcs; $(grep -o '[^ ]* [0-9]*x[0-9]*@[0-9]* on /dev/dri/card[0-9]*, [a-z]* page flips' "$log" | head -n 1); $(grep -c 'display kms: ' "$log") display lines" |
    tee -a "$results/loop.txt"
}

# vkms's vblank switched on and off again and again (AM_HW_ONLY=vblankstress, not under
# CI): each open of the CRC file turns the vblank, and vkms's vblank timer, on; each close
# lets it go off 1 ms later (drm's vblankoffdelay, 5000 ms by default). This is the path
# on which Linux 6.1's vkms can deadlock both CPUs (tests/hw/modules/vkms-vblank-deadlock.patch).
test_vblankstress() {
  kms_prepare || return
  local minor n=${AM_HW_STRESS_CYCLES:-3000} i t0=$SECONDS crc
  minor=$(drm_minor vkms) || return
  crc=/sys/kernel/debug/dri/$minor/crtc-0/crc/data
  echo 1 >/sys/module/drm/parameters/vblankoffdelay
  for i in $(seq 1 "$n"); do
    exec 7<"$crc"
    sleep 0.02
    exec 7<&-
    sleep 0.02
    [ $((i % 250)) -eq 0 ] && note "vblank stress: $i cycles"
  done
  echo 5000 >/sys/module/drm/parameters/vblankoffdelay
  echo "vblank stress: $n on/off cycles of vkms's vblank in $((SECONDS - t0)) s, the guest still running" | tee -a "$results/loop.txt"
}

test_kmsloop() {
  kms_prepare || return
  local i drv atomic
  for i in $(seq 1 "$kms_loops"); do
    for drv in vkms bochs-drm virtio_gpu; do
      for atomic in 1 0; do
        run_unit "loop.$i.$drv.$atomic" 120 loop_once "$i" "$drv" "$atomic"
      done
    done
  done
  note "loops: $(grep -c ' PASS:' "$results/loop.txt") passed, $(grep -c ' FAIL:' "$results/loop.txt") failed of $(grep -c '^loop ' "$results/loop.txt")"
}


# --- GPIO on gpio-sim ------------------------------------------------------------------

gpio_setup() {
  local c=/sys/kernel/config/gpio-sim/am
  if [ "$(cat "$c/live" 2>/dev/null)" = 1 ]; then  # set up by an earlier unit
    gpio_chip=$(cat "$c/bank0/chip_name")
    gpio_pull=/sys/devices/platform/$(cat "$c/dev_name")/$gpio_chip/sim_gpio5/pull
    return 0
  fi
  load gpio-sim || { fail gpio.sim "loading gpio-sim failed"; return 1; }
  mkdir -p "$c/bank0/line5" &&
    echo 8 >"$c/bank0/num_lines" &&
    echo button >"$c/bank0/line5/name" &&
    echo 1 >"$c/live" || { fail gpio.sim "cannot configure a gpio-sim chip in configfs"; return 1; }
  gpio_chip=$(cat "$c/bank0/chip_name")
  gpio_pull=/sys/devices/platform/$(cat "$c/dev_name")/$gpio_chip/sim_gpio5/pull
  echo pull-up >"$gpio_pull"  # idle: the button is active-low
  gpioinfo "$gpio_chip" >"$work/gpioinfo.txt" 2>&1
  pass gpio.sim "$gpio_chip, line 5 'button', pull at $gpio_pull"
}
press() { echo pull-down >"$gpio_pull"; }
release() { echo pull-up >"$gpio_pull"; }
# A press with contact bounce: 4 extra edge pairs within a few ms, then held.
bouncy_press() {  # HOLD_SECONDS
  local i
  for i in 1 2 3 4; do press; release; done
  press
  sleep "$1"
  for i in 1 2 3; do release; press; done
  release
}

button_config=$'[camera]\ntimeout_ms = 3000\nrestart_delay_ms = 300\n[button]\ndebounce_ms = 80\nlong_press_ms = 1500\n[log]\nstats_every_s = 1'

test_gpio() {
  [ -c /dev/video0 ] || vivid_setup || return
  gpio_setup || return
  local cfg log=$work/gpio.log before after
  cfg=$(config gpio "$button_config")
  before=$(streamons)
  mirror_bg "$log" --config "$cfg" --camera v4l2:/dev/video0 --display none --button "gpiod:$gpio_chip:button"
  wait_for 40 'grep -q "fps processed" "$log"'
  local n
  for n in 1 2 3; do bouncy_press 0.3; sleep 0.7; done
  sleep 0.5
  local shorts
  shorts=$(grep -c 'button: re-initialising' "$log")
  press; sleep 2.5; release
  sleep 3
  mirror_stop "$log"
  after=$(streamons)
  local longs frames_after
  longs=$(grep -c 'button: long press' "$log")
  frames_after=$(sed -n '/button: long press/,$p' "$log" | grep -o '[0-9.]* fps processed' | awk '$1 > 0' | wc -l)
  check gpio.debounce '[ $shorts -eq 3 ]' \
    "3 presses of 9 edge pairs each (bounces within 1 ms, debounce 80 ms): $shorts template re-initialisations"
  check gpio.long-press '[ $longs -eq 1 ] && [ $((after - before)) -ge 2 ] && [ $frames_after -ge 1 ] && [ $rc -eq 0 ]' \
    "held 2.5 s (long_press_ms 1500): $longs long press(es), STREAMON calls $before -> $after, stats lines with frames after it $frames_after, exit $rc"
}

# --- libcamera on vimc -----------------------------------------------------------------

test_libcamera() {
  gpio_setup || return
  load vimc || { fail libcamera.vimc "loading vimc failed"; return; }
  # libcamera enumerates cameras through udev.
  /lib/systemd/systemd-udevd --daemon >"$work/udevd.txt" 2>&1
  udevadm trigger && udevadm settle -t 30
  cam -l >"$work/cam-l.txt" 2>&1
  local camname
  camname=$(grep -m1 -E '^[0-9]+: ' "$work/cam-l.txt" | sed 's/^[0-9]*: //')
  check libcamera.vimc '[ -n "$camname" ]' "cam -l: ${camname:-no camera}"
  [ -n "$camname" ] || return
  # The driver and libcamera's vimc pipeline and IPA work: libcamera's own tool captures.
  local caps
  timeout 120 cam -c 1 -C10 >"$work/cam-capture.txt" 2>&1
  caps=$(grep -c 'seq:' "$work/cam-capture.txt")
  check libcamera.cam-capture '[ $caps -ge 10 ]' \
    "cam -c 1 -C 10: $caps frames, stream $(grep -m1 -oE '[0-9]+x[0-9]+-[A-Z0-9]+' "$work/cam-capture.txt")"
  # vimc has no ISP and produces only RGB (BGR888, R G B in memory): the backend takes it
  # when no YUV stream is offered, handing out the mapped dma-bufs as RGB24 frames.
  local log=$work/libcamera.log csv=$work/libcamera.csv
  mirror "$log" 180 --camera libcamera --display none --frames 30 --track-csv "$csv"
  local rows
  rows=$(($(wc -l <"$csv" 2>/dev/null || echo 1) - 1))
  check libcamera.capture '[ $rc -eq 0 ] && [ $processed -ge 30 ] && [ $rows -ge 30 ] && grep -q "camera libcamera: [0-9]*x[0-9]* RGB24" "$log"' \
    "exit $rc, processed $processed, tracker rows $rows, $(grep -m1 -o 'camera libcamera: .*' "$log")"
  check libcamera.no-errors '[ -s "$log" ] && grep -q "done: captured" "$log" && ! grep -qE "FATAL|Aborted|error:" "$log"' \
    "$(grep -cE 'FATAL|Aborted|error:' "$log" 2>&1) fatal lines from libcamera or error lines from the app in $(wc -l <"$log" 2>&1) log lines"
  # A long press restarts the camera through the same CameraManager (a second one would
  # abort the process), then SIGTERM stops it cleanly.
  local cfg
  log=$work/libcamera-restart.log
  cfg=$(config libcamera-restart "$button_config")
  mirror_bg "$log" --config "$cfg" --camera libcamera --display none --button "gpiod:$gpio_chip:button"
  wait_for 90 'grep -q "[1-9][0-9.]* fps processed" "$log"'
  press; sleep 2.5; release
  wait_for 60 'sed -n "/button: long press/,\$p" "$log" | grep -q "[1-9][0-9.]* fps processed"'
  mirror_stop "$log"
  local starts after
  starts=$(grep -c 'camera libcamera: [0-9]*x[0-9]*' "$log")
  after=$(sed -n '/button: long press/,$p' "$log" | grep -o '[0-9.]* fps processed' | awk '$1 > 0' | wc -l)
  check libcamera.restart '[ $rc -eq 0 ] && grep -q "button: long press" "$log" && [ $after -ge 1 ] && ! grep -qE "FATAL|Aborted" "$log"' \
    "long press: $(grep -c 'button: long press' "$log"), stats lines with frames after it $after, exit $rc after SIGTERM, captured $captured"
}

# --- everything together ---------------------------------------------------------------

test_combined() {
  [ -c /dev/video0 ] || vivid_setup || return
  [ -n "$(drm_minor vkms 2>/dev/null)" ] || kms_setup || return
  gpio_setup || return
  local card=/dev/dri/card$(drm_minor vkms) cfg log=$work/combined.log
  cfg=$(config combined $'[camera]\ntimeout_ms = 3000\n[display]\nsamples = 0\n[avatar]\nscene = "camera"\n[button]\ndebounce_ms = 80\n[log]\nstats_every_s = 2')
  v4l2-ctl -d /dev/video0 --set-ctrl=osd_text_mode=0,horizontal_movement=4
  note "avatar-mirror combined"
  "${mirror_cmd[@]}" --config "$cfg" --camera v4l2:/dev/video0 --display "kms:?card=$card&mode=640x480" \
    --button "gpiod:$gpio_chip:5" --frames 300 >"$log" 2>&1 &
  mpid=$!
  wait_for 40 'grep -q "fps processed" "$log"'
  bouncy_press 0.3
  local t0=$SECONDS
  wait "$mpid"
  rc=$?
  done_numbers "$log"
  sed 's/^/    | /' "$log" | tail -n 20
  local stats
  stats=$(grep -c 'stats: .* track .* draw .* present .* capture-to-present' "$log")
  check combined '[ $rc -eq 0 ] && [ $processed -eq 300 ] && [ $rendered -ge 20 ] && [ $stats -ge 2 ] && grep -q "button: re-initialising" "$log"' \
    "exit $rc, captured $captured, processed $processed, rendered $rendered, dropped $dropped, $stats stats lines, last: $(grep 'stats:' "$log" | tail -n 1 | sed 's/.*stats: //')"
}

# --- the unit's sandbox ----------------------------------------------------------------

# After the other units: no run of the mirror was killed by the unit's system-call filter
# (the kernel logs each kill: audit type 1326), every run was under it, and every device
# the mirror had open is one the unit's DeviceAllow= (or systemd's always-allowed
# /dev/null, /dev/zero, /dev/full, /dev/random, /dev/urandom, /dev/tty, /dev/ptmx, ptys)
# lets through.
test_sandbox() {
  local unit=$AM_REPO/systemd/avatar-mirror.service logs runs kills classes bad
  logs=$(ls "$work"/*.log 2>/dev/null | wc -l)
  runs=$(grep -l '^am-sandbox: ' "$work"/*.log 2>/dev/null | wc -l)
  kills=$(dmesg | grep -c 'audit: type=1326' || true)
  dmesg | grep 'audit: type=1326' | tail -n 5 | sed 's/^/    | /'
  classes=$(sed -n 's/^DeviceAllow=char-\([^ ]*\).*/\1/p' "$unit" | tr '\n' ' ')
  bad=$(awk -v c=" $classes pts " '!(index(c, " " $4 " ") || $2 ~ /^\/dev\/(null|zero|full|random|urandom|tty|ptmx)$/)' \
    "$work/open-devices.txt" 2>/dev/null | tr '\n' ';')
  if [ -z "${AM_SANDBOX:-}" ]; then
    pass sandbox.filter "not applied (AM_HW_SANDBOX=0): $logs mirror logs, $kills seccomp kills in the kernel log"
  else
    check sandbox.filter '[ $kills -eq 0 ] && [ $runs -ge 10 ]' \
      "$runs of $logs mirror logs under am-sandbox ($(grep -h -m1 '^am-sandbox: ' "$work"/*.log | head -n 1 | cut -d: -f2 | cut -d, -f1-3)), $kills seccomp kills in the kernel log"
  fi
  check sandbox.devices '[ -s "$work/open-devices.txt" ] && [ -z "$bad" ]' \
    "devices open in $(cut -d' ' -f1 "$work/open-devices.txt" | sort -u | wc -l) background runs: $(awk '{ print $4 }' "$work/open-devices.txt" | sort | uniq -c | awk '{ printf "%s %s, ", $2, $1 }')not allowed by the unit's DeviceAllow=char-{${classes% }}: ${bad:-none}"
}

# --- units ---------------------------------------------------------------------------

unit_checks() { awk -v u="$1" '!/^#/ && NF == 2 && $2 == u { print $1 }' "$list"; }

# Runs a unit as a job of its own with a time limit. One that does not end in time has
# its processes' state captured (work/stuck-UNIT.txt) and is killed; each of its checks
# not reported by then is a failure that names the unit and its last step, and the next
# unit runs.
run_unit() {  # UNIT LIMIT_S FUNCTION [ARGS...]
  local unit=$1 limit=$2 t0=$SECONDS pid hung="" c i
  shift 2
  [[ " $skip_units " == *" $unit "* ]] && return 0
  note "unit $unit: start (limit $limit s)"
  "$@" &
  pid=$!
  while kill -0 "$pid" 2>/dev/null && [ $((SECONDS - t0)) -lt "$limit" ]; do sleep 0.2; done
  if kill -0 "$pid" 2>/dev/null; then
    hung=$(cat "$work/last-step" 2>/dev/null)
    note "unit $unit: no end after $limit s (last step: $hung); capturing its state, killing it"
    local pids
    pids=$(tree_pids "$pid")
    # shellcheck disable=SC2086
    stuck_state "$work/stuck-$unit.txt" $pids
    # shellcheck disable=SC2086
    kill -KILL -- "-$pid" $pids 2>/dev/null
    for i in $(seq 1 20); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  fi
  kill -0 "$pid" 2>/dev/null || wait "$pid" 2>/dev/null
  for c in $(unit_checks "$unit"); do
    reported "$c" && continue
    if [ -n "$hung" ]; then
      fail "$c" "unit $unit did not end within $limit s; last step $hung; state in work/stuck-$unit.txt"
    else
      fail "$c" "unit $unit ended without reporting it"
    fi
  done
  note "unit $unit: $((SECONDS - t0)) s"
}

wanted() { [ -z "$only" ] || [[ " $only " == *" ${1%%.*} "* ]]; }

# The kernel's text symbols, for run.sh to read the stacks of a frozen guest's CPUs.
save_kallsyms() { awk '$2 ~ /^[tT]$/' /proc/kallsyms >"$results/kallsyms.txt"; }

main() {
  note "kernel $(uname -r), binary $bin${AM_SANDBOX:+ under $AM_SANDBOX $AM_SANDBOX_LIST}${skip_units:+; a new guest after a frozen one, skipping units $skip_units}"
  # A heartbeat for run.sh: when it stops, the guest's kernel has stopped.
  (while :; do date +%s >"$results/heartbeat"; sleep 5; done) &
  save_kallsyms
  [ "${AM_CI:-}" = true ] && note "CI=true: the full suite; AM_HW_ONLY, AM_HW_MIN_FPS and AM_HW_KMS_LOOPS are ignored"
  # unit, time limit (about three times the longest measured: docs/hw-tests.md), what runs it
  local units=(
    "v4l2 240 test_v4l2"
    "kms.vkms 240 kms_prepare_and test_kms_vkms"
    "kms.avatar 240 kms_prepare_and test_kms_avatar"
    "kms.bochs 100 kms_prepare_and test_kms_card bochs-drm"
    "kms.virtio 100 kms_prepare_and test_kms_card virtio_gpu"
    "gpio 120 test_gpio"
    "libcamera 240 test_libcamera"
    "combined 150 test_combined"
    "sandbox 30 test_sandbox"
  )
  local u
  for u in "${units[@]}"; do
    # shellcheck disable=SC2086
    set -- $u
    wanted "$1" && run_unit "$@"
  done
  if [ "${AM_CI:-}" != true ]; then
    [ -n "$skip_units" ] || : >"$results/loop.txt"
    [[ " $only " == *" vblankstress "* ]] && run_unit vblankstress 1800 test_vblankstress
    [[ " $only " == *" kmsloop "* ]] && test_kmsloop
  fi
  dmesg >"$results/dmesg.txt"
  touch "$results/finished"
}
kms_prepare_and() { kms_prepare || return; "$@"; }

main
