#!/usr/bin/env bash
# One command from a fresh machine to a full test run: installs what is missing, builds everything
# (tests and benchmarks) and runs the whole suite with CTest. Real-data tests read ../shared/data
# beside the checkout (override with STSCULPT_SHARED_DATA).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/build.sh" -DSTSCULPT_BUILD_TESTS=ON -DSTSCULPT_BUILD_BENCHMARKS=ON
export MESA_SHADER_CACHE_DISABLE=true
cd "$root/build"
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" --timeout 600 "$@"
