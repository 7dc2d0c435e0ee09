#!/usr/bin/env bash
# Fuzzing: builds every fuzz target (tests/fuzz/*_fuzz.cpp) with clang, libFuzzer, ASan and UBSan
# into build-fuzz/ (tests/sanitizers/build.sh fuzz) and fuzzes each for SECONDS seconds, from its
# committed seeds (tests/fuzz/corpus/<target>, plus the clip test vector for fuzz_clip_file) into a
# working corpus build-fuzz/fuzz-corpus/<target>. Crash inputs land in
# build-fuzz/fuzz-artifacts/<target>/; the run fails when any target found one. Prints the
# executions per target at the end.
# Usage: tests/fuzz/run.sh [SECONDS (default 60)] [TARGET...]   (default: every target)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
seconds="${1:-60}"
[ "$#" -gt 0 ] && shift
build="$root/build-fuzz"

if [ "$#" -gt 0 ]; then
  targets=("$@")
else
  targets=(fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_off fuzz_mesh_stl fuzz_mesh_bobj fuzz_clip_file fuzz_project_file
           fuzz_detection_body fuzz_users_body fuzz_animations_body fuzz_paint_body fuzz_pick_body fuzz_clips_body
           fuzz_pastes_body fuzz_export_body fuzz_library_body)
fi
source "$root/tests/sanitizers/env.sh"
"$root/tests/sanitizers/build.sh" fuzz --target "${targets[@]}"

failed=()
summary=()
for t in "${targets[@]}"; do
  work="$build/fuzz-corpus/$t"
  artifacts="$build/fuzz-artifacts/$t"
  mkdir -p "$work" "$artifacts"
  seeds=()
  [ -d "$root/tests/fuzz/corpus/$t" ] && seeds+=("$root/tests/fuzz/corpus/$t")
  [ "$t" = fuzz_clip_file ] && seeds+=("$root/tests/data/clips")
  flags=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1
         -artifact_prefix="$artifacts/")
  case "$t" in
    *_body | fuzz_project_file) flags+=(-dict="$root/tests/fuzz/json.dict") ;;
  esac
  log="$build/fuzz-$t.log"
  echo "== $t: $seconds s"
  if "$build/fuzz/$t" "${flags[@]}" "$work" "${seeds[@]}" > "$log" 2>&1; then
    status=ok
  else
    status="FOUND (see $log, inputs in $artifacts)"
    failed+=("$t")
  fi
  runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  summary+=("$(printf '%-22s %12s executions  %s' "$t" "${runs:-?}" "$status")")
  echo "${summary[-1]}"
done

echo "== fuzzing summary ($seconds s per target)"
printf '%s\n' "${summary[@]}"
if [ "${#failed[@]}" -gt 0 ]; then
  echo "fuzzing found problems in: ${failed[*]}"
  exit 1
fi
