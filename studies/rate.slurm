#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The rate study as a Slurm job array: one shard per task, each on the cores Slurm gives it.
#   jobid=$(sbatch --parsable studies/rate.slurm)
#   sbatch --dependency=afterok:$jobid --wrap "sslbpinn-sim merge studies/rate.toml --out rate --plots"
# Run from the repository (or set STUDY); DIR must be on a file system every node sees.
#SBATCH --job-name=sslbpinn-rate
#SBATCH --array=1-8
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
set -euo pipefail
STUDY=${STUDY:-studies/rate.toml}
DIR=${DIR:-rate}
exec sslbpinn-sim study "$STUDY" --out "$DIR" --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet
