#!/usr/bin/env bash
# Configures and builds a sanitizer build with clang (installed by deploy/install-deps.sh):
#   asan: build-asan/, ASan + UBSan, tests and fuzz targets (libFuzzer)
#   tsan: build-tsan/, TSan, tests
# Usage: tests/sanitizers/build.sh asan|tsan [--target T...]   (default: everything)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
kind="$1"
shift
case "$kind" in
  asan) dir="$root/build-asan"; options=(-DSTSCULPT_SANITIZE=address,undefined -DSTSCULPT_BUILD_FUZZERS=ON) ;;
  tsan) dir="$root/build-tsan"; options=(-DSTSCULPT_SANITIZE=thread) ;;
  *) echo "usage: $0 asan|tsan [--target T...]" >&2; exit 2 ;;
esac
"$root/deploy/install-deps.sh"
launcher=()
command -v ccache > /dev/null 2>&1 && launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
mkdir -p "$dir"
cmake -S "$root" -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DSTSCULPT_BUILD_TESTS=ON -DSTSCULPT_BUILD_BENCHMARKS=OFF "${options[@]}" "${launcher[@]}" > "$dir/configure.log" 2>&1 \
  || { cat "$dir/configure.log"; exit 1; }
cmake --build "$dir" -j "$(nproc 2>/dev/null || echo 2)" "$@"
