schema: smc-gains/1
controller: computed-torque
control_period_s: 0.002
joints: [base_yaw, shoulder, elbow]
gains:
  kd: 78.096088018037719
  kp: 1822.6671103942831
converter: {kind: dynamic, lookahead_s: 0.0030000000000000001}
provenance:
  batch_fingerprint: 10be9692fb
  date: 2026-12-17T07:45:37Z
  default_cost: 0.0254349
  evaluations: 62
  holdout_cost: 0.0121417
  job: cool3-computed-torque
  robot: cool3
  tool: smc 0.1.0
  tuning_cost: 0.0124377
checksum: fnv1a64:8bbc95e01585ad55
