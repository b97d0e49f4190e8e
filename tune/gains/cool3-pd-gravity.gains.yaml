schema: smc-gains/1
controller: pd-gravity
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  kd: 1.4650581237888911
  kp: 153.14824596936012
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: 35efb5ec1b
  date: 2026-12-17T07:33:13Z
  default_cost: 0.101349
  evaluations: 110
  holdout_cost: 0.0145276
  job: cool3-pd-gravity
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.0143357
checksum: fnv1a64:c5dd38089450455c
