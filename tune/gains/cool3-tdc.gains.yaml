schema: smc-gains/1
controller: tdc
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  accel_filter_hz: 65.811855501416844
  kd: 166.27129315165303
  kp: 1997.6586808810082
  m_bar: [0.0041116353118731365, 0.0063484820141403702, 0.0019211328393803574]
  tde_delay_s: 0.0030000000000000001
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: 569557f512
  date: 2026-12-17T07:31:57Z
  default_cost: 0.0108643
  evaluations: 101
  holdout_cost: 0.00778856
  job: cool3-tdc
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.00729474
checksum: fnv1a64:1a7bc861f81b50fa
