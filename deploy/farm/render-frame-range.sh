#!/usr/bin/env bash
# One farm task of a full-resolution export: renders the frame chunk of task number TASK of a
# stsculpt project with the batch CLI (`stsculpt render --project P --frames A-B`). Scheduler
# neutral: Slurm's array job (slurm/stsculpt-render.sbatch) calls it with SLURM_ARRAY_TASK_ID set;
# any other scheduler (OpenCue, Deadline, a shell loop) calls it with the task number as argument.
#
# Task k renders frames FIRST + k*CHUNK .. min(FIRST + (k+1)*CHUNK - 1, LAST): the tasks 0..N with
# N = (LAST - FIRST) / CHUNK cover FIRST..LAST exactly once, and every task writes its own files
# (OUT/frame_%04d.EXT), so tasks need no coordination and a failed task can simply be rerun.
# A task number past the end renders nothing and succeeds (an array sized generously is harmless).
#
# Usage: render-frame-range.sh [TASK]
# Environment (the job definition exports these):
#   STSCULPT_PROJECT  project file (stsculpt paste writes it)               required
#   STSCULPT_OUT      output folder, on storage every node sees             required
#   STSCULPT_FIRST    first frame of the whole export                       default 0
#   STSCULPT_LAST     last frame of the whole export                        required
#   STSCULPT_CHUNK    frames per task                                       default 8
#   STSCULPT_FORMAT   obj | ply | bobj                                      default bobj
#   STSCULPT_BIN      the stsculpt executable                               default: stsculpt on PATH
#   SLURM_ARRAY_TASK_ID  the task number when TASK is not given
set -euo pipefail

die() { echo "render-frame-range: $*" >&2; exit 2; }
integer() { [[ "$2" =~ ^[0-9]+$ ]] || die "$1 must be a non-negative integer, got '$2'"; }

task="${1:-${SLURM_ARRAY_TASK_ID:-}}"
[ -n "$task" ] || die "give the task number as argument or in SLURM_ARRAY_TASK_ID"
project="${STSCULPT_PROJECT:?STSCULPT_PROJECT (the project file) is required}"
out="${STSCULPT_OUT:?STSCULPT_OUT (the output folder) is required}"
first="${STSCULPT_FIRST:-0}"
last="${STSCULPT_LAST:?STSCULPT_LAST (the last frame of the export) is required}"
chunk="${STSCULPT_CHUNK:-8}"
format="${STSCULPT_FORMAT:-bobj}"
stsculpt="${STSCULPT_BIN:-stsculpt}"
integer task "$task"
integer STSCULPT_FIRST "$first"
integer STSCULPT_LAST "$last"
integer STSCULPT_CHUNK "$chunk"
[ "$chunk" -ge 1 ] || die "STSCULPT_CHUNK must be at least 1"
[ "$first" -le "$last" ] || die "STSCULPT_FIRST $first is after STSCULPT_LAST $last"

a=$((first + task * chunk))
b=$((a + chunk - 1))
[ "$b" -le "$last" ] || b="$last"
if [ "$a" -gt "$last" ]; then
  echo "render-frame-range: task $task is past frame $last, nothing to render"
  exit 0
fi
echo "render-frame-range: task $task renders frames $a-$b of $project"
exec "$stsculpt" render --project "$project" --frames "$a-$b" --format "$format" --out "$out"
