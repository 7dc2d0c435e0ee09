#!/usr/bin/env bash
# One command from a fresh machine to a full test run: installs what is missing, builds everything
# (tests and benchmarks) and runs the whole suite with CTest. Tests that need the full real data
# read ../shared/data beside the checkout (override with STSCULPT_SHARED_DATA); without it they are
# reported as skipped, by name, and everything else runs from the repository alone (tests/README.md).
#
# Stages, in order, each failing the run when it fails. STSCULPT_TEST_STAGES picks them (default
# "main asan tsan"; "main" for a quick run; add "fuzz" for all four):
#   main  build/       Release: every test (extra arguments go to this stage's ctest)
#   asan  build-asan/  ASan + UBSan (gcc, halt on error): every unit and integration test, and
#                      every fuzz target (tests/fuzz) replaying its seed corpus
#   tsan  build-tsan/  TSan (gcc): the server's concurrent suites (flow, concurrency, jobs, SSE,
#                      routes, 64-client load), the frame store's concurrent readers and the
#                      parallel detection (filters over server_tests and core_tests)
#   fuzz  build-fuzz/  libFuzzer + ASan + UBSan (clang): every fuzz target for STSCULPT_FUZZ_SECONDS
#                      (default 10) from its seeds (tests/fuzz/run.sh)
# (tests/sanitizers/build.sh configures each of the three builds.)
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

supp="$root/tests/sanitizers"
if [[ " $stages " == *" asan "* ]]; then
  stage asan
  # The sanitizer options (tests/sanitizers/env.sh, shared with tests/fuzz/run.sh) are set before
  # building too, since gtest_discover_tests runs each test program at build time.
  source "$supp/env.sh"
  "$supp/build.sh" asan
  (cd "$root/build-asan" && ctest --output-on-failure -j "$jobs" --timeout 1200)
fi

if [[ " $stages " == *" tsan "* ]]; then
  stage tsan
  source "$supp/env.sh"
  "$supp/build.sh" tsan --target server_tests core_tests
  # The concurrent suites: the server's flow, concurrency, routes and 64-client load, and frames
  # read while a detection runs; the frame store's concurrent readers; the parallel detection and
  # its cache's concurrent readers.
  "$root/build-tsan/tests/server_tests" --gtest_filter="$(printf '%s.*:' ServerConcurrency ServerFlow ServerPastes \
    ServerProject ServerAnimations ServerAuth ServerFlags ServerProblems ServerRoutes ServerStatic ServerLoad \
    ServerDetectionPreview)"
  "$root/build-tsan/tests/core_tests" --gtest_filter='FrameStoreDisk.*:FrameStoreMemory.*:FrameStoreRealData.*:Detection.*:DetectionBudget.*'

fi

if [[ " $stages " == *" fuzz "* ]]; then
  stage fuzz
  "$root/tests/fuzz/run.sh" "${STSCULPT_FUZZ_SECONDS:-10}"
fi
