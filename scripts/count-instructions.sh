#!/usr/bin/env bash
# Counts the aarch64 instructions of one frame of the vision step, for estimating the
# frame time on a Pi on paper (docs/cross-build.md). Runs the cross-built avatar-mirror
# (preset "aarch64") under qemu-aarch64 on the bundled face clip, once for A frames and
# once for B frames (no display, the detector on every frame), with qemu's per-block
# execution log (-d in_asm,exec,nochain), and counts the guest instructions executed in
# every block: all of them, and those in am::vision code (plus Eigen code it did not
# inline). Per frame = (count(B) - count(A)) / (B - A), so start-up and asset loading
# drop out. Usage: scripts/count-instructions.sh [A [B]] (default 3 and 8).
set -euo pipefail
cd "$(dirname "$0")/.."
a="${1:-3}"
b="${2:-8}"
exe=build/aarch64/app/avatar-mirror
if [ ! -x "$exe" ]; then
  echo "count-instructions: $exe is missing; run scripts/cross-test.sh first" >&2
  exit 1
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '[tracker]\ndetect_every = 1\n' >"$work/config.toml"

# Prints "<all instructions> <vision instructions>" for a run of N frames.
count() {
  mkfifo "$work/log"
  qemu-aarch64 -d in_asm,exec,nochain -D "$work/log" "$exe" --config "$work/config.toml" \
    --camera "file:tests/data/bu_ssm9/ssm9.mpg?pace=consumer" --display none \
    --button none --frames "$1" >/dev/null 2>&1 &
  # in_asm: "IN: symbol" then one "0x<pc>:  <insn>" line per instruction of a new block;
  # exec: "Trace N: 0x<host> [<flags>/<guest pc>/<...>/<...>] symbol" per block executed.
  awk '
    /^IN:/ { sym = $2; start = ""; next }
    /^0x[0-9a-f]+:/ { pc = substr($1, 3, length($1) - 3); sub(/^0+/, "", pc)
                      if (start == "") { start = pc; n[pc] = 0; vis[pc] = (sym ~ /2am6vision|5Eigen/) }
                      n[start]++; next }
    /^Trace/ { split($4, f, "/"); pc = f[2]; sub(/^0+/, "", pc)
               all += n[pc]; if (vis[pc]) v += n[pc] }
    END { printf "%d %d\n", all, v }' "$work/log"
  wait $! || { echo "count-instructions: avatar-mirror failed under qemu" >&2; exit 1; }
  rm -f "$work/log"
}

start=$SECONDS
read -r all_a vis_a < <(count "$a")
read -r all_b vis_b < <(count "$b")
frames=$((b - a))
echo "count-instructions: $a frames: $all_a instructions ($vis_a in vision)"
echo "count-instructions: $b frames: $all_b instructions ($vis_b in vision)"
echo "count-instructions: per frame: $(((all_b - all_a) / frames)) instructions in the" \
     "process, $(((vis_b - vis_a) / frames)) in the vision step; took $((SECONDS - start)) s"
