// The parametric bootstrap of a whole-arm fit (identify/whole_arm.h): the fitted arm run again
// on the training logs' goals with fresh noise in its encoders, each replica refitted, the
// deviations the spread of the replicas' estimates.
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "fit_log_common.h"
#include "smc/common/error.h"
#include "smc/identify/whole_arm.h"
#include "smc/plant/plant.h"
#include "smc/plant/recorder.h"
#include "smc/plant/trajectory.h"

namespace smc::identify {

WholeArmDeviations WholeArmFit::deviations() const {
  WholeArmDeviations d;
  for (const WholeArmServo& s : servos) {
    d.servos.push_back({s.stddev, s.alpha_beta_covariance, s.coulomb_static_excess_covariance,
                        s.position_offset_stddev_rad});
  }
  d.payload_mass_stddev_kg = payload_mass_stddev_kg;
  d.payload_com_stddev_m = payload_com_stddev_m;
  d.read_delay_stddev_s = read_delay_stddev_s;
  d.reading_noise_stddev_rad = reading_noise_stddev_rad;
  return d;
}

plant::RobotDescription whole_arm_fitted_robot(const WholeArmFit& fit,
                                               const plant::RobotDescription& robot) {
  plant::RobotDescription r = robot;
  if (fit.servos.size() != r.servos.size()) {
    throw std::invalid_argument(fmt::format("whole-arm fit of {} joints for a robot of {}",
                                            fit.servos.size(), r.servos.size()));
  }
  for (size_t j = 0; j < r.servos.size(); ++j) {
    const WholeArmServo& s = fit.servos[j];
    plant::MotorParams<double>& m = r.servos[j].servo.motor;
    m.torque_constant_nm_per_a = s.torque_constant_nm_per_a();
    m.resistance_ohm = s.resistance_ohm();
    m.armature_kg_m2 = s.armature_kg_m2;
    m.friction.coulomb_nm = s.coulomb_nm;
    m.friction.static_nm = s.coulomb_nm + s.static_excess_nm;
    m.friction.stribeck_velocity_rad_s = s.stribeck_velocity_rad_s;
    m.friction.viscous_nm_s_per_rad = s.viscous_nm_s_per_rad;
    r.arm.joints[j].armature_kg_m2 = s.armature_kg_m2;  // the dynamics' copy
  }
  if (fit.payload_fitted && r.payload) {
    r.payload->inertia.mass_kg = fit.payload_mass_kg;
    r.payload->inertia.com_m =
        Eigen::Vector3d(fit.payload_com_m[0], fit.payload_com_m[1], fit.payload_com_m[2]);
  }
  return r;
}

plant::ServoLog whole_arm_replica_log(const plant::RobotDescription& fitted, const WholeArmFit& fit,
                                      const plant::ServoLog& log, const std::string& source,
                                      std::uint64_t seed, int plant_substeps_per_tick) {
  const int n = fitted.arm.dof();
  plant::RobotDescription robot = fitted;
  std::vector<std::vector<double>> goals;
  std::vector<std::vector<double>> torque_on;
  double period_s = 0.0;
  for (int j = 0; j < n; ++j) {
    plant::JointServo& js = robot.servos[static_cast<size_t>(j)];
    const std::string& name = robot.arm.joints[static_cast<size_t>(j)].name;
    const FitLog f = detail::fit_log_common(log, source, name, js.servo.supply_voltage_v);
    js.servo.firmware.p_gain_raw = static_cast<int>(std::lround(f.kp));
    if (!f.supply_v.empty()) js.servo.supply_voltage_v = f.supply_v.front();
    goals.push_back(f.goal_rad);
    torque_on.push_back(f.torque_on);
    period_s = f.period_s;
  }
  const size_t samples = goals.front().size();
  std::vector<double> t(samples);
  for (size_t k = 0; k < samples; ++k) t[k] = period_s * static_cast<double>(k);
  // Each joint's torque-off runs, as intervals of the replica's time (all the joints' together
  // where they are off together).
  plant::OpenLoopOptions record;
  record.sample_period_s = period_s;
  for (int j = 0; j < n; ++j) {
    const std::vector<double>& on = torque_on[static_cast<size_t>(j)];
    const std::string& name = robot.arm.joints[static_cast<size_t>(j)].name;
    double off_from = -1.0;
    for (size_t k = 0; k <= samples; ++k) {
      const bool off = k < samples && on[k] < 0.5;
      const double tk = k < samples ? t[k] : t.back() + period_s;
      if (off && off_from < 0.0) off_from = tk;
      if (!off && off_from >= 0.0) {
        record.torque_off.push_back({off_from, tk, {name}});
        off_from = -1.0;
      }
    }
  }
  plant::PlantOptions po;
  po.substeps_per_tick = plant_substeps_per_tick;
  po.bus_latency_s = fit.read_delay_s;
  po.position_noise_rad =
      fit.reading_noise_rad > 0.0 ? fit.reading_noise_rad : fit.residual_rms_rad;
  po.encoder_noise_in_firmware = true;
  po.seed = seed;
  if (fit.position_offsets_fitted) {  // the encoders as calibrated as the fit found them
    for (const WholeArmServo& s : fit.servos)
      po.encoder_offset_rad.push_back(s.position_offset_rad);
  }
  const plant::PlantModel model(robot, po);
  const auto trajectory = plant::make_sampled_trajectory(t, goals);
  plant::ServoLog replica = plant::record_open_loop(model, *trajectory, record);
  if (const std::string diverged = plant::open_loop_divergence(replica, model.physics_step_s());
      !diverged.empty()) {
    throw std::runtime_error(fmt::format("{}: bootstrap replica: {}", source, diverged));
  }
  replica.metadata["source"] = "bootstrap replica of " + source;
  return replica;
}

namespace {

// Sample covariance (n − 1) of two equally long series.
double covariance(const std::vector<double>& a, const std::vector<double>& b) {
  const size_t n = a.size();
  double ma = 0.0, mb = 0.0;
  for (size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double c = 0.0;
  for (size_t i = 0; i < n; ++i) c += (a[i] - ma) * (b[i] - mb);
  return c / static_cast<double>(n - 1);
}
double stddev(const std::vector<double>& a) {
  return std::sqrt(covariance(a, a));
}

}  // namespace

void bootstrap_whole_arm(WholeArmFit& fit, const plant::RobotDescription& robot,
                         const std::vector<plant::ServoLog>& logs,
                         const std::vector<std::string>& sources, const WholeArmOptions& options,
                         const WholeArmBootstrapOptions& bootstrap,
                         const std::function<void(int, int, double)>& progress) {
  if (bootstrap.replicas < 2) {
    throw std::invalid_argument(
        fmt::format("bootstrap: {} replicas, expected at least 2", bootstrap.replicas));
  }
  if (logs.size() != sources.size()) {
    throw std::invalid_argument("bootstrap: one source name per log");
  }
  const plant::RobotDescription fitted = whole_arm_fitted_robot(fit, robot);
  const size_t n = fit.servos.size();
  std::vector<WholeArmReplicaEstimate> estimates;  // of the replicas fitted
  int failed = 0;
  WholeArmOptions replica_options = options;
  replica_options.offset_score_test = false;         // a replica's hints would go unread
  replica_options.simulated_deviation_replicas = 0;  // nor its deviations
  for (int r = 1; r <= bootstrap.replicas; ++r) {
    double fit_s = 0.0;
    // A log that cannot be replayed (a simulation that diverges, metadata the replay needs
    // missing) is refused as it is: every replica would fail alike.
    std::vector<plant::ServoLog> replica;
    std::vector<std::string> names;
    for (size_t i = 0; i < logs.size(); ++i) {
      const std::uint64_t seed =
          bootstrap.seed * 1000003ULL + 1000ULL * static_cast<std::uint64_t>(r) + i;
      replica.push_back(whole_arm_replica_log(fitted, fit, logs[i], sources[i], seed,
                                              bootstrap.plant_substeps_per_tick));
      names.push_back(fmt::format("{} (bootstrap replica {})", sources[i], r));
    }
    try {
      const WholeArmFit f = fit_whole_arm(robot, replica, names, replica_options);
      fit_s = f.fit_time_s;
      WholeArmReplicaEstimate e;
      e.replica = r;
      e.iterations = f.iterations;
      e.fit_time_s = f.fit_time_s;
      for (WholeArmServo s : f.servos) {
        s.stddev.fill(0.0);
        s.alpha_beta_covariance = s.coulomb_static_excess_covariance = 0.0;
        s.position_offset_stddev_rad = 0.0;
        e.servos.push_back(s);
      }
      e.payload_mass_kg = f.payload_mass_kg;
      e.payload_com_m = f.payload_com_m;
      e.read_delay_s = f.read_delay_s;
      e.reading_noise_rad = f.reading_noise_rad;
      estimates.push_back(std::move(e));
    } catch (const std::runtime_error&) {
      ++failed;  // the spread is of the replicas that could be fitted; the count says so
    }
    if (progress) progress(r, bootstrap.replicas, fit_s);
  }
  const int done = bootstrap.replicas - failed;
  if (done < 2) {
    throw std::runtime_error(
        fmt::format("bootstrap: {} of {} replicas could not be simulated or fitted: no spread",
                    failed, bootstrap.replicas));
  }
  // One estimate over the replicas.
  const auto column = [&estimates](const auto& value) {
    std::vector<double> c;
    for (const WholeArmReplicaEstimate& e : estimates) c.push_back(value(e));
    return c;
  };
  // Servo j's parameter k in WholeArmServo::stddev's order.
  const auto servo = [&column](size_t j, size_t k) {
    return column([j, k](const WholeArmReplicaEstimate& e) {
      const WholeArmServo& s = e.servos[j];
      const double p[7] = {s.alpha_nm_per_v,      s.beta_nm_s_per_rad, s.armature_kg_m2,
                           s.coulomb_nm,          s.static_excess_nm,  s.stribeck_velocity_rad_s,
                           s.viscous_nm_s_per_rad};
      return p[k];
    });
  };
  fit.linearised = fit.deviations();
  for (size_t j = 0; j < n; ++j) {
    WholeArmServo& s = fit.servos[j];
    for (size_t k = 0; k < 7; ++k) {
      if (std::isnan(s.stddev[k])) continue;  // held (the Stribeck velocity): no deviation
      s.stddev[k] = stddev(servo(j, k));
    }
    s.alpha_beta_covariance = covariance(servo(j, 0), servo(j, 1));
    s.coulomb_static_excess_covariance = covariance(servo(j, 3), servo(j, 4));
    if (s.position_offset_fitted) {
      s.position_offset_stddev_rad = stddev(column(
          [j](const WholeArmReplicaEstimate& e) { return e.servos[j].position_offset_rad; }));
    }
  }
  if (fit.payload_fitted) {
    fit.payload_mass_stddev_kg =
        stddev(column([](const WholeArmReplicaEstimate& e) { return e.payload_mass_kg; }));
    for (size_t k = 0; k < 3; ++k) {
      fit.payload_com_stddev_m[k] =
          stddev(column([k](const WholeArmReplicaEstimate& e) { return e.payload_com_m[k]; }));
    }
  }
  fit.read_delay_stddev_s =
      stddev(column([](const WholeArmReplicaEstimate& e) { return e.read_delay_s; }));
  if (fit.reading_noise_fitted) {
    fit.reading_noise_stddev_rad =
        stddev(column([](const WholeArmReplicaEstimate& e) { return e.reading_noise_rad; }));
  }
  fit.bootstrap_replicas = done;
  fit.bootstrap_failed = failed;
  fit.bootstrap_estimates = std::move(estimates);
}

std::string format_bootstrap_replicas(const WholeArmFit& fit) {
  if (fit.bootstrap_estimates.empty()) return "";
  std::string out = "replica,iterations,fit_time_s";
  for (const WholeArmServo& s : fit.servos) {
    for (const char* k : {"torque_constant_nm_per_a", "resistance_ohm", "armature_kg_m2",
                          "coulomb_nm", "static_nm", "viscous_nm_s_per_rad"}) {
      out += fmt::format(",{}.{}", s.joint, k);
    }
  }
  if (fit.payload_fitted) out += ",payload_mass_kg,payload_com_x_m,payload_com_y_m,payload_com_z_m";
  out += ",read_delay_s,reading_noise_rad";
  if (fit.position_offsets_fitted) {
    for (const WholeArmServo& s : fit.servos)
      out += fmt::format(",{}.position_offset_rad", s.joint);
  }
  out += "\n";
  for (const WholeArmReplicaEstimate& e : fit.bootstrap_estimates) {
    out += fmt::format("{},{},{:.3f}", e.replica, e.iterations, e.fit_time_s);
    for (const WholeArmServo& s : e.servos) {
      out += fmt::format(",{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}", s.torque_constant_nm_per_a(),
                         s.resistance_ohm(), s.armature_kg_m2, s.coulomb_nm,
                         s.coulomb_nm + s.static_excess_nm, s.viscous_nm_s_per_rad);
    }
    if (fit.payload_fitted) {
      out += fmt::format(",{:.9g},{:.9g},{:.9g},{:.9g}", e.payload_mass_kg, e.payload_com_m[0],
                         e.payload_com_m[1], e.payload_com_m[2]);
    }
    out += fmt::format(",{:.9g},{:.9g}", e.read_delay_s, e.reading_noise_rad);
    if (fit.position_offsets_fitted) {
      for (const WholeArmServo& s : e.servos) out += fmt::format(",{:.9g}", s.position_offset_rad);
    }
    out += "\n";
  }
  return out;
}

}  // namespace smc::identify
