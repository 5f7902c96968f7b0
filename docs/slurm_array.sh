#!/bin/sh
# A SLURM array job that reconstructs one large series in blocks, then merges them.
#
#   sbatch --array=0-31 docs/slurm_array.sh SERIES OUTDIR      # 32 tasks (ids from 0) compute the blocks
#   sbatch --dependency=afterok:<that job id> --export=ALL,MERGE=1 docs/slurm_array.sh SERIES OUTDIR
#
# Every task runs the same command with its own share of the blocks (--blocks TASK/TASKS: the
# blocks k with k % TASKS == TASK); OUTDIR must be on a file system
# every node sees. A task that is killed or times out leaves only complete block files
# (each is written beside and renamed), so resubmitting the array redoes only the missing blocks.
# The merge task (MERGE=1, no --blocks) finds every block on disk, checks that neighbouring blocks
# agree, certifies each object and the forest, and writes the meshes, report.json and
# certificate.json: the same files as one process on one machine.
#
# With MPI instead of an array:  srun -n 64 ultramesh-cli reconstruct SERIES -o OUTDIR \
#   --curate --separate --delta 0.01 --block-slabs 16 --mpi
#
#SBATCH --job-name=ultramesh-blocks
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
set -eu
SERIES=$1
OUT=$2
CLI=${ULTRAMESH_CLI:-ultramesh-cli}
OPTS="--curate --separate --delta 0.01 --block-slabs 16 --threads ${SLURM_CPUS_PER_TASK:-1}"

if [ "${MERGE:-0}" = 1 ]; then
  exec "$CLI" -q reconstruct "$SERIES" -o "$OUT" $OPTS
fi

# Task i of n computes the blocks k with k % n == i; the merge job writes the result.
exec "$CLI" -q reconstruct "$SERIES" -o "$OUT" $OPTS \
  --blocks "${SLURM_ARRAY_TASK_ID:?run as an array job}/${SLURM_ARRAY_TASK_COUNT:?run as an array job}"
