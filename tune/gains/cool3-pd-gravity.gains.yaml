schema: smc-gains/1
controller: pd-gravity
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  kd: 2.1807600170018104
  kp: 161.89820026635036
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: 4fc594c9aa
  date: 2026-12-17T07:46:03Z
  default_cost: 0.101349
  evaluations: 66
  holdout_cost: 0.0144074
  job: cool3-pd-gravity
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.014266
checksum: fnv1a64:6fb6370ec611881a
