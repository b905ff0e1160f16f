#!/usr/bin/env bash
# Fails when a C or C++ file of the folders kept in .clang-format's style differs from what
# clang-format makes of it, and names each such file. The folders are listed here as each is
# formatted once; the others still hold hand-aligned tables (configuration fields, test
# cases) that need a `// clang-format off` fence chosen by hand first.
#   scripts/check-format.sh            check
#   scripts/check-format.sh --fix      format those folders in place
set -euo pipefail
cd "$(dirname "$0")/.."
folders=(core vision render hal app tools bench tests/vision tests/core tests/render tests/hal tests/integration tests/app tests/hw tests/common tests/tools tests/fuzz scripts)
command -v clang-format > /dev/null || { echo "check-format: clang-format is missing: run scripts/setup.sh" >&2; exit 1; }
mapfile -t files < <(git ls-files -- "${folders[@]/%//*.cpp}" "${folders[@]/%//*.h}" "${folders[@]/%//*.c}")
if [ "${1:-}" = --fix ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
bad=0
for f in "${files[@]}"; do
  if ! clang-format --dry-run -Werror "$f" > /dev/null 2>&1; then
    echo "check-format: $f is not formatted (scripts/check-format.sh --fix)" >&2
    bad=1
  fi
done
[ "$bad" = 0 ] && echo "check-format: ${#files[@]} files in ${folders[*]} are formatted"
exit "$bad"
