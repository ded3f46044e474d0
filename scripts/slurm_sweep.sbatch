#!/bin/bash
# The sharded spm-rc sweep as a Slurm array job (docs/SWEEPS.md; `make test-slurm` runs this file
# on a one-node cluster). Task i of an array 0..n-1 runs shard i/n of the grid with
# $SLURM_CPUS_PER_TASK threads into OUT/shard-i; afterwards `spm-rc merge --out DIR OUT/shard-*`.
#   sbatch --array=0-15 --cpus-per-task=4 scripts/slurm_sweep.sbatch CONFIG OUT [spm-rc options]
# CONFIG: the study config (e.g. studies/afm_rc/rc.toml); OUT: the folder of the shards; further
# arguments (--set overrides) go to spm-rc unchanged and must be the same in every task.
# SPM_BIN (default build/bin, relative to the submit directory) names the folder of spm-rc.
#SBATCH --job-name=spm-rc-sweep
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
if [ $# -lt 2 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "slurm_sweep: error: usage: sbatch --array=0-<n-1> --cpus-per-task=<c> $0 CONFIG OUT [spm-rc options]" >&2
  exit 2
fi
config=$1
out=$2
shift 2
if [ "${SLURM_ARRAY_TASK_MIN:-0}" -ne 0 ] || [ "$SLURM_ARRAY_TASK_MAX" -ne $((SLURM_ARRAY_TASK_COUNT - 1)) ]; then
  echo "slurm_sweep: error: the array must be 0-<n-1> without gaps (got ${SLURM_ARRAY_TASK_MIN}-${SLURM_ARRAY_TASK_MAX}, ${SLURM_ARRAY_TASK_COUNT} tasks)" >&2
  exit 2
fi
mkdir -p "$out"
exec "${SPM_BIN:-build/bin}/spm-rc" --config "$config" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --quiet --out "$out/shard-$SLURM_ARRAY_TASK_ID" "$@"
