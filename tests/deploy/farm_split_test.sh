#!/usr/bin/env bash
# The Slurm array job's frame split (deploy/farm/slurm/stsculpt-render.sbatch): a small project made
# from the bundled demo (a feature copied from splash-flip-32, pasted on a generated plane) is
# rendered once whole, then chunk by chunk by the job definition itself, run as Slurm runs it
# (bash, SLURM_ARRAY_TASK_ID and SLURM_SUBMIT_DIR in the environment), once per array task. The
# chunks together must be the whole render, file for file and byte for byte; a task past the end
# renders nothing; bad settings are refused before anything is written.
# Needs: STSCULPT_BIN_DIR (build/bin).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${STSCULPT_BIN_DIR:?STSCULPT_BIN_DIR is required}"
stsculpt="$bin/stsculpt"
work="$(mktemp -d "${TMPDIR:-/tmp}/stsculpt_farm_XXXXXX")"
trap 'rm -rf "$work"' EXIT
export MESA_SHADER_CACHE_DISABLE=true
fail() { echo "FAIL: $*" >&2; exit 1; }

# The project: the demo's wave (the feature demo.sh copies) on a 24-frame plane, from frame 2.
"$stsculpt" copy "$root/deploy/demo/splash-flip-32" --frame 17 --vertex 10973 --out "$work/wave.stsclip" > /dev/null 2>&1
"$stsculpt" generate plane --size 1.2 --resolution 65 --frames 24 --format ply --out "$work/plane" > /dev/null 2>&1
"$stsculpt" paste --project "$work/p.json" --target "$work/plane" --clip "$work/wave.stsclip" \
  --start-frame 2 --position 0.1,0,0 > /dev/null 2>&1
"$stsculpt" render --project "$work/p.json" --format ply --out "$work/whole" > /dev/null 2>&1
[ "$(ls "$work/whole" | wc -l)" -eq 24 ] || fail "the whole render has $(ls "$work/whole" | wc -l) files, expected 24"

# Frames 0-23 in chunks of 10: tasks 0, 1 and 2 (frames 20-23, a short last chunk); task 3 is past the end.
export STSCULPT_PROJECT="$work/p.json" STSCULPT_OUT="$work/split" STSCULPT_FIRST=0 STSCULPT_LAST=23 \
  STSCULPT_CHUNK=10 STSCULPT_FORMAT=ply STSCULPT_BIN="$stsculpt" SLURM_SUBMIT_DIR="$root"
sbatch_file="$root/deploy/farm/slurm/stsculpt-render.sbatch"
for task in 0 1 2 3; do
  log="$(SLURM_ARRAY_TASK_ID=$task bash "$sbatch_file" 2>&1)" || fail "task $task failed: $log"
  case $task in
    0) expect="frames 0-9" ;;
    1) expect="frames 10-19" ;;
    2) expect="frames 20-23" ;;
    3) expect="nothing to render" ;;
  esac
  grep -q "$expect" <<< "$log" || fail "task $task: expected '$expect' in: $log"
  if [ "$task" -eq 0 ]; then
    [ "$(ls "$work/split" | wc -l)" -eq 10 ] || fail "task 0 wrote $(ls "$work/split" | wc -l) files, expected 10"
  fi
done
diff <(ls "$work/whole") <(ls "$work/split") || fail "the chunks wrote other files than the whole render"
for f in "$work/whole"/*; do
  cmp "$f" "$work/split/$(basename "$f")" || fail "$(basename "$f") differs between the chunks and the whole render"
done

# The same chunks from the task number given as argument (other schedulers), starting at frame 5.
STSCULPT_FIRST=5 STSCULPT_OUT="$work/late" bash "$root/deploy/farm/render-frame-range.sh" 1 > /dev/null 2>&1
[ "$(cd "$work/late" && echo *)" = "frame_0015.ply frame_0016.ply frame_0017.ply frame_0018.ply frame_0019.ply frame_0020.ply frame_0021.ply frame_0022.ply frame_0023.ply" ] \
  || fail "task 1 from frame 5 in chunks of 10 wrote $(cd "$work/late" && echo *), expected frames 15-23"

# Bad settings: refused with exit 2 and a message naming the setting; nothing written.
expect_refused() {
  local name="$1"; shift
  set +e
  msg="$(env "$@" bash "$root/deploy/farm/render-frame-range.sh" 0 2>&1)"; code=$?
  set -e
  [ "$code" -eq 2 ] || fail "$name: exit $code, expected 2 ($msg)"
  grep -q "$name" <<< "$msg" || fail "$name: the message does not name it: $msg"
}
expect_refused STSCULPT_CHUNK STSCULPT_CHUNK=0 STSCULPT_OUT="$work/bad"
expect_refused STSCULPT_CHUNK STSCULPT_CHUNK=ten STSCULPT_OUT="$work/bad"
expect_refused STSCULPT_LAST STSCULPT_LAST=-1 STSCULPT_OUT="$work/bad"
expect_refused STSCULPT_FIRST STSCULPT_FIRST=30 STSCULPT_OUT="$work/bad"
[ ! -e "$work/bad" ] || fail "a refused task wrote $work/bad"
echo "farm split: 3 chunks equal the whole render (24 frames, byte for byte)"
