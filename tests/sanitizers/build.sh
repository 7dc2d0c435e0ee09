#!/usr/bin/env bash
# Configures and builds one of the sanitizer builds (RelWithDebInfo at -O1 -g1: half the compile
# time of -O2 -g, with line tables enough for symbolized reports):
#   asan: build-asan/, gcc, ASan + UBSan: tests, and the fuzz targets over the replay driver
#   tsan: build-tsan/, gcc, TSan: tests
#   fuzz: build-fuzz/, clang, libFuzzer + ASan + UBSan: the fuzz targets only (tests/fuzz/run.sh)
# The tests build with gcc as the main build does; clang serves libFuzzer only.
# Usage: tests/sanitizers/build.sh asan|tsan|fuzz [--target T...]   (default: everything)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
kind="${1:-}"
[ "$#" -gt 0 ] && shift
case "$kind" in
  asan) dir="$root/build-asan"
        options=(-DSTSCULPT_SANITIZE=address,undefined -DSTSCULPT_BUILD_TESTS=ON -DSTSCULPT_BUILD_FUZZERS=ON) ;;
  tsan) dir="$root/build-tsan"; options=(-DSTSCULPT_SANITIZE=thread -DSTSCULPT_BUILD_TESTS=ON) ;;
  fuzz) dir="$root/build-fuzz"
        options=(-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DSTSCULPT_SANITIZE=address,undefined
                 -DSTSCULPT_BUILD_FUZZERS=ON -DSTSCULPT_BUILD_TESTS=OFF) ;;
  *) echo "usage: $0 asan|tsan|fuzz [--target T...]" >&2; exit 2 ;;
esac
"$root/deploy/install-deps.sh"
source "$root/deploy/compiler-cache.sh"
mkdir -p "$dir"
cmake -S "$root" -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DSTSCULPT_BUILD_BENCHMARKS=OFF "${options[@]}" \
  "${compiler_cache[@]}" > "$dir/configure.log" 2>&1 || { cat "$dir/configure.log"; exit 1; }
cmake --build "$dir" -j "$(nproc 2>/dev/null || echo 2)" "$@"
