schema: smc-gains/1
controller: tdc
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  accel_filter_hz: 55.342257045496453
  kd: 83.302697308597402
  kp: 1865.163416874628
  m_bar: [0.0069793729538148051, 0.01077635060174767, 0.003261063193308429]
  tde_delay_s: 0.0030000000000000001
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: 7763c6b199
  date: 2026-12-17T07:44:45Z
  default_cost: 0.0108643
  evaluations: 121
  holdout_cost: 0.00815537
  job: cool3-tdc
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.00705618
checksum: fnv1a64:6803c325e3cce370
