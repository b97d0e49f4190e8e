schema: smc-gains/1
controller: smc
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  k: 31.742089105738845
  lambda: 29.499806505498679
  phi: 0.53899373936260719
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: f37996f269
  date: 2026-12-17T07:32:34Z
  default_cost: 0.0157395
  evaluations: 101
  holdout_cost: 0.0107466
  job: cool3-smc
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.011158
checksum: fnv1a64:9049610f85564370
