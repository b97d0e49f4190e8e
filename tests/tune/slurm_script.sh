#!/usr/bin/env bash
# examples/slurm/tune.sbatch run as Slurm would run it, without Slurm: `srun` is a shim that
# starts SLURM_NTASKS ranks with mpirun (what srun --mpi=pmix does on a cluster), the SLURM_*
# variables are set as sbatch sets them. Checks the script's own part: its arguments, the
# command it builds, the summary it asks for, and that its gain file is the serial run's.
# What it cannot check: Slurm itself (PMIx, the allocation, the #SBATCH lines).
#   slurm_script.sh SMC SOURCE_DIR BATCH WORKDIR
set -euo pipefail
smc="$1"; src="$2"; batch="$3"; work="$4"
source "$src/tests/tune/mpi_common.sh"
rm -rf "$work"; mkdir -p "$work/bin"
cat > "$work/bin/srun" <<SHIM
#!/usr/bin/env bash
# srun [--mpi=...] [--cpu-bind=...] CMD ...: CMD on \$SLURM_NTASKS ranks.
set -euo pipefail
source "$src/tests/tune/mpi_common.sh"
args=()
for a in "\$@"; do case "\$a" in --mpi=*|--cpu-bind=*) ;; *) args+=("\$a") ;; esac; done
mpi "\$SLURM_NTASKS" "\${args[@]}"
SHIM
chmod +x "$work/bin/srun"
"$smc" tune --batch "$batch" --out "$work/straight" --quiet
mkdir -p "$work/slurm"
(cd "$src" && PATH="$work/bin:$PATH" SMC="$smc" SLURM_NTASKS=2 SLURM_CPUS_PER_TASK=1 \
  SLURM_JOB_ID=1 bash examples/slurm/tune.sbatch "$batch" "$work/slurm")
for f in "$work"/straight/*.gains.yaml; do
  cmp "$f" "$work/slurm/$(basename "$f")" || { echo "FAIL: $(basename "$f") differs"; exit 1; }
done
grep -q '"ranks": 2' "$work/slurm/summary.json" || { echo "FAIL: summary.json: not 2 ranks"; exit 1; }
echo "examples/slurm/tune.sbatch on 2 ranks (srun shim): the serial run's gain files"
