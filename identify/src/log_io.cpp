#include "smc/identify/log_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "smc/common/atomic_file.h"
#include "smc/common/csv.h"
#include "smc/common/error.h"
#include "smc/common/strict_json.h"

namespace smc::identify {
namespace {

constexpr double kMaxAngleRad = 4.0 * std::numbers::pi;

void check_angle(double v, const std::string& source, int line, const std::string& column) {
  if (std::abs(v) > kMaxAngleRad) {
    throw InputError(source, line, column,
                     fmt::format("{} is beyond ±4π rad: the log looks like degrees or ticks, "
                                 "expected radians",
                                 v));
  }
}

// The plausible range of every physical quantity a log's metadata gives (docs/formats.md):
// what is outside is a typo or another unit, and would only make the fit fail far from here.
// A key ending in '.' is a per-joint prefix (kp.<joint>). Keys the fit does not read are
// bounded too: a log is a record of the run, and a wrong figure in it misleads whoever reads it.
struct Plausible {
  const char* key;
  double lo, hi;  // lo < v <= hi (lo <= v where zero_allowed)
  bool zero_allowed;
  const char* unit;
  const char* symbol = "value";  // in the message: "expected 0 < kp <= 16383"
  const char* note = "";         // after it
  bool whole = false;            // a register: a whole number
  bool matches(const std::string& k) const {
    const std::string_view pattern(key);
    if (pattern.back() == '.') return k.size() > pattern.size() && k.starts_with(pattern);
    return k == pattern;
  }
};
constexpr Plausible kPlausible[] = {
    {"load_mass_kg", 0.0, 50.0, false, "kg"},
    {"load_length_m", 0.0, 5.0, false, "m"},
    {"load_inertia_kg_m2", 0.0, 10.0, true, "kg·m²"},
    {"vin_v", 0.0, 60.0, false, "V"},
    {"bus_latency_s", 0.0, 1.0, true, "s"},
    // 0 allowed: another joint of the log may hold its position with P = 0; the fitted joint's
    // gain must be > 0 (fit_log_common).
    {"kp.", 0.0, 16383.0, true, "", "kp", " (Position P Gain, raw)", true},
    {"p_divisor.", 0.0, 65536.0, false, "", "divisor"},
    {"pwm_limit.", 0.0, 885.0, true, "", "PWM Limit", " (raw)", true},
    {"zero_ticks.", -1048575.0, 1048575.0, true, "ticks", "value", "", true},
};
constexpr double kMaxSpeedRadS = 1000.0;

void check_plausible(const std::string& key, double v, const std::string& source, int line,
                     const std::string& field) {
  for (const Plausible& p : kPlausible) {
    if (!p.matches(key)) continue;
    if (p.whole && std::isfinite(v) && v != std::floor(v)) {
      throw InputError(source, line, field,
                       fmt::format("{:.6g}: a register holds a whole number", v));
    }
    const bool ok = (p.zero_allowed ? v >= p.lo : v > p.lo) && v <= p.hi;
    if (!ok) {
      const std::string unit = *p.unit ? std::string(" ") + p.unit : "";
      throw InputError(source, line, field,
                       fmt::format("{:.6g}{}, expected {}{} {} {} <= {}{}{}", v, unit, p.lo, unit,
                                   p.zero_allowed ? "<=" : "<", p.symbol, p.hi, unit, p.note));
    }
  }
}

void check_speed(double v, const std::string& source, int line, const std::string& column) {
  if (std::abs(v) > kMaxSpeedRadS) {
    throw InputError(source, line, column,
                     fmt::format("{} rad/s is beyond ±{} rad/s: expected rad/s", v, kMaxSpeedRadS));
  }
}

}  // namespace

ServoLog read_log_csv(const std::string& path) {
  const CsvTable table = read_csv_file(path);
  ServoLog log;
  log.metadata = table.metadata;
  log.metadata_lines = table.metadata_lines;
  // The physical quantities of the metadata, bounded as soon as they are read.
  for (const auto& [key, value] : log.metadata) {
    for (const Plausible& p : kPlausible) {
      if (p.matches(key)) metadata_number(log, path, key);
    }
  }
  const int t_col = table.column_index("t");
  if (t_col < 0) throw InputError(path, table.header_line, "t", "missing time column 't' [s]");
  // Joints: every q_cmd.<joint> column.
  for (const std::string& c : table.columns) {
    if (c.rfind("q_cmd.", 0) == 0) log.joint_names.push_back(c.substr(6));
  }
  if (log.joint_names.empty()) {
    throw InputError(path, table.header_line, "q_cmd.<joint>",
                     "no goal-position column (q_cmd.<joint> [rad])");
  }
  struct Cols {
    int goal, pos, vel, pwm, vin, enable;
  };
  std::vector<Cols> cols;
  for (const std::string& j : log.joint_names) {
    Cols c{table.column_index("q_cmd." + j), table.column_index("q." + j),
           table.column_index("dq." + j),    table.column_index("pwm." + j),
           table.column_index("vin." + j),   table.column_index("torque_enable." + j)};
    if (c.pos < 0)
      throw InputError(path, table.header_line, "q." + j, "missing position column [rad]");
    cols.push_back(c);
  }
  if (table.rows.empty()) throw InputError(path, "", "no data rows");
  log.joints.resize(log.joint_names.size());
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    const int line = table.row_lines[r];
    const double t = row[t_col];
    if (!log.time_s.empty() && !(t > log.time_s.back())) {
      throw InputError(
          path, line, "t",
          fmt::format("t = {} s does not increase (previous row {} s)", t, log.time_s.back()));
    }
    log.time_s.push_back(t);
    for (size_t j = 0; j < cols.size(); ++j) {
      plant::JointChannels& ch = log.joints[j];
      const Cols& c = cols[j];
      const std::string& name = log.joint_names[j];
      check_angle(row[c.goal], path, line, "q_cmd." + name);
      check_angle(row[c.pos], path, line, "q." + name);
      ch.goal_rad.push_back(row[c.goal]);
      ch.position_rad.push_back(row[c.pos]);
      if (c.vel >= 0) {
        check_speed(row[c.vel], path, line, "dq." + name);
        ch.velocity_rad_s.push_back(row[c.vel]);
      }
      if (c.pwm >= 0) {
        if (std::abs(row[c.pwm]) > 1.0 + 1e-9) {
          throw InputError(
              path, line, "pwm." + name,
              fmt::format("{} is outside [-1, 1]: expected a duty cycle, not raw PWM", row[c.pwm]));
        }
        ch.duty.push_back(row[c.pwm]);
      }
      if (c.vin >= 0) {
        if (!(row[c.vin] > 0.0 && row[c.vin] <= 60.0)) {
          throw InputError(path, line, "vin." + name,
                           fmt::format("{} V, expected 0 < V <= 60", row[c.vin]));
        }
        ch.supply_voltage_v.push_back(row[c.vin]);
      }
      if (c.enable >= 0) {
        if (row[c.enable] != 0.0 && row[c.enable] != 1.0) {
          throw InputError(path, line, "torque_enable." + name, "expected 0 or 1");
        }
        ch.torque_enable.push_back(row[c.enable]);
      }
    }
  }
  return log;
}

ServoLog import_pendulum_json(const std::string& path, const std::string& joint_name) {
  const nlohmann::json doc = parse_json_strict(read_file(path), path);
  auto number = [&](const nlohmann::json& node, const std::string& key, const std::string& where) {
    if (!node.contains(key)) throw InputError(path, where + key, "missing field");
    const auto& v = node[key];
    if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;
    if (!v.is_number()) throw InputError(path, where + key, "expected a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) throw InputError(path, where + key, "not finite");
    return x;
  };
  if (!doc.is_object() || !doc.contains("entries") || !doc["entries"].is_array()) {
    throw InputError(path, "entries", "expected an object with an 'entries' list");
  }
  ServoLog log;
  log.joint_names = {joint_name};
  log.joints.resize(1);
  log.metadata["source"] = "xl330-pendulum JSON";
  const auto metadata = [&](const char* key, const char* field) {
    const double v = number(doc, field, "");
    check_plausible(key, v, path, 0, field);
    log.metadata[key] = fmt::format("{}", v);
  };
  metadata("load_mass_kg", "mass");
  metadata("load_length_m", "length");
  const double kp = number(doc, "kp", "");
  if (std::isfinite(kp) && kp != std::floor(kp)) {
    throw InputError(path, "kp", fmt::format("{:.6g}: a register holds a whole number", kp));
  }
  if (!(kp > 0.0 && kp <= 16383.0)) {
    throw InputError(path, "kp", fmt::format("{}, expected a Position P Gain 0 < kp <= 16383", kp));
  }
  log.metadata["kp." + joint_name] = fmt::format("{}", kp);
  metadata("vin_v", "vin");
  if (doc.contains("motor") && doc["motor"].is_string()) log.metadata["motor"] = doc["motor"];
  if (doc.contains("trajectory") && doc["trajectory"].is_string()) {
    log.metadata["trajectory"] = doc["trajectory"];
  }
  plant::JointChannels& ch = log.joints[0];
  const auto& entries = doc["entries"];
  for (size_t i = 0; i < entries.size(); ++i) {
    const std::string where = fmt::format("entries[{}].", i);
    const auto& e = entries[i];
    const double t = number(e, "timestamp", where);
    if (!log.time_s.empty() && !(t > log.time_s.back())) {
      throw InputError(path, where + "timestamp",
                       fmt::format("{} s does not increase (previous {} s)", t, log.time_s.back()));
    }
    const double goal = number(e, "goal_position", where), pos = number(e, "position", where);
    check_angle(goal, path, 0, where + "goal_position");
    check_angle(pos, path, 0, where + "position");
    log.time_s.push_back(t);
    ch.goal_rad.push_back(goal);
    ch.position_rad.push_back(pos);
    ch.velocity_rad_s.push_back(number(e, "speed", where));
    check_speed(ch.velocity_rad_s.back(), path, 0, where + "speed");
    // The same ranges as the CSV reader's vin.* and torque_enable.* columns.
    const double vin = number(e, "input_volts", where);
    if (!(vin > 0.0 && vin <= 60.0)) {
      throw InputError(path, where + "input_volts", fmt::format("{} V, expected 0 < V <= 60", vin));
    }
    const double enable = number(e, "torque_enable", where);
    if (enable != 0.0 && enable != 1.0)
      throw InputError(path, where + "torque_enable", fmt::format("{}, expected 0 or 1", enable));
    ch.supply_voltage_v.push_back(vin);
    ch.torque_enable.push_back(enable);
  }
  if (log.time_s.empty()) throw InputError(path, "entries", "no samples");
  return log;
}

ServoLog read_log(const std::string& path) {
  if (path.size() >= 5 && path.compare(path.size() - 5, 5, ".json") == 0) {
    return import_pendulum_json(path);
  }
  return read_log_csv(path);
}

double mean_sample_period_s(const ServoLog& log) {
  if (log.time_s.size() < 2) return 0.0;
  return (log.time_s.back() - log.time_s.front()) / static_cast<double>(log.time_s.size() - 1);
}

std::string describe_resampling(const ServoLog& in, double period_s) {
  if (in.time_s.size() < 2) return "";
  double lo = 1e300, hi = 0.0;
  for (size_t k = 1; k < in.time_s.size(); ++k) {
    const double d = in.time_s[k] - in.time_s[k - 1];
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  if (std::abs(lo - period_s) <= 1e-3 * period_s && std::abs(hi - period_s) <= 1e-3 * period_s)
    return "";
  const double span = in.time_s.back() - in.time_s.front();
  const double out = std::floor(span / period_s + 1e-9) + 1.0;
  return fmt::format(
      "{} samples {:.1f}-{:.1f} ms apart (mean {:.1f} ms) resampled to {:.0f} every {:g} ms by "
      "linear "
      "interpolation",
      in.time_s.size(), 1e3 * lo, 1e3 * hi, 1e3 * mean_sample_period_s(in), out, 1e3 * period_s);
}

ServoLog resample(const ServoLog& in, double period_s, const std::string& source) {
  if (!(period_s > 0.0)) throw std::invalid_argument("resample: period must be > 0");
  if (in.time_s.size() >= 2) {
    const double span = in.time_s.back() - in.time_s.front();
    const double samples = span / period_s + 1.0;
    if (!(samples <= kMaxResampledSamples)) {
      double gap = 0.0, at = 0.0;
      for (size_t k = 1; k < in.time_s.size(); ++k) {
        if (in.time_s[k] - in.time_s[k - 1] > gap) {
          gap = in.time_s[k] - in.time_s[k - 1];
          at = in.time_s[k - 1];
        }
      }
      throw InputError(
          source, "t",
          fmt::format(
              "{} samples over {:.6g} s: {} samples every {:g} s, more than the {:.0f} "
              "a log may have (largest gap {:.6g} s after t = {:.6g} s: timestamps in "
              "milliseconds, or a gap in the recording?)",
              in.time_s.size(), span,
              samples < 1e15 ? fmt::format("{:.0f}", samples) : fmt::format("{:.3g}", samples),
              period_s, kMaxResampledSamples, gap, at));
    }
  }
  ServoLog out;
  out.metadata = in.metadata;
  out.joint_names = in.joint_names;
  out.joints.resize(in.joints.size());
  if (in.time_s.size() < 2) return in;
  const double t0 = in.time_s.front(), t1 = in.time_s.back();
  size_t k = 0;
  auto lerp = [&](const std::vector<double>& v, double a) {
    return v.empty() ? 0.0 : v[k] + a * (v[k + 1] - v[k]);
  };
  // Each time t0 + i dt computed afresh: summed, dt's rounding drifts the grid off a log's own
  // samples (a ten-thousandth of a nanosecond after 2400 sums of 5 ms), and a step channel
  // then takes the sample before a change for the change's own (a torque-off 5 ms late).
  const auto count = static_cast<size_t>(std::floor((t1 - t0) / period_s + 1e-9)) + 1;
  for (size_t i = 0; i < count; ++i) {
    const double t = t0 + static_cast<double>(i) * period_s;
    while (k + 2 < in.time_s.size() && in.time_s[k + 1] < t) ++k;
    const double a = std::clamp((t - in.time_s[k]) / (in.time_s[k + 1] - in.time_s[k]), 0.0, 1.0);
    // torque_enable: the value of the last sample at or before t (within a millionth of the
    // interval, so a grid point on a sample takes that sample's).
    const bool at_next = a > 1.0 - 1e-6;
    out.time_s.push_back(t - t0);
    for (size_t j = 0; j < in.joints.size(); ++j) {
      const plant::JointChannels& c = in.joints[j];
      plant::JointChannels& o = out.joints[j];
      o.goal_rad.push_back(lerp(c.goal_rad, a));
      o.position_rad.push_back(lerp(c.position_rad, a));
      if (!c.velocity_rad_s.empty()) o.velocity_rad_s.push_back(lerp(c.velocity_rad_s, a));
      if (!c.duty.empty()) o.duty.push_back(lerp(c.duty, a));
      if (!c.supply_voltage_v.empty()) o.supply_voltage_v.push_back(lerp(c.supply_voltage_v, a));
      if (!c.torque_enable.empty())
        o.torque_enable.push_back(at_next ? c.torque_enable[k + 1] : c.torque_enable[k]);
    }
  }
  return out;
}

void check_identifiable(const ServoLog& log, const std::string& source,
                        const std::vector<std::string>& joints, double min_excitation_rad) {
  if (log.size() < 20) {
    throw InputError(source, "",
                     fmt::format("{} samples, too few to identify anything (>= 20)", log.size()));
  }
  for (const std::string& j : joints) {
    const auto it = std::find(log.joint_names.begin(), log.joint_names.end(), j);
    if (it == log.joint_names.end()) {
      std::string have;
      for (const auto& n : log.joint_names) have += (have.empty() ? "" : ", ") + n;
      throw InputError(source, "q_cmd." + j,
                       "joint '" + j + "' not in the log (it has: " + have + ")");
    }
    const plant::JointChannels& c = log.joints[it - log.joint_names.begin()];
    const auto [lo, hi] = std::minmax_element(c.goal_rad.begin(), c.goal_rad.end());
    if (*hi - *lo <= min_excitation_rad) {
      throw InputError(source, "q_cmd." + j,
                       fmt::format("the goal spans only {:.2g} rad: no excitation, nothing to "
                                   "identify (needs > {:.2g} rad)",
                                   *hi - *lo, min_excitation_rad));
    }
  }
}

std::vector<std::string> unknown_metadata_notes(const ServoLog& log, const std::string& source) {
  // Every key a writer of this toolkit puts in a log (docs/formats.md), exact or per joint.
  static const char* const kKeys[] = {"load_mass_kg",
                                      "load_length_m",
                                      "load_inertia_kg_m2",
                                      "vin_v",
                                      "bus_latency_s",
                                      "seed",
                                      "trajectory",
                                      "robot",
                                      "source",
                                      "payload",
                                      "excitation",
                                      "stopped",
                                      "stop",
                                      "gains",
                                      "motor",
                                      "converter",
                                      "converter_lookahead_s",
                                      "encoder_noise_in_firmware"};
  static const char* const kPrefixes[] = {
      "kp.",         "p_divisor.", "pwm_limit.",         "servo.",
      "zero_ticks.", "direction.", "encoder_offset_rad."};
  std::vector<std::string> notes;
  for (const auto& [key, value] : log.metadata) {
    bool known = false;
    for (const char* k : kKeys) known = known || key == k;
    for (const char* p : kPrefixes) known = known || key.starts_with(p);
    if (known) continue;
    const auto at = log.metadata_lines.find(key);
    notes.push_back(
        fmt::format("{}{}: # {}: not a key this toolkit reads or writes (a typo? "
                    "docs/formats.md lists them); ignored",
                    source, at == log.metadata_lines.end() ? "" : fmt::format(":{}", at->second),
                    key.substr(0, 40)));
  }
  return notes;
}

double metadata_number(const ServoLog& log, const std::string& source, const std::string& key) {
  const auto it = log.metadata.find(key);
  if (it == log.metadata.end())
    throw InputError(source, "# " + key, "missing metadata line '# " + key + ": <value>'");
  const auto at = log.metadata_lines.find(key);
  const int line = at == log.metadata_lines.end() ? 0 : at->second;
  try {
    size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used != it->second.size() || !std::isfinite(v)) throw std::invalid_argument("bad");
    check_plausible(key, v, source, line, "# " + key);
    return v;
  } catch (const InputError&) {
    throw;
  } catch (const std::out_of_range&) {
    throw InputError(source, line, "# " + key,
                     quoted(it->second) +
                         " is beyond what a double holds (magnitude above 1.8e308 or below "
                         "2.2e-308 but not 0)");
  } catch (const std::exception&) {
    throw InputError(source, line, "# " + key, quoted(it->second) + " is not a number");
  }
}

}  // namespace smc::identify
