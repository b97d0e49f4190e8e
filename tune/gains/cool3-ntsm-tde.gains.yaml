schema: smc-gains/1
controller: ntsm-tde
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  accel_filter_hz: 44.21283718766098
  beta: 0.035829333282307176
  gamma: 1.3126265121713563
  k: 21.098470201311667
  m_bar: [0.0069226781784200763, 0.010688812253964293, 0.0032345729560742113]
  phi: 0.01096315325140132
  tde_delay_s: 0.0030000000000000001
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: eb57a24731
  date: 2026-12-17T07:44:06Z
  default_cost: 0.00765951
  evaluations: 182
  holdout_cost: 0.00875936
  job: cool3-ntsm-tde
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.0072861
checksum: fnv1a64:06162e9c5c4d8079
