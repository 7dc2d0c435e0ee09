#!/usr/bin/env bash
# deploy/install-deps.sh as a non-root user, with id, dpkg-query, sudo and apt-get replaced by
# fakes that log their calls: it must never prompt (sudo -n), must pass DEBIAN_FRONTEND through
# sudo's env_reset (env ...), must stop with a clear message when sudo wants a password, and must
# touch nothing when every package is present.
set -euo pipefail

script="$(cd "$(dirname "$0")/../.." && pwd)/deploy/install-deps.sh"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fake="$work/bin"
mkdir -p "$fake"
log="$work/calls.log"

cat > "$fake/id" <<'FAKE'
#!/usr/bin/env bash
echo 1000
FAKE
cat > "$fake/dpkg-query" <<'FAKE'
#!/usr/bin/env bash
# FAKE_INSTALLED=all: every package present; otherwise none is.
[ "${FAKE_INSTALLED:-}" = all ] && printf 'install ok installed'
exit 0
FAKE
cat > "$fake/sudo" <<'FAKE'
#!/usr/bin/env bash
echo "sudo $*" >> "$FAKE_LOG"
[ "${1:-}" = -n ] || { echo "sudo without -n could prompt" >> "$FAKE_LOG"; exit 99; }
shift
if [ "${1:-}" = true ]; then
  [ "${FAKE_SUDO_PASSWORDLESS:-}" = yes ] && exit 0
  echo "sudo: a password is required" >&2
  exit 1
fi
# sudo's env_reset: the caller's environment does not reach the command.
exec env -i PATH="$PATH" FAKE_LOG="$FAKE_LOG" "$@"
FAKE
cat > "$fake/apt-get" <<'FAKE'
#!/usr/bin/env bash
echo "apt-get DEBIAN_FRONTEND=${DEBIAN_FRONTEND:-unset} $*" >> "$FAKE_LOG"
FAKE
chmod +x "$fake"/*

fail() { echo "FAIL: $*" >&2; echo "--- calls:" >&2; cat "$log" >&2 || true; exit 1; }
run() { env PATH="$fake:$PATH" FAKE_LOG="$log" "$@" bash "$script"; }

# 1. Passwordless sudo: apt-get runs through sudo -n with DEBIAN_FRONTEND intact.
: > "$log"
run FAKE_SUDO_PASSWORDLESS=yes > "$work/out" 2>&1 || fail "install with passwordless sudo failed: $(cat "$work/out")"
grep -q "could prompt" "$log" && fail "sudo was called without -n"
grep -q "^sudo -n env DEBIAN_FRONTEND=noninteractive apt-get" "$log" || fail "apt-get not run as sudo -n env DEBIAN_FRONTEND=..."
grep -q "^apt-get DEBIAN_FRONTEND=noninteractive -o DPkg::Lock::Timeout=300 update" "$log" || fail "update not run non-interactively"
grep -q "^apt-get DEBIAN_FRONTEND=noninteractive -o DPkg::Lock::Timeout=300 install -y" "$log" || fail "install not run non-interactively"

# 2. sudo wants a password: a clear error, and apt-get never runs.
: > "$log"
if run FAKE_SUDO_PASSWORDLESS=no > "$work/out" 2>&1; then fail "succeeded although sudo needs a password"; fi
grep -q "sudo needs a password" "$work/out" || fail "no clear message: $(cat "$work/out")"
grep -q "^apt-get" "$log" && fail "apt-get ran although sudo needs a password"

# 3. Everything present: nothing runs, exit 0 (idempotent).
: > "$log"
run FAKE_INSTALLED=all > "$work/out" 2>&1 || fail "failed with every package present: $(cat "$work/out")"
[ -s "$log" ] && fail "sudo or apt-get ran with every package present"
grep -q "all .* Debian packages present" "$work/out" || fail "unexpected output: $(cat "$work/out")"

echo "PASS: install-deps.sh never prompts and keeps DEBIAN_FRONTEND through sudo"
