#!/usr/bin/env bash
# The systemd units in deploy/systemd: `systemd-analyze verify` accepts them (no unknown keys, no
# bad values, the ExecStart executable exists), for the single unit and for an instance of the
# replica template, and `systemd-analyze security --offline` rates their sandbox below exposure 2.5
# of 10 (ProtectSystem=strict, NoNewPrivileges, PrivateTmp, no capabilities, ... all count). The
# units name /usr/local/bin; the copies checked here name the built executables instead.
# Needs: STSCULPT_BIN_DIR (build/bin).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${STSCULPT_BIN_DIR:?STSCULPT_BIN_DIR is required}"
command -v systemd-analyze > /dev/null || { echo "FAIL: systemd-analyze missing (package systemd, deploy/install-deps.sh)" >&2; exit 1; }
work="$(mktemp -d "${TMPDIR:-/tmp}/stsculpt_systemd_XXXXXX")"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

sed "s#/usr/local/bin/#$bin/#g" "$root/deploy/systemd/stsculpt-server.service" > "$work/stsculpt-server.service"
sed "s#/usr/local/bin/#$bin/#g" "$root/deploy/systemd/stsculpt-server@.service" > "$work/stsculpt-server@8081.service"
for unit in stsculpt-server.service stsculpt-server@8081.service; do
  out="$(systemd-analyze verify --man=no "$work/$unit" 2>&1)" || fail "systemd-analyze verify $unit: $out"
  [ -z "$out" ] || fail "systemd-analyze verify $unit complains: $out"
  # --threshold: the exit code is non-zero when the exposure (0-100 here) is above it.
  out="$(systemd-analyze security --offline=yes --threshold=25 "$work/$unit" 2>&1)" \
    || fail "$unit is too exposed: $(grep 'Overall exposure' <<< "$out")"
  echo "$(grep -o 'Overall exposure.*' <<< "$out")"
  grep -q "ProtectSystem=strict" "$work/$unit" || fail "$unit lacks ProtectSystem=strict"
done

# The instance name is the port: the template's instance must listen on it.
grep -q -- "--port %i" "$root/deploy/systemd/stsculpt-server@.service" || fail "the template does not take its port from %i"
echo "systemd units: verified"
