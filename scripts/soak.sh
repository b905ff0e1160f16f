#!/usr/bin/env bash
# Soak: FRAMES frames (default 1,000,000) through the release build's avatar-mirror in one
# process, the file camera at full speed (pace=consumer, looping) with camera faults
# injected every few thousand frames, and checks that
#   - resident memory is flat after warm-up (growth under 1 MiB),
#   - no file descriptor leaks (the count in /proc/PID/fd never grows after warm-up),
#   - every fault is recovered (each stall restarts the camera, each unplug reconnects,
#     each damaged frame is dropped; the run ends with exit 0 and FRAMES processed),
#   - no heap allocation per frame in steady TRACK and SEARCH: a process-wide counter of
#     every malloc/calloc/realloc/memalign (scripts/soak-alloc-shim.c, LD_PRELOADed, so
#     the firmware binary is the one that ships), read every 20 ms with the frame count
#     and state from the track CSV (written a row at a time, from a stack buffer): between
#     two samples with frames processed, one state (TRACK or SEARCH) and no log line
#     within 0.2 s (no fault, restart or state change), allocations must be zero.
# The status file is written as on the board (once a second).
# Not a ctest: 1,000,000 frames took 47 min on a shared 2-core host (docs/soak.md).
#
#   scripts/soak.sh [FRAMES]     (env: SOAK_DIR, default build/soak; SOAK_FAULTS_EVERY, 4000)
set -euo pipefail
cd "$(dirname "$0")/.."
frames="${1:-1000000}"
every="${SOAK_FAULTS_EVERY:-4000}"
dir="${SOAK_DIR:-build/soak}"
exe="build/release/app/avatar-mirror"
[[ -x "$exe" ]] || { echo "soak: $exe is not built (scripts/build.sh release)" >&2; exit 1; }
[[ "$frames" =~ ^[0-9]+$ && "$frames" -ge 2000 ]] || {
  echo "soak: FRAMES must be a number of at least 2000, not '$frames'" >&2
  exit 2
}
rm -rf "$dir"
mkdir -p "$dir"

# The allocation counter.
cc -O2 -shared -fPIC -o "$dir/alloc_shim.so" scripts/soak-alloc-shim.c

# The clip, looped: the BU visitor standing still (the clip's first frame 2400 times:
# steady TRACK), then moving (the clip's 199 frames), then 300 frames of an empty grey
# room (steady SEARCH). The visitor has a sensor's noise, so that no two frames are the
# same; the room has none (in noise the detector finds a face now and then). A tracked
# frame costs about a seventh of a searched one: the room is short.
src=tests/data/bu_ssm9/ssm9.mpg
ffmpeg -v error -i "$src" -vf "tpad=start_mode=clone:start=2400,noise=alls=6:allf=t" \
  -pix_fmt yuv420p -f yuv4mpegpipe "$dir/face.y4m"
size=$(head -n 1 "$dir/face.y4m" | sed -E 's/.* W([0-9]+) H([0-9]+) .*/\1x\2/')
ffmpeg -v error -f lavfi -i "color=c=0x7f7f7f:s=$size:r=30" \
  -frames:v 300 -pix_fmt yuv420p -f yuv4mpegpipe "$dir/empty.y4m"
{ cat "$dir/face.y4m"; tail -n +2 "$dir/empty.y4m"; } >"$dir/soak.y4m"
trap 'rm -f "$dir/soak.y4m" "$dir/track.csv"' EXIT  # 330 MB; 200 MB per million frames
rm -f "$dir/face.y4m" "$dir/empty.y4m"

# Faults at fixed offsets in every period of $every delivered frames: a 400 ms stall (over
# timeout_ms: the camera is restarted), an unplug for 200 ms, three damaged frames.
faults="faults_every=$every&stall_at=$((every / 4))&stall_ms=400&disconnect_at=$((every / 2))"
faults+="&reconnect_ms=200&corrupt_at=$((every * 3 / 4))&corrupt_count=3"
cat >"$dir/soak.toml" <<EOF
[camera]
timeout_ms = 300
restart_delay_ms = 100
[log]
stats_every_s = 0
status = "$PWD/$dir/status.json"
EOF

start=$SECONDS
AM_ALLOC_COUNTER_FILE="$dir/allocs" LD_PRELOAD="$PWD/$dir/alloc_shim.so" \
  "$exe" --config "$dir/soak.toml" --camera "file:$dir/soak.y4m?pace=consumer&loop=1&$faults" \
  --display none --button none --frames "$frames" --track-csv "$dir/track.csv" \
  2>"$dir/log.txt" &
pid=$!
rc=0
python3 scripts/soak-sample.py "$pid" "$dir" >"$dir/samples.tsv" || rc=$?
status=0
wait "$pid" || status=$?
elapsed=$((SECONDS - start))
echo "soak: $frames frames in $elapsed s, exit $status (log: $dir/log.txt)"
[[ $rc -eq 0 ]] || { echo "soak: the sampler failed" >&2; exit 1; }
python3 scripts/soak-sample.py --check "$dir" "$frames" "$every" "$status"
