#!/bin/bash
# Keys for every clip below $CLIPS, as a Slurm array of $SHARDS tasks: task I
# extracts shard I/$SHARDS into $PARTS.partI.jsonl (see docs/batch.md).
#SBATCH --job-name=gwo-keys
#SBATCH --array=1-16
#SBATCH --cpus-per-task=4
#SBATCH --output=gwo-keys-%A_%a.log
set -euo pipefail
CLIPS=${CLIPS:-/data/cmu}
PARTS=${PARTS:-keys}
# Not $SLURM_ARRAY_TASK_COUNT: a task resubmitted alone must keep its shard.
SHARDS=${SHARDS:-16}
gwo-keys extract "$CLIPS" -r --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" \
    --jobs "$SLURM_CPUS_PER_TASK" --resume -o "$PARTS.part$SLURM_ARRAY_TASK_ID.jsonl"
