// `smc excite`: a multi-joint goal trajectory for the whole-arm identification
// (identify/excitation_design.h), written as a goal CSV that `smc record --trajectory` runs on
// the arm and `smc simulate --trajectory` on the simulated one.
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>

#include "commands.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/io_guard.h"
#include "smc/identify/excitation_design.h"
#include "smc/plant/log.h"

namespace smc::app {

namespace {

struct ExciteArgs {
  std::string robot = "cool3";
  std::string out = "excite.csv";
  identify::ExcitationDesignOptions options;
  std::vector<std::string> torque_off;
  std::string criterion = "log-det";
  double noise_rad = 0.0005;
  std::vector<std::string> given;  // logs the fit will also see
  std::string simulated_log;       // the kept candidate's simulated log (empty: not written)
  bool quiet = false;
};

int run_excite(const ExciteArgs& a) {
  const plant::RobotDescription robot = load_robot(a.robot);
  identify::ExcitationDesignOptions o = a.options;
  o.torque_off = parse_torque_off(a.torque_off);
  o.criterion = identify::parse_criterion(a.criterion);
  if (!(a.noise_rad > 0.0 && a.noise_rad <= 0.1))
    throw InputError("--noise", "",
                     fmt::format("{} rad, expected 0 < noise <= 0.1 rad", a.noise_rad));
  o.validate();
  {
    std::vector<InputPath> logs;
    for (const auto& p : a.given) logs.push_back({"--given", p});
    check_distinct_inputs(logs);
  }
  // The logs in hand, on the design's sample grid (as `smc identify --resample` would take
  // them at the same period).
  for (const std::string& path : a.given) {
    o.given_logs.push_back(
        read_resampled_log(path, o.sample_period_s, "excite", a.quiet, "--sample-period"));
    o.given_sources.push_back(path);
  }
  identify::check_design_joints(robot, o);
  const std::string with = a.given.empty()
                               ? std::string()
                               : fmt::format(" together with the {} given log{}", a.given.size(),
                                             a.given.size() == 1 ? "" : "s");
  if (!a.quiet) {
    std::fprintf(stderr,
                 "excite: %d joints of %s, %.0f s, %d harmonics of %.3g Hz per joint; %d "
                 "candidates, each scored on a simulated log%s by the whole-arm fit's "
                 "information ...\n",
                 robot.arm.dof(), robot.source.c_str(), o.duration_s, o.harmonics_per_joint,
                 o.base_frequency_hz, o.candidates, with.c_str());
  }
  const auto progress = [&](int i, int n, const identify::WholeArmInformation& info) {
    if (a.quiet) return;
    std::string worst =
        info.worst_parameter.empty()
            ? std::string("none informed")
            : fmt::format("{:.2f}% ({})",
                          100.0 * a.noise_rad * info.worst_relative_deviation_per_rad,
                          info.worst_parameter);
    if (info.uninformed_parameters > 0)
      worst += fmt::format(", {} not informed", info.uninformed_parameters);
    std::fprintf(stderr, "  candidate %d/%d: ln det %.2f, worst deviation %s\n", i + 1, n,
                 info.log_det, worst.c_str());
  };
  const identify::ExcitationDesign d = identify::design_excitation(robot, o, progress);
  // The simulated log first: a failed second write then leaves no new goal file beside an
  // earlier design's simulated log.
  const std::string goals = identify::format_goal_csv(d);
  if (!a.simulated_log.empty()) plant::write_log_csv(a.simulated_log, d.simulated_log);
  write_file_atomic(a.out, goals);
  if (a.quiet) return 0;
  std::printf(
      "excite: candidate %d kept (--criterion %s): ln det %.2f of the relative information (%d "
      "parameters, rank %d, condition number %.3g)\n",
      d.chosen + 1, a.criterion.c_str(), d.information.log_det, d.information.parameters,
      d.information.rank, d.information.condition_number);
  // Columns as wide as the longest name (an arm6's j5_wrist_pitch, its parameters' names).
  int joint_width = 12;
  for (const std::string& j : d.joints)
    joint_width = std::max(joint_width, static_cast<int>(j.size()));
  std::printf("  %-*s %-28s %14s %18s\n", joint_width, "joint", "frequencies [Hz]", "peak [rad]",
              "peak goal [rad/s]");
  for (size_t j = 0; j < d.joints.size(); ++j) {
    std::string f;
    for (double x : d.frequencies_hz[j]) f += fmt::format("{}{:.3g}", f.empty() ? "" : " ", x);
    std::printf("  %-*s %-28s %14.3f %18.2f\n", joint_width, d.joints[j].c_str(), f.c_str(),
                d.amplitude_rad[j], d.peak_velocity_rad_s[j]);
  }
  // What a fit to this log (with the given ones) would report at --noise, to first order
  // (continuous readings: whole ticks inform less, so these are lower bounds).
  std::printf(
      "  predicted deviations from this log%s at %.3g mrad of reading noise (linearised, "
      "continuous readings: a lower bound):\n",
      a.given.empty() ? " alone" : with.c_str(), 1e3 * a.noise_rad);
  const identify::WholeArmInformation& info = d.information;
  int name_width = 34;
  for (const std::string& n : info.names)
    name_width = std::max(name_width, static_cast<int>(n.size()));
  for (size_t i = 0; i < info.names.size(); ++i) {
    const double dev = a.noise_rad * info.deviation_per_rad[i];
    const bool com = info.names[i].rfind("payload.com_", 0) == 0;
    const bool relative = !com && std::abs(info.values[i]) > 0.0;
    std::string shown = std::isfinite(dev) ? fmt::format("± {:<10.3g}", dev)
                                           : std::string("not informed (a null direction)");
    if (relative && std::isfinite(dev))
      shown += fmt::format(" ({:.2f}%)", 100.0 * dev / std::abs(info.values[i]));
    std::printf("  %-*s %12.5g %s\n", name_width, info.names[i].c_str(), info.values[i],
                shown.c_str());
  }
  if (info.worst_parameter.empty())
    std::printf("  no servo parameter or payload mass is informed by this log%s\n", with.c_str());
  else
    std::printf("  worst-informed: %s, ±%.2f%%%s\n", info.worst_parameter.c_str(),
                100.0 * a.noise_rad * info.worst_relative_deviation_per_rad,
                info.uninformed_parameters > 0
                    ? fmt::format("; {} more not informed (a fall or a coast, the torque off, "
                                  "separates the back-EMF from the viscous friction)",
                                  info.uninformed_parameters)
                          .c_str()
                    : "");
  const size_t asked = identify::resolve_coast_joints(robot, a.options.coast_joints).size() *
                       static_cast<size_t>(a.options.coasts_per_joint);
  if (d.coasts.size() < asked)
    std::fprintf(stderr,
                 "smc: warning: --coast: room for %zu of the %zu coasts asked (each %g s, %g s "
                 "apart, inside the fades): shorten them, ask fewer, or lengthen --duration\n",
                 d.coasts.size(), asked, a.options.coast_s, identify::kCoastGap_s);
  std::string off;
  for (const std::string& t : a.torque_off) off += " --torque-off " + t;
  for (const plant::TorqueOffInterval& c : d.coasts)
    off += fmt::format(" --torque-off {:.6g}:{:.6g}:{}", c.start_s, c.end_s, c.joints.front());
  std::printf("  written: %s (%.0f s, %zu rows); run it with `smc record --trajectory %s%s`%s\n",
              a.out.c_str(), d.duration_s, d.time_s.size(), a.out.c_str(), off.c_str(),
              off.empty() ? "" : " (or smc simulate with the same --torque-off)");
  if (!a.simulated_log.empty())
    std::printf(
        "  written: %s, its log on the robot file's arm as scored (give it to the next design "
        "with --given, or record the design and give that)\n",
        a.simulated_log.c_str());
  return 0;
}

}  // namespace

Runner add_excite_command(CLI::App& app) {
  auto args = std::make_shared<ExciteArgs>();
  CLI::App* sub = app.add_subcommand(
      "excite",
      "Design an excitation for `smc identify --whole-arm`: per joint a sum of harmonics of one "
      "base frequency on harmonic numbers no other joint uses, within the joint limits and the "
      "servos' no-load speed, faded in and out; of --candidates random phase draws, the one "
      "whose simulated log gives the whole-arm fit the most information (largest log det, "
      "D-optimal) is written as a goal trajectory CSV (t, q_cmd.<joint>...) for `smc record "
      "--trajectory`. With --given, each candidate is scored together with the logs already in "
      "hand (a sequence of designs, each informing what the earlier ones leave least "
      "informed).");
  sub->add_option("--robot", args->robot, "Preset or robot YAML")->capture_default_str();
  output_file(sub->add_option("--out", args->out, "Goal trajectory CSV"), args->out)
      ->capture_default_str();
  sub->add_option("--duration", args->options.duration_s,
                  "Duration [s], rounded up to whole periods of the base frequency")
      ->capture_default_str();
  sub->add_option("--base-frequency", args->options.base_frequency_hz,
                  "Base frequency f0 [Hz]: every component a multiple of it")
      ->capture_default_str();
  sub->add_option("--harmonics", args->options.harmonics_per_joint, "Harmonics per joint")
      ->capture_default_str();
  sub->add_option("--amplitude", args->options.max_amplitude_rad,
                  "Largest excursion from home [rad]")
      ->capture_default_str();
  sub->add_option("--limit-fraction", args->options.limit_fraction,
                  "Excursion at most this share of the room from home to the nearer joint limit")
      ->capture_default_str();
  sub->add_option("--velocity-fraction", args->options.velocity_fraction,
                  "Goal speed at most this share of the servo's no-load speed V/k_t")
      ->capture_default_str();
  sub->add_option("--ramp", args->options.ramp_s, "Fade-in and fade-out [s]")
      ->capture_default_str();
  sub->add_option("--candidates", args->options.candidates, "Phase draws scored")
      ->capture_default_str();
  sub->add_option("--seed", args->options.seed, "Seed of the draws")->capture_default_str();
  sub->add_option("--sample-period", args->options.sample_period_s,
                  "Row period of the CSV and of the simulated logs [s]")
      ->capture_default_str();
  sub->add_option(
      "--torque-off", args->torque_off,
      "Score the design with torque off during START:END [s], or with START:END:JOINT,... "
      "those joints' only (repeatable), as `smc "
      "simulate --torque-off` runs it and `smc record --torque-off` records it (it "
      "separates back-EMF from viscous friction)");
  sub->add_option("--coast", args->options.coast_joints,
                  "Coast these joints (comma-separated): each gets --coasts intervals of "
                  "--coast-duration with its torque alone off, where its goal is fastest, scored "
                  "with them and printed as `smc record --torque-off` options. For joints without "
                  "a gravity load (a base yaw, a wrist roll whose payload is on its axis): the "
                  "arm does not fall. `auto`: the joints that turn about the vertical at every "
                  "pose (a base yaw), which gravity never loads")
      ->delimiter(',');
  sub->add_option("--coasts", args->options.coasts_per_joint, "--coast: intervals per joint")
      ->capture_default_str();
  sub->add_option("--coast-duration", args->options.coast_s, "--coast: each interval [s]")
      ->capture_default_str();
  sub->add_option("--criterion", args->criterion,
                  "Rank the candidates by log-det (the largest ln det of the relative "
                  "information: D-optimal) or worst-deviation (the smallest largest relative "
                  "deviation of a servo parameter or the payload's mass)")
      ->check(CLI::IsMember({"log-det", "worst-deviation"}))
      ->capture_default_str();
  sub->add_option("--noise", args->noise_rad,
                  "Reading noise [rad] the predicted deviations are printed at (one standard "
                  "deviation; it does not change the design)")
      ->capture_default_str();
  sub->add_option("--given", args->given,
                  "Logs the whole-arm fit will also be given (recorded with `smc record`, or an "
                  "earlier design's --simulated-log): every candidate is scored together with "
                  "them, so that the design informs what they leave least informed (resampled "
                  "to --sample-period)");
  output_file(sub->add_option("--simulated-log", args->simulated_log,
                              "Also write the kept candidate's simulated log (SPEC §7 CSV: the "
                              "robot file's arm, its coasts and --torque-off applied), for the "
                              "next design's --given"),
              args->simulated_log);
  sub->add_flag("--quiet", args->quiet, "Print nothing on success");
  return [args] { return run_excite(*args); };
}

}  // namespace smc::app
