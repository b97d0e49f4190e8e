schema: smc-gains/1
controller: abnftsmc
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  accel_filter_hz: 50.012725630663802
  epsilon: 0.00065678605197328616
  gamma1: 1.888100291786508
  gamma2: 1.3568231587739912
  k_max: 18.168311969155706
  k_min: 4.3813555644451636
  k_r: 208.83854536840104
  lambda1: 0.75930601866844782
  lambda2: 0.083340320959170461
  m_bar: [0.006868678207918053, 0.010605434761678863, 0.0032093418475764722]
  phi: 0.0047091404129623749
  rho: 947.20228507443699
  sigma: 0.22742715422888374
  tde_delay_s: 0.0030000000000000001
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: 3d4dfc58d5
  date: 2026-12-17T07:43:04Z
  default_cost: 0.00997417
  evaluations: 393
  holdout_cost: 0.00805506
  job: cool3-abnftsmc
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.00728808
checksum: fnv1a64:ca5824c9d9b4788a
