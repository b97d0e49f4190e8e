# The cool3 tuning batch.
# Every controller that has gains, tuned the same way on 16 perturbed scenarios and scored on 16
# others from the same distribution, and on 8 out-of-distribution ones (docs/tune.md): the same
# budget per tuned gain for each (global 20 and local 10 evaluations per dimension), the
# global population set explicitly.
schema: smc-batch/1
jobs:
  - name: cool3-abnftsmc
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
      global: GN_CRS2_LM
      global_evaluations_per_dimension: 20
      local: LN_BOBYQA
      local_evaluations_per_dimension: 10
      seed: 1
  - name: cool3-ntsm-tde
    robot: cool3
    controller: ntsm-tde
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
  - name: cool3-tdc
    robot: cool3
    controller: tdc
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
  - name: cool3-smc
    robot: cool3
    controller: smc
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
  - name: cool3-computed-torque
    robot: cool3
    controller: computed-torque
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
  - name: cool3-pd-gravity
    robot: cool3
    controller: pd-gravity
    assumed_latency_s: 0.002
    scenarios: *scenarios
    ood: *ood
    weights: *weights
    optimizer: *optimizer
