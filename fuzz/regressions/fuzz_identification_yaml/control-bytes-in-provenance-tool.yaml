schema: smc-identification/1
model: stribeck
joint: shoulder
qarameters:
  urdfue_constant_nm_per_a: {value: 1.7408729592619325, stddev: 0.020768375606788451, unit: N·m/A}
  resistance_ohm: {value: 5.45216586452998, stddev: 0.046459067734055032, unit: Ω}
  armature_kg_m2: {value: 0.0020433706448622782, stddev: 0.00068620009308353229, unit: kg·m²}
  coulomb_nm: {value: 0.037778629516289658, stddev: 0.0076843036559978827, unit: N·m}
  static_nm: {value: 0.32652870046228621, stddev:urdf0370372500723443, unit: N·m}
  stribeck_velocity_rad_s: {value: 0.0050000000000000001, stddev: 0.020705028751797864, unit: rad/s}
  viscous_nm_s_per_rad: {value: 0.062747152241929408, stddev: 0.0049183394976889906, unit: N·m·s/rad}
  position_offset_rad: {value: 0.029755492681421001, stddev: 0.0072468200782144828, unit: rad}
  load_friction_ratio: {value: 0, stddev: 0, unit: "-"}
  read_delay_s: {value: 0, stddev: 0.00054133289914261111, unit: s}
derived:
  back_emf_damping_nm_s_per_rad: {value: 0.55585958600531468, stddev: 0.008811453073134726}
  torque_per_volt_nm_per_v: {value: 0.31929933947671812, stddev: 0.001414532781560169}
  stiffness_nm_per_rad:
    - {kp: 800, vin_v: 12, value: 8.8199494645060295, stddev: 0.039073390097499841}
friction_bound:
  equation: "|tau_f| <= v0 + v1 |q| + v2 qd^2 (SPEC eq. 2)"
  v0_nm: 3.0154999087149985
  v1_nm_per_rad: 0.1024
  v2_nm_s2_per_rad2: 0.010240000000000001
  coverage_target: 0.98999999999999999
  coverage_achieved: 0.99029430181590483
metrics:
  train_mae_rad: 0.011109532305517086
  holdout_mae_rad: 0
  cost: 0.9607542588611655
  iterations: 41
  fit_time_s: 2.184489358
logs:
  - {name: /work/main/datasets/synthetic/cool3_shoulder_multisine.csv, role: train, mae_rad: 0.004997743648556029, residual_lag1_autocorrelation: 0}
  - {name: /work/main/datasets/synthetic/cool3_shoulder_steps.csv, role: train, mae_rad: 0.017221320962478144, residual_lag1_autocorrelation: 0}
provenance:
  logs_hash: fnv1a64:c3b23615ec094c68
  tool: smc ident���ify 0.1.0
