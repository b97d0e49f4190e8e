schema: smc-gains/1
controller: smc
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  k: 25.067204963889544
  lambda: 27.898177772518832
  phi: 0.37086145341107213
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: f463eabd78
  date: 2026-12-17T07:45:14Z
  default_cost: 0.0157395
  evaluations: 99
  holdout_cost: 0.0107202
  job: cool3-smc
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.0110378
checksum: fnv1a64:4f39c9219f14421e
