#!/usr/bin/env bash
# A SLURM job array of drlzoo runs, one seed per array task, that survives its time limit:
#
#   sbatch --array=0-4 scripts/slurm_array.sbatch algo=sac env=Hopper total_steps=1000000
#
# Every task trains into runs/slurm/<array job id>/seed<task id>. Five minutes before the
# time limit SLURM signals this batch script (--signal=B:USR1@300). The trap below passes
# the signal on to the trainer, which writes a checkpoint and carries on (README, "Long
# runs"), then requeues the task; the requeue's SIGTERM makes the trainer checkpoint again
# and exit 143. The requeued task runs the same command into the same run dir, and that
# continues the run from its checkpoint: the run dir depends only on the array job id
# (unchanged by a requeue) and the task id. Edit the #SBATCH lines for your cluster.
#
#SBATCH --job-name=drlzoo
#SBATCH --time=04:00:00
#SBATCH --cpus-per-task=2
#SBATCH --mem=16G
#SBATCH --signal=B:USR1@300
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=runs/slurm/%A/seed%a.out
set -euo pipefail

job="${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-local}}"
task="${SLURM_ARRAY_TASK_ID:-0}"
run_dir="${DRLZOO_RUNS:-runs/slurm}/${job}/seed${task}"
mkdir -p "$(dirname "$run_dir")"

python -m drlzoo.train "$@" "seed=${task}" "hydra.run.dir=${run_dir}" log.progress=false &
trainer=$!

requeue() {
    kill -USR1 "$trainer"  # checkpoint now, keep training until the requeue stops it
    scontrol requeue "${SLURM_JOB_ID:-$job}"
}
trap requeue USR1
trap 'kill -TERM "$trainer"' TERM

# `wait` returns early (128 + the signal) when a trapped signal arrives, without reaping the
# trainer: wait again until it is gone, then once more for its own exit status.
status=0
while kill -0 "$trainer" 2>/dev/null; do
    wait "$trainer" && status=0 || status=$?
done
wait "$trainer" 2>/dev/null && status=0 || { s=$?; [ "$s" -ne 127 ] && status=$s; }
exit "$status"
