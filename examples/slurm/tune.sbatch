#!/usr/bin/env bash
# `smc tune` on a Slurm cluster (docs/tune.md, "On MPI"). Submit from the smc-toolkit tree:
#   sbatch examples/slurm/tune.sbatch tune/batches/cool3-mpi.yaml out/tune
# One MPI job: rank 0 runs the optimisers and writes the checkpoints and the gain files in
# OUT (a shared file system: every rank reads the batch and the robot files, only rank 0
# writes); every rank evaluates its share of each round's scenarios on --threads threads.
# The gain files are the same for any number of ranks and threads, so the job can be
# resubmitted with another size: it resumes from its checkpoints (after a time limit, a node
# failure or `scancel`) and ends with the same files.
#
# Size it to the work per round: a sequential search (GN_CRS2_LM + LN_BOBYQA, the shipped
# cool3 batch) evaluates one candidate per round, at most `train` scenarios (16) at once;
# the batch-evaluating search (optimizer.global: latin-hypercube, local_starts: K) evaluates
# up to 32 candidates of the design, then K, per round: 32 x 16 = 512 tasks, K x 16 after.
#SBATCH --job-name=smc-tune
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=8          # ranks per node
#SBATCH --cpus-per-task=4            # threads per rank: --threads below
#SBATCH --time=02:00:00
#SBATCH --output=smc-tune-%j.log
# The jobs of a batch can also run side by side as an array, one MPI run per job: add
# `#SBATCH --array=0-5` and pass `--job NAME` below, NAME the job of $SLURM_ARRAY_TASK_ID
# (e.g. jobs=(cool3-abnftsmc cool3-ntsm-tde cool3-tdc cool3-smc cool3-computed-torque
# cool3-pd-gravity); --job "${jobs[$SLURM_ARRAY_TASK_ID]}"), each into its own OUT.
set -euo pipefail
batch="${1:?usage: sbatch tune.sbatch BATCH OUT}"
out="${2:?usage: sbatch tune.sbatch BATCH OUT}"
# The module names of your site (Debian nodes: libopenmpi-dev / openmpi-bin, no modules).
# module load openmpi
smc="${SMC:-build/release/apps/smc}"   # an MPI build: cmake -DSMC_WITH_MPI=ON
# srun starts one rank per task through PMIx (Open MPI built with Slurm support); outside
# Slurm the same command is `mpirun -np N smc tune ...`.
srun --mpi=pmix --cpu-bind=cores "$smc" tune --batch "$batch" --out "$out" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --json "$out/summary.json"
