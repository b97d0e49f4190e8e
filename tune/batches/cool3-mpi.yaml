# The cool3 tuning batch for many MPI ranks (docs/tune.md, "On MPI"): the jobs, scenarios and
# budgets of cool3.yaml, searched by the batch-evaluating method: a Latin-hypercube design of
# the global budget (20 points per tuned gain, evaluated 32 candidates per round), then four
# BOBYQA searches from the design's four best points in lock-step rounds (10 evaluations per
# tuned gain in all). Its gain files are not the shipped ones (tune/gains/ is cool3.yaml's).
schema: smc-batch/1
jobs:
  - name: cool3-mpi-abnftsmc
    robot: cool3
    controller: abnftsmc
    control_period_s: 0.002
    assumed_latency_s: 0.002          # what the controller is told; the scenarios' latency is hidden
    scenarios: &scenarios
      train: 16
      holdout: 16
      seed: 1
      duration_s: 6
      amplitude_rad: 0.4
      frequencies_hz: [0.25, 0.6, 1.3]
      frequency_jitter: 0.15
      payload_scale: [1.0, 1.6]       # the controller knows 1.0
      friction_scale: [0.7, 1.3]
      latency_s: [0.002, 0.004]
      position_noise_rad: 0.0005
      torque_constant_rel_std: 0.03   # independent; an identified joint draws k_t/R, k_t²/R jointly
      resistance_rel_std: 0.03
    ood: &ood                         # outside every training range, another trajectory class
      count: 8
      payload_scale: 2.0
      latency_s: 0.005
      friction_scale: 1.6
      noise_scale: 3.0
      trajectory: quintic
      segment_s: 1.0
    weights: &weights {rms: 1.0, max: 0.2, tv: 0.002, torque: 0.0, saturation: 0.05, divergence: 10}
    optimizer: &optimizer
      global: latin-hypercube
      global_evaluations_per_dimension: 20
      local: LN_BOBYQA
      local_evaluations_per_dimension: 10
      local_starts: 4
      seed: 1
  - name: cool3-mpi-ntsm-tde
    robot: cool3
    controller: ntsm-tde
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
  - name: cool3-mpi-tdc
    robot: cool3
    controller: tdc
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
  - name: cool3-mpi-smc
    robot: cool3
    controller: smc
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
  - name: cool3-mpi-computed-torque
    robot: cool3
    controller: computed-torque
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
  - name: cool3-mpi-pd-gravity
    robot: cool3
    controller: pd-gravity
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
