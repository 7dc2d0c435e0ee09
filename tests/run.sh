#!/usr/bin/env bash
# One command from a fresh machine to a full test run: installs what is missing, builds everything
# (tests and benchmarks) and runs the whole suite with CTest. Real-data tests read ../shared/data
# beside the checkout (override with STSCULPT_SHARED_DATA).
#
# Stages, in order, each failing the run when it fails (STSCULPT_TEST_STAGES picks some, e.g. "main"):
#   main  build/       Release: every test (extra arguments go to this stage's ctest)
#   asan  build-asan/  ASan + UBSan (gcc, halt on error): every unit and integration test, and every
#                      fuzz target (tests/fuzz) replaying its seed corpus
#   tsan  build-tsan/  TSan: the server tests (concurrency, jobs, SSE)
# Suppressions for uninstrumented libraries: tests/sanitizers/*.supp (each entry says why).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
stages="${STSCULPT_TEST_STAGES:-main asan tsan}"
jobs="$(nproc 2>/dev/null || echo 2)"
export MESA_SHADER_CACHE_DISABLE=true

stage() { echo "== tests/run.sh: stage $1 ($(date -u +%H:%M:%S))"; }

if [[ " $stages " == *" main "* ]]; then
  stage main
  "$root/deploy/build.sh" -DSTSCULPT_BUILD_TESTS=ON -DSTSCULPT_BUILD_BENCHMARKS=ON
  (cd "$root/build" && ctest --output-on-failure -j "$jobs" --timeout 600 "$@")
fi

# A sanitizer build: configure and build into $1 with -DSTSCULPT_SANITIZE=$2 and the remaining
# arguments (cmake options, then `--target ...` if only some targets are needed).
sanitizer_build() {
  local dir="$1" sanitize="$2"
  shift 2
  local options=() targets=()
  while [ "$#" -gt 0 ] && [ "$1" != --target ]; do options+=("$1"); shift; done
  [ "$#" -gt 0 ] && targets=("$@")
  "$root/deploy/install-deps.sh"
  local launcher=()
  command -v ccache > /dev/null 2>&1 && launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  cmake -S "$root" -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTSCULPT_SANITIZE="$sanitize" \
    -DSTSCULPT_BUILD_BENCHMARKS=OFF "${launcher[@]}" "${options[@]}" > "$dir-configure.log" 2>&1 \
    || { cat "$dir-configure.log"; exit 1; }
  cmake --build "$dir" -j "$jobs" "${targets[@]}"
}

supp="$root/tests/sanitizers"
if [[ " $stages " == *" asan "* ]]; then
  stage asan
  # Set before building too: gtest_discover_tests runs each test program at build time.
  export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
  export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
  sanitizer_build "$root/build-asan" address,undefined -DSTSCULPT_BUILD_TESTS=ON -DSTSCULPT_BUILD_FUZZERS=ON
  (cd "$root/build-asan" && ctest --output-on-failure -j "$jobs" --timeout 1200)
  unset ASAN_OPTIONS LSAN_OPTIONS UBSAN_OPTIONS
fi

if [[ " $stages " == *" tsan "* ]]; then
  stage tsan
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp"
  sanitizer_build "$root/build-tsan" thread -DSTSCULPT_BUILD_TESTS=ON --target server_test server_routes_test
  "$root/build-tsan/tests/server_test"
  "$root/build-tsan/tests/server_routes_test"
  unset TSAN_OPTIONS
fi
