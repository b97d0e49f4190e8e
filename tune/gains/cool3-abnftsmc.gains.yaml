schema: smc-gains/1
controller: abnftsmc
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  accel_filter_hz: 74.940447507976671
  epsilon: 0.002
  gamma1: 1.2054287865665785
  gamma2: 1.1431204400926103
  k_max: 33.604423924765541
  k_min: 1.1934284293963944
  k_r: 129.58063569910894
  lambda1: 0.23464095039567043
  lambda2: 0.0072848340201742048
  m_bar: [0.0043301553947758739, 0.0066858832452345966, 0.0020232348196110206]
  phi: 0.0029360404172383797
  rho: 5000
  sigma: 1
  tde_delay_s: 0.0030000000000000001
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: e803abdb74
  date: 2026-12-17T07:31:24Z
  default_cost: 0.00997417
  evaluations: 101
  holdout_cost: 0.00852187
  job: cool3-abnftsmc
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.00762245
checksum: fnv1a64:7bf87af55277ee2f
