# Test batch for the MPI tests: the batch-evaluating search (a Latin-hypercube design, then
# three local searches in lock-step rounds), small enough for a test, long enough to be killed
# mid-run.
schema: smc-batch/1
jobs:
  - name: mpi
    robot: cool3
    controller: tdc
    scenarios: {train: 4, holdout: 1, seed: 5, duration_s: 2}
    ood: {count: 2}
    optimizer: {global: latin-hypercube, global_evaluations: 24, local: LN_BOBYQA,
                local_evaluations: 15, local_starts: 3, seed: 4}
