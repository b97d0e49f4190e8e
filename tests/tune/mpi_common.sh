# Sourced by the MPI tests: mpi N ARGS... runs ARGS on N ranks with Open MPI's mpirun,
# oversubscribed (more ranks than cores), unbound (ranks share the cores instead of pinning
# to one), and allowed to run as root where the tests run as root (containers, CI).
MPIRUN="${MPIRUN:-mpirun}"
mpi_flags=(--oversubscribe --bind-to none)
if [ "$(id -u)" -eq 0 ]; then mpi_flags+=(--allow-run-as-root); fi
# Shared memory between ranks without ptrace's cross-memory attach (refused in containers).
export OMPI_MCA_btl_vader_single_copy_mechanism=none
# Reproducible gain files: the provenance's date is this, not now (job.cpp, utc_date).
export SOURCE_DATE_EPOCH=1700000000
mpi() {
  local n="$1"; shift
  "$MPIRUN" "${mpi_flags[@]}" -np "$n" "$@"
}
