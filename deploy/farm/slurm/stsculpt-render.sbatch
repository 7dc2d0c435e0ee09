#!/usr/bin/env bash
# Full-resolution export of a stsculpt project as a Slurm array job: one array task per chunk of
# frames, each one `stsculpt render --frames A-B` (see ../render-frame-range.sh for the split).
#
# Submit from the folder that holds deploy/ (or export STSCULPT_TASK_SCRIPT), with the array sized
# to the frame range: tasks 0..(LAST-FIRST)/CHUNK.
#
#   export STSCULPT_PROJECT=/shared/shots/sh010/edit.json STSCULPT_OUT=/shared/shots/sh010/export
#   export STSCULPT_FIRST=0 STSCULPT_LAST=239 STSCULPT_CHUNK=8 STSCULPT_FORMAT=bobj
#   sbatch --array=0-$(( (STSCULPT_LAST - STSCULPT_FIRST) / STSCULPT_CHUNK )) deploy/farm/slurm/stsculpt-render.sbatch
#
# The --array on the command line overrides the default below; `%16` caps the tasks running at
# once (the project's clip and target frames are read by every task, so shared storage sets the
# useful width). Rerun one failed chunk with `sbatch --array=K ...`.
#
#SBATCH --job-name=stsculpt-render
#SBATCH --array=0-29%16
#SBATCH --cpus-per-task=2
#SBATCH --mem=8G
#SBATCH --time=01:00:00
#SBATCH --output=stsculpt-render-%A_%a.log
#SBATCH --requeue
set -euo pipefail

# Slurm runs a copy of this file from its spool folder, so the task script is found from the
# submit folder, not from this file's own location.
task_script="${STSCULPT_TASK_SCRIPT:-${SLURM_SUBMIT_DIR:-.}/deploy/farm/render-frame-range.sh}"
exec bash "$task_script"
