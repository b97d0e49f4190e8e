#include "smc/plant/trajectory.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "smc/common/csv.h"
#include "smc/common/error.h"

namespace smc::plant {

void Trajectory::bounds(double dt_s, JointVectord& lowest, JointVectord& highest) const {
  TrajectorySample s;
  sample(0.0, s);
  lowest = highest = s.position_rad;
  for (double t = 0.0; t <= duration_s() + 0.5 * dt_s; t += dt_s) {
    sample(t, s);
    lowest = lowest.cwiseMin(s.position_rad);
    highest = highest.cwiseMax(s.position_rad);
  }
}

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Quintic smoothstep fade: 0 → 1 over [0, ramp] and 1 → 0 over [T − ramp, T], with its first
// and second time derivatives.
struct Fade {
  double w, dw, ddw;
};
Fade fade(double t, double duration, double ramp) {
  if (ramp <= 0.0) return {1.0, 0.0, 0.0};
  auto rise = [&](double x, double sign) -> Fade {
    x = std::clamp(x, 0.0, 1.0);
    const double w = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    const double dw = 30.0 * x * x * (1.0 - x) * (1.0 - x) / ramp;
    const double ddw = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (ramp * ramp);
    return {w, sign * dw, ddw};
  };
  if (t < ramp) return rise(t / ramp, 1.0);
  if (t > duration - ramp) return rise((duration - t) / ramp, -1.0);
  return {1.0, 0.0, 0.0};
}

void check_joint_vectors(const std::vector<double>& center, const std::vector<double>& amplitude,
                         const char* what) {
  if (center.empty() || center.size() != amplitude.size() ||
      center.size() > static_cast<size_t>(kMaxJoints)) {
    throw std::invalid_argument(fmt::format(
        "{}: center_rad and amplitude_rad need one value per joint (1..{})", what, kMaxJoints));
  }
  for (size_t j = 0; j < center.size(); ++j) {
    if (!std::isfinite(center[j]) || !std::isfinite(amplitude[j]) || amplitude[j] < 0.0) {
      throw std::invalid_argument(fmt::format(
          "{}: joint {}: center and amplitude must be finite, amplitude >= 0", what, j));
    }
  }
}

void check_duration(double duration, double ramp, const char* what) {
  if (!(duration > 0.0 && std::isfinite(duration))) {
    throw std::invalid_argument(fmt::format("{}: duration_s = {}, expected > 0", what, duration));
  }
  if (!(ramp >= 0.0 && 2.0 * ramp <= duration)) {
    throw std::invalid_argument(
        fmt::format("{}: ramp_s = {}, expected 0 <= ramp_s <= duration_s / 2", what, ramp));
  }
}

// Base for the faded periodic signals: q = c + w(t) A s(t).
class FadedSignal : public Trajectory {
 public:
  FadedSignal(std::vector<double> center, std::vector<double> amplitude, double duration,
              double ramp)
      : center_(std::move(center)),
        amplitude_(std::move(amplitude)),
        duration_(duration),
        ramp_(ramp) {}
  int dof() const override { return static_cast<int>(center_.size()); }
  double duration_s() const override { return duration_; }
  void sample(double t, TrajectorySample& out) const override {
    const int n = dof();
    out.position_rad.resize(n);
    out.velocity_rad_s.resize(n);
    out.acceleration_rad_s2.resize(n);
    t = std::clamp(t, 0.0, duration_);
    const Fade f = fade(t, duration_, ramp_);
    for (int j = 0; j < n; ++j) {
      double s, ds, dds;
      shape(j, t, s, ds, dds);
      const double a = amplitude_[j];
      out.position_rad[j] = center_[j] + a * f.w * s;
      out.velocity_rad_s[j] = a * (f.dw * s + f.w * ds);
      out.acceleration_rad_s2[j] = a * (f.ddw * s + 2.0 * f.dw * ds + f.w * dds);
    }
  }

 protected:
  // Unit-amplitude shape of joint j at t and its derivatives.
  virtual void shape(int j, double t, double& s, double& ds, double& dds) const = 0;

 private:
  std::vector<double> center_, amplitude_;
  double duration_, ramp_;
};

class Multisine final : public FadedSignal {
 public:
  explicit Multisine(const MultisineSpec& spec)
      : FadedSignal(spec.center_rad, spec.amplitude_rad, spec.duration_s, spec.ramp_s),
        frequencies_(spec.frequencies_hz) {
    const size_t n = spec.center_rad.size(), k = frequencies_.size();
    phases_.resize(n * k);
    // Phases spread by the golden ratio: fixed, different per joint and per frequency, so the
    // joints are not excited in lockstep.
    for (size_t i = 0; i < n * k; ++i) {
      phases_[i] = kTwoPi * std::fmod(0.6180339887498949 * static_cast<double>(i + 1), 1.0);
    }
  }

 protected:
  void shape(int j, double t, double& s, double& ds, double& dds) const override {
    s = ds = dds = 0.0;
    const size_t k = frequencies_.size();
    for (size_t i = 0; i < k; ++i) {
      const double w = kTwoPi * frequencies_[i];
      const double arg = w * t + phases_[j * k + i];
      s += std::sin(arg);
      ds += w * std::cos(arg);
      dds -= w * w * std::sin(arg);
    }
    s /= static_cast<double>(k);
    ds /= static_cast<double>(k);
    dds /= static_cast<double>(k);
  }

 private:
  std::vector<double> frequencies_, phases_;
};

class Chirp final : public FadedSignal {
 public:
  explicit Chirp(const ChirpSpec& spec)
      : FadedSignal(spec.center_rad, spec.amplitude_rad, spec.duration_s, spec.ramp_s),
        f0_(spec.start_hz),
        rate_((spec.end_hz - spec.start_hz) / spec.duration_s) {}

 protected:
  void shape(int, double t, double& s, double& ds, double& dds) const override {
    const double phase = kTwoPi * (f0_ * t + 0.5 * rate_ * t * t);
    const double w = kTwoPi * (f0_ + rate_ * t);
    const double dw = kTwoPi * rate_;
    s = std::sin(phase);
    ds = w * std::cos(phase);
    dds = dw * std::cos(phase) - w * w * std::sin(phase);
  }

 private:
  double f0_, rate_;
};

class Steps final : public Trajectory {
 public:
  explicit Steps(const StepsSpec& spec) : spec_(spec) {}
  int dof() const override { return static_cast<int>(spec_.center_rad.size()); }
  double duration_s() const override { return spec_.duration_s; }
  void sample(double t, TrajectorySample& out) const override {
    const int n = dof();
    out.position_rad.resize(n);
    out.velocity_rad_s.setZero(n);
    out.acceleration_rad_s2.setZero(n);
    t = std::clamp(t, 0.0, spec_.duration_s);
    const long k = static_cast<long>(std::floor(t / spec_.hold_s));
    const double sign = k == 0 ? 0.0 : (k % 2 == 1 ? 1.0 : -1.0);
    for (int j = 0; j < n; ++j) {
      out.position_rad[j] = spec_.center_rad[j] + sign * spec_.amplitude_rad[j];
    }
  }

 private:
  StepsSpec spec_;
};

class Quintic final : public Trajectory {
 public:
  explicit Quintic(const QuinticSpec& spec) : spec_(spec) {}
  int dof() const override { return static_cast<int>(spec_.waypoints_rad.front().size()); }
  double duration_s() const override {
    return spec_.segment_s * static_cast<double>(spec_.waypoints_rad.size() - 1);
  }
  void sample(double t, TrajectorySample& out) const override {
    const int n = dof();
    out.position_rad.resize(n);
    out.velocity_rad_s.resize(n);
    out.acceleration_rad_s2.resize(n);
    t = std::clamp(t, 0.0, duration_s());
    const size_t last = spec_.waypoints_rad.size() - 2;
    const size_t seg = std::min(last, static_cast<size_t>(std::floor(t / spec_.segment_s)));
    const double T = spec_.segment_s;
    const double x = std::clamp((t - static_cast<double>(seg) * T) / T, 0.0, 1.0);
    const double s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    const double ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / T;
    const double dds = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (T * T);
    for (int j = 0; j < n; ++j) {
      const double a = spec_.waypoints_rad[seg][j], d = spec_.waypoints_rad[seg + 1][j] - a;
      out.position_rad[j] = a + d * s;
      out.velocity_rad_s[j] = d * ds;
      out.acceleration_rad_s2[j] = d * dds;
    }
  }

 private:
  QuinticSpec spec_;
};

// Natural cubic spline through (t_i, y_i) per joint.
class SplineTrajectory final : public Trajectory {
 public:
  SplineTrajectory(std::vector<double> t, std::vector<std::vector<double>> y)
      : t_(std::move(t)), y_(std::move(y)) {
    const size_t m = t_.size();
    m_.assign(y_.size(), std::vector<double>(m, 0.0));
    // Second derivatives by the tridiagonal system of the natural spline (Thomas algorithm).
    for (size_t j = 0; j < y_.size(); ++j) {
      if (m < 3) continue;
      std::vector<double> c(m, 0.0), d(m, 0.0);
      for (size_t i = 1; i + 1 < m; ++i) {
        const double h0 = t_[i] - t_[i - 1], h1 = t_[i + 1] - t_[i];
        const double rhs = 6.0 * ((y_[j][i + 1] - y_[j][i]) / h1 - (y_[j][i] - y_[j][i - 1]) / h0);
        const double diag = 2.0 * (h0 + h1) - h0 * c[i - 1];
        c[i] = h1 / diag;
        d[i] = (rhs - h0 * d[i - 1]) / diag;
      }
      for (size_t i = m - 2; i >= 1; --i) {
        m_[j][i] = d[i] - c[i] * m_[j][i + 1];
      }
    }
  }
  int dof() const override { return static_cast<int>(y_.size()); }
  double duration_s() const override { return t_.back() - t_.front(); }
  void sample(double t, TrajectorySample& out) const override {
    const int n = dof();
    out.position_rad.resize(n);
    out.velocity_rad_s.resize(n);
    out.acceleration_rad_s2.resize(n);
    const double tt = t + t_.front();
    if (!(tt > t_.front() && tt < t_.back())) {  // outside, or NaN: an end, never past it
      const size_t i = tt <= t_.front() ? 0 : t_.size() - 1;
      for (int j = 0; j < n; ++j) out.position_rad[j] = y_[j][i];
      out.velocity_rad_s.setZero();
      out.acceleration_rad_s2.setZero();
      return;
    }
    const size_t i =
        static_cast<size_t>(std::upper_bound(t_.begin(), t_.end(), tt) - t_.begin() - 1);
    const double h = t_[i + 1] - t_[i];
    const double a = (t_[i + 1] - tt) / h, b = (tt - t_[i]) / h;
    for (int j = 0; j < n; ++j) {
      const double y0 = y_[j][i], y1 = y_[j][i + 1], m0 = m_[j][i], m1 = m_[j][i + 1];
      out.position_rad[j] =
          a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
      out.velocity_rad_s[j] =
          (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
      out.acceleration_rad_s2[j] = a * m0 + b * m1;
    }
  }

 private:
  std::vector<double> t_;
  std::vector<std::vector<double>> y_, m_;
};

}  // namespace

std::string excitation_frequency_error(double f_hz, bool zero_allowed) {
  const bool ok = (zero_allowed ? f_hz >= 0.0 : f_hz > 0.0) && f_hz <= kMaxExcitationHz;
  if (ok) return "";
  return fmt::format("{:.6g} Hz, expected 0 {} f <= {} Hz", f_hz, zero_allowed ? "<=" : "<",
                     kMaxExcitationHz);
}

std::unique_ptr<Trajectory> make_multisine(const MultisineSpec& spec) {
  check_joint_vectors(spec.center_rad, spec.amplitude_rad, "multisine");
  check_duration(spec.duration_s, spec.ramp_s, "multisine");
  if (spec.frequencies_hz.empty()) throw std::invalid_argument("multisine: no frequency");
  for (const double f : spec.frequencies_hz) {
    if (const std::string e = excitation_frequency_error(f); !e.empty()) {
      throw std::invalid_argument("multisine: frequency " + e);
    }
  }
  return std::make_unique<Multisine>(spec);
}

std::unique_ptr<Trajectory> make_chirp(const ChirpSpec& spec) {
  check_joint_vectors(spec.center_rad, spec.amplitude_rad, "chirp");
  check_duration(spec.duration_s, spec.ramp_s, "chirp");
  if (const std::string e = excitation_frequency_error(spec.start_hz, true); !e.empty()) {
    throw std::invalid_argument("chirp: start " + e);
  }
  if (const std::string e = excitation_frequency_error(spec.end_hz); !e.empty()) {
    throw std::invalid_argument("chirp: end " + e);
  }
  return std::make_unique<Chirp>(spec);
}

std::unique_ptr<Trajectory> make_steps(const StepsSpec& spec) {
  check_joint_vectors(spec.center_rad, spec.amplitude_rad, "steps");
  check_duration(spec.duration_s, 0.0, "steps");
  if (!(spec.hold_s > 0.0 && std::isfinite(spec.hold_s))) {
    throw std::invalid_argument(fmt::format("steps: hold_s = {}, expected > 0", spec.hold_s));
  }
  return std::make_unique<Steps>(spec);
}

std::unique_ptr<Trajectory> make_quintic(const QuinticSpec& spec) {
  if (spec.waypoints_rad.size() < 2) throw std::invalid_argument("quintic: needs >= 2 waypoints");
  const size_t n = spec.waypoints_rad.front().size();
  if (n == 0 || n > static_cast<size_t>(kMaxJoints)) {
    throw std::invalid_argument("quintic: waypoints need 1..12 joints");
  }
  for (size_t k = 0; k < spec.waypoints_rad.size(); ++k) {
    if (spec.waypoints_rad[k].size() != n) {
      throw std::invalid_argument(fmt::format("quintic: waypoint {} has {} joints, expected {}", k,
                                              spec.waypoints_rad[k].size(), n));
    }
    for (const double v : spec.waypoints_rad[k]) {
      if (!std::isfinite(v)) throw std::invalid_argument("quintic: waypoint not finite");
    }
  }
  if (!(spec.segment_s > 0.0 && std::isfinite(spec.segment_s))) {
    throw std::invalid_argument(
        fmt::format("quintic: segment_s = {}, expected > 0", spec.segment_s));
  }
  return std::make_unique<Quintic>(spec);
}

std::unique_ptr<Trajectory> make_sampled_trajectory(
    const std::vector<double>& time_s, const std::vector<std::vector<double>>& position_rad) {
  if (time_s.size() < 2) throw std::invalid_argument("time_s: needs at least two samples");
  if (position_rad.empty() || position_rad.size() > static_cast<size_t>(kMaxJoints)) {
    throw std::invalid_argument(
        fmt::format("position_rad: {} joints, expected 1..{}", position_rad.size(), kMaxJoints));
  }
  for (size_t k = 0; k < time_s.size(); ++k) {
    if (!std::isfinite(time_s[k])) {
      throw std::invalid_argument(fmt::format("time_s[{}]: not a finite number", k));
    }
    if (k > 0 && !(time_s[k] - time_s[k - 1] >= kMinTrajectoryStepS)) {
      throw std::invalid_argument(
          fmt::format("time_s[{}] = {:.9g} s: expected at least {} s after the previous sample", k,
                      time_s[k], kMinTrajectoryStepS));
    }
    if (time_s[k] - time_s.front() > kMaxTrajectoryDurationS) {
      throw std::invalid_argument(
          fmt::format("time_s[{}] = {:.6g} s: the path lasts more than {} s", k, time_s[k],
                      kMaxTrajectoryDurationS));
    }
  }
  for (size_t j = 0; j < position_rad.size(); ++j) {
    if (position_rad[j].size() != time_s.size()) {
      throw std::invalid_argument(fmt::format("position_rad: joint {} has {} samples, time_s {}", j,
                                              position_rad[j].size(), time_s.size()));
    }
    for (size_t k = 0; k < time_s.size(); ++k) {
      if (!std::isfinite(position_rad[j][k])) {
        throw std::invalid_argument(fmt::format("position_rad[{}, {}]: not a finite number", k, j));
      }
    }
  }
  return std::make_unique<SplineTrajectory>(time_s, position_rad);
}

void check_excitation_extent(double duration_s, double amplitude_rad,
                             const std::function<std::string(const std::string& field)>& name) {
  if (!(duration_s > 0.0 && duration_s <= 3600.0)) {
    throw InputError(name("duration_s"), "",
                     fmt::format("{} s, expected 0 < duration <= 3600 s", duration_s));
  }
  if (!(amplitude_rad >= 0.0 && amplitude_rad <= 3.2)) {
    throw InputError(name("amplitude_rad"), "",
                     fmt::format("{} rad, expected 0..3.2 rad", amplitude_rad));
  }
}

std::unique_ptr<Trajectory> make_checked_excitation(
    const ExcitationOptions& o, const ArmModel& arm, const std::vector<double>& center_rad,
    const std::function<std::string(const std::string& field)>& name) {
  check_excitation_extent(o.duration_s, o.amplitude_rad, name);
  if (!is_excitation_kind(o.kind)) {
    throw InputError(name("kind"), "",
                     "'" + o.kind + "', expected multisine, chirp, steps or quintic");
  }
  for (const double f : o.frequencies_hz) {
    if (const std::string e = excitation_frequency_error(f); !e.empty())
      throw InputError(name("frequencies_hz"), "", e);
  }
  if (const std::string e = excitation_frequency_error(o.chirp_start_hz, true); !e.empty())
    throw InputError(name("chirp_start_hz"), "", e);
  if (const std::string e = excitation_frequency_error(o.chirp_end_hz); !e.empty())
    throw InputError(name("chirp_end_hz"), "", e);
  ExcitationSpec spec{o.kind,           center_rad,     {},       o.frequencies_hz,
                      o.chirp_start_hz, o.chirp_end_hz, o.hold_s, o.duration_s};
  try {
    spec.amplitude_rad = excitation_amplitudes(arm, o.amplitude_rad, o.move_joints);
  } catch (const std::invalid_argument& e) {
    throw InputError(name("move_joints"), "", e.what());
  }
  if (o.kind == "quintic" && !(o.hold_s > 0.0 && std::isfinite(o.hold_s)))
    throw InputError(name("hold_s"), "", fmt::format("{} s, expected > 0", o.hold_s));
  try {
    return make_excitation(spec);
  } catch (const std::invalid_argument& e) {
    throw InputError(name("kind"), "", e.what());
  }
}

std::unique_ptr<Trajectory> load_csv_trajectory(const std::string& path,
                                                const std::vector<std::string>& joint_names) {
  const CsvTable table = read_csv_file(path);
  const int t_col = table.column_index("t");
  if (t_col < 0) throw InputError(path, table.header_line, "t", "missing time column 't' [s]");
  std::vector<int> cols;
  for (const std::string& j : joint_names) {
    int c = table.column_index("q_cmd." + j);
    if (c < 0) c = table.column_index("q_d." + j);
    if (c < 0) c = table.column_index(j);
    if (c < 0) {
      throw InputError(
          path, table.header_line, "q_cmd." + j,
          "missing column for joint '" + j + "' (q_cmd.<joint>, q_d.<joint> or <joint>)");
    }
    cols.push_back(c);
  }
  if (table.rows.size() < 2) throw InputError(path, "", "needs at least two rows");
  std::vector<double> t;
  std::vector<std::vector<double>> y(cols.size());
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const double tr = table.rows[r][t_col];
    if (!t.empty() && !(tr > t.back())) {
      throw InputError(path, table.row_lines[r], "t",
                       fmt::format("t = {} s does not increase (previous row {} s)", tr, t.back()));
    }
    // The spline between rows closer than a microsecond swings far beyond its points, and a
    // path longer than an hour is more than any command runs (--duration <= 3600 s).
    if (!t.empty() && tr - t.back() < kMinTrajectoryStepS) {
      throw InputError(path, table.row_lines[r], "t",
                       fmt::format("t = {:.9g} s is {:.3g} s after the previous row, expected at "
                                   "least {} s between rows",
                                   tr, tr - t.back(), kMinTrajectoryStepS));
    }
    if (!t.empty() && tr - t.front() > kMaxTrajectoryDurationS) {
      throw InputError(path, table.row_lines[r], "t",
                       fmt::format("t = {:.6g} s: the path lasts more than {} s from its first "
                                   "row (t = {:.6g} s)",
                                   tr, kMaxTrajectoryDurationS, t.front()));
    }
    t.push_back(tr);
    for (size_t j = 0; j < cols.size(); ++j) y[j].push_back(table.rows[r][cols[j]]);
  }
  return std::make_unique<SplineTrajectory>(std::move(t), std::move(y));
}

}  // namespace smc::plant
