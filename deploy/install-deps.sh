#!/usr/bin/env bash
# Installs every Debian package the project needs, idempotently and without prompts.
# Runs `apt-get update` only when something is missing. Safe to run again and again.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git ca-certificates
  # compiler cache (deploy/compiler-cache.sh): rebuilds of unchanged sources, across clones
  ccache
  zlib1g-dev
  libopenmesh-dev
  nlohmann-json3-dev
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  libegl-dev libgl-dev libgles-dev libegl1-mesa-dev libgl1-mesa-dri
  libopenimageio-dev openimageio-tools
  libeigen3-dev libnanoflann-dev libfftw3-dev
  # level-of-detail proxies (core/include/stsculpt/geometry/level_of_detail.h)
  libmeshoptimizer-dev
  libcpp-httplib-dev libssl-dev libbrotli-dev libdraco-dev draco
  libsqlite3-dev libpq-dev postgresql
  # deploy/ checks (tests/deploy): systemd-analyze for the units, nginx and openssl for the
  # reverse proxy in front of two replicas, python3 for its SSE client
  systemd nginx openssl python3
  # the browser editor's end-to-end tests (tests/e2e)
  chromium
  # Fuzzing (tests/fuzz/run.sh): clang with libFuzzer and its sanitizer runtimes; llvm-symbolizer
  # (package llvm) turns sanitizer reports into file:line stacks. gcc's ASan, UBSan and TSan
  # runtimes (tests/run.sh) come with build-essential.
  clang libclang-rt-dev llvm
)

# Node.js and npm (the web client's packages, browser and contract tests): the machine image ships
# them; Debian's own packages otherwise.
if ! command -v npm > /dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} Debian packages present"
  exit 0
fi

# DEBIAN_FRONTEND goes through env: sudo's env_reset would drop an exported one, and a debconf
# question would then wait for an answer. sudo -n: never wait for a password either.
as_root=(env DEBIAN_FRONTEND=noninteractive)
if [ "$(id -u)" -ne 0 ]; then
  if ! command -v sudo > /dev/null 2>&1; then
    echo "install-deps: not root and no sudo; as root run: apt-get install ${missing[*]}" >&2
    exit 1
  fi
  if ! sudo -n true 2> /dev/null; then
    echo "install-deps: sudo needs a password to install ${missing[*]};" \
         "run 'sudo -v' first (or this script as root)" >&2
    exit 1
  fi
  as_root=(sudo -n "${as_root[@]}")
fi

echo "install-deps: installing ${missing[*]}"
"${as_root[@]}" apt-get -o DPkg::Lock::Timeout=300 update -qq
"${as_root[@]}" apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends "${missing[@]}"
