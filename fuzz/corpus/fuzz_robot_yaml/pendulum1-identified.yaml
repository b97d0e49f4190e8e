# pendulum1: one Dynamixel XL330-M288 on the pendulum rig of the shared logs (7.4 V,
# Position P Gain 100/200/400 in the logs; set them with --kp and --vin).
# The motor values are first estimates from the ROBOTIS datasheet (stall torque and current,
# no-load speed); `smc identify` replaces them with values fitted to the logs.
schema: smc-robot/1
name: pendulum1
urdf: pendulum1.urdf
gravity_m_s2: [0, 0, -9.81]
servos:
  XL330-M288:
    torque_constant_nm_per_a: 0.38
    resistance_ohm: 3.4
    armature_kg_m2: 0.0025
    supply_voltage_v: 7.4
    friction: {coulomb_nm: 0.03, static_nm: 0.05, stribeck_velocity_rad_s: 0.1,
               viscous_nm_s_per_rad: 0.01}
    firmware: {p_gain_raw: 400, p_divisor: 256, pwm_limit_raw: 885, rate_hz: 1000}
joints:
  pendulum: {servo: XL330-M288, id: 1, identification: identify-pendulum/identification.yaml}
