#!/usr/bin/env bash
# Counts the aarch64 instructions of one frame's CPU deformation of an avatar, for judging
# it on a Pi on paper (docs/avatars.md, "Drawing on the board"). Runs the cross-built
# avatar-deform-loop (preset "aarch64") under qemu-aarch64 with qemu's per-block execution
# log (-d in_asm,exec,nochain), as scripts/count-instructions.sh does, once for A and once for
# B calls, and counts the guest instructions executed: per call = (count(B) - count(A)) /
# (B - A), so start-up and loading drop out. Both per-frame steps: "weights" (D = W * dv,
# RbfDeformer::deform) and "vertices" (Avatar::deformVertices: that plus the normals), on
# the generated 10,000-vertex head and on the built-in head.
# Usage: scripts/count-deform-instructions.sh [A [B]] (default 2 and 6).
set -euo pipefail
cd "$(dirname "$0")/.."
a="${1:-2}"
b="${2:-6}"
exe=build/aarch64/tools/avatar-deform-loop
if [ ! -x "$exe" ]; then
  echo "count-deform-instructions: $exe is missing; run" \
       "cmake --preset aarch64 && cmake --build --preset aarch64 --target avatar-deform-loop" >&2
  exit 1
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
qemu-aarch64 "$exe" --write-head "$work/head10k.bin" >/dev/null

# Prints the number of guest instructions of one run: avatar-deform-loop AVATAR N MODE.
count() {
  mkfifo "$work/log"
  qemu-aarch64 -d in_asm,exec,nochain -D "$work/log" "$exe" "$@" >/dev/null 2>&1 &
  # in_asm: "IN: symbol" then one "0x<pc>:  <insn>" line per instruction of a new block;
  # exec: "Trace N: 0x<host> [<flags>/<guest pc>/<...>/<...>] symbol" per block executed.
  awk '
    /^IN:/ { start = ""; next }
    /^0x[0-9a-f]+:/ { pc = substr($1, 3, length($1) - 3); sub(/^0+/, "", pc)
                      if (start == "") { start = pc; n[pc] = 0 }
                      n[start]++; next }
    /^Trace/ { split($4, f, "/"); pc = f[2]; sub(/^0+/, "", pc); all += n[pc] }
    END { printf "%d\n", all }' "$work/log"
  wait $! || { echo "count-deform-instructions: avatar-deform-loop failed under qemu" >&2; exit 1; }
  rm -f "$work/log"
}

start=$SECONDS
for avatar in "$work/head10k.bin" assets/avatars/builtin.bin; do
  vertices=$(qemu-aarch64 "$exe" "$avatar" 0 weights | cut -d' ' -f1)
  for mode in weights vertices; do
    ca=$(count "$avatar" "$a" "$mode")
    cb=$(count "$avatar" "$b" "$mode")
    per=$(((cb - ca) / (b - a)))
    echo "count-deform-instructions: $(basename "$avatar") ($vertices vertices), $mode:" \
         "$per instructions per call ($((per / vertices)) per vertex; $a calls: $ca, $b: $cb)"
  done
done
echo "count-deform-instructions: took $((SECONDS - start)) s"
