#!/usr/bin/env bash
# Installs what is missing and builds everything into build/ (executables in build/bin/).
# Usage: deploy/build.sh [extra cmake -D options]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/install-deps.sh"
# The browser editor's three.js, pinned by web_client/package-lock.json and served by the server.
[ -d "$root/web_client/node_modules/three" ] || (cd "$root/web_client" && npm ci --no-audit --no-fund)
jobs="$(nproc 2>/dev/null || echo 2)"
source "$root/deploy/compiler-cache.sh"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release "${compiler_cache[@]}" "$@" > "$root/build-configure.log" 2>&1 \
  || { cat "$root/build-configure.log"; exit 1; }
cmake --build "$root/build" -j "$jobs"
