// Trajectories: velocities and accelerations are the derivatives of the positions (central
// differences), fades start and end at rest, CSV splines interpolate their knots, bad files are
// refused with file, line and column.
#include "smc/plant/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "smc/common/error.h"

namespace smc::plant {
namespace {

void expect_consistent_derivatives(const Trajectory& traj) {
  const double h = 1e-5;
  TrajectorySample a, b, c;
  for (double t = 0.013; t < traj.duration_s(); t += 0.0731) {
    traj.sample(t - h, a);
    traj.sample(t, b);
    traj.sample(t + h, c);
    for (int j = 0; j < traj.dof(); ++j) {
      const double v = (c.position_rad[j] - a.position_rad[j]) / (2 * h);
      const double acc = (c.velocity_rad_s[j] - a.velocity_rad_s[j]) / (2 * h);
      EXPECT_NEAR(b.velocity_rad_s[j], v, 1e-5 * std::max(1.0, std::abs(v))) << "t " << t;
      EXPECT_NEAR(b.acceleration_rad_s2[j], acc, 1e-4 * std::max(1.0, std::abs(acc))) << "t " << t;
    }
  }
}

TEST(Trajectory, MultisineDerivativesAndRestAtTheEnds) {
  const auto traj = make_multisine({{0.1, -0.2}, {0.3, 0.5}, {0.3, 0.9, 1.7}, 6.0, 0.5});
  expect_consistent_derivatives(*traj);
  TrajectorySample s;
  for (const double t : {0.0, 6.0}) {
    traj->sample(t, s);
    EXPECT_NEAR(s.position_rad[0], 0.1, 1e-12);
    EXPECT_NEAR(s.velocity_rad_s[1], 0.0, 1e-12);
    EXPECT_NEAR(s.acceleration_rad_s2[1], 0.0, 1e-12);
  }
  JointVectord lo, hi;
  traj->bounds(0.001, lo, hi);
  EXPECT_LE(hi[1], -0.2 + 0.5 + 1e-12);
  EXPECT_GT(hi[1], -0.2 + 0.1);
}

TEST(Trajectory, ChirpDerivatives) {
  expect_consistent_derivatives(*make_chirp({{0.0}, {0.4}, 0.2, 3.0, 5.0, 0.4}));
}

TEST(Trajectory, QuinticPassesWaypointsAtRest) {
  const auto traj = make_quintic({{{0.0, 1.0}, {0.5, 0.0}, {-0.2, 0.3}}, 0.8});
  EXPECT_NEAR(traj->duration_s(), 1.6, 1e-12);
  expect_consistent_derivatives(*traj);
  TrajectorySample s;
  traj->sample(0.8, s);
  EXPECT_NEAR(s.position_rad[0], 0.5, 1e-12);
  EXPECT_NEAR(s.velocity_rad_s[1], 0.0, 1e-12);
  EXPECT_NEAR(s.acceleration_rad_s2[1], 0.0, 1e-9);
  traj->sample(1.6, s);
  EXPECT_NEAR(s.position_rad[1], 0.3, 1e-12);
  EXPECT_THROW(make_quintic({{{0.0}}, 1.0}), std::invalid_argument);
  EXPECT_THROW(make_quintic({{{0.0}, {1.0, 2.0}}, 1.0}), std::invalid_argument);
}

TEST(Trajectory, StepsAlternate) {
  const auto traj = make_steps({{1.0}, {0.25}, 0.5, 3.0});
  TrajectorySample s;
  traj->sample(0.2, s);
  EXPECT_DOUBLE_EQ(s.position_rad[0], 1.0);
  traj->sample(0.7, s);
  EXPECT_DOUBLE_EQ(s.position_rad[0], 1.25);
  traj->sample(1.2, s);
  EXPECT_DOUBLE_EQ(s.position_rad[0], 0.75);
}

TEST(Trajectory, InvalidSpecsAreRefused) {
  EXPECT_THROW(make_multisine({{0.0}, {0.1, 0.2}, {1.0}, 5.0, 0.5}), std::invalid_argument);
  EXPECT_THROW(make_multisine({{0.0}, {0.1}, {}, 5.0, 0.5}), std::invalid_argument);
  EXPECT_THROW(make_multisine({{0.0}, {0.1}, {-1.0}, 5.0, 0.5}), std::invalid_argument);
  EXPECT_THROW(make_chirp({{0.0}, {0.1}, 0.1, 1.0, 1.0, 0.8}), std::invalid_argument);
  EXPECT_THROW(make_steps({{0.0}, {0.1}, 0.0, 1.0}), std::invalid_argument);
}

class CsvTrajectory : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) {
    const auto path = std::filesystem::temp_directory_path() / name;
    std::ofstream(path) << text;
    paths_.push_back(path);
    return path.string();
  }
  void TearDown() override {
    for (const auto& p : paths_) std::filesystem::remove(p);
  }
  std::vector<std::filesystem::path> paths_;
};

TEST_F(CsvTrajectory, SplineInterpolatesKnotsSmoothly) {
  std::string text = "# made by a test\nt,q_cmd.a,b\n";
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.05 * k;
    text += std::to_string(t) + "," + std::to_string(std::sin(2 * t)) + "," +
            std::to_string(0.5 * t * t) + "\n";
  }
  const auto traj = load_csv_trajectory(write("smc_traj_ok.csv", text), {"a", "b"});
  EXPECT_EQ(traj->dof(), 2);
  EXPECT_NEAR(traj->duration_s(), 2.0, 1e-9);
  TrajectorySample s;
  traj->sample(1.0, s);
  EXPECT_NEAR(s.position_rad[0], std::sin(2.0), 1e-5);
  EXPECT_NEAR(s.velocity_rad_s[0], 2 * std::cos(2.0), 1e-2);
  EXPECT_NEAR(s.velocity_rad_s[1], 1.0, 1e-2);
  expect_consistent_derivatives(*traj);
}

TEST_F(CsvTrajectory, BadFilesNameFileLineAndColumn) {
  auto message = [&](const std::string& name, const std::string& text) -> std::string {
    try {
      load_csv_trajectory(write(name, text), {"a"});
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(
      message("smc_t1.csv", "time,a\n0,1\n1,2\n").find("smc_t1.csv:1: t: missing time column"),
      std::string::npos);
  EXPECT_NE(message("smc_t2.csv", "t,b\n0,1\n1,2\n").find("missing column for joint 'a'"),
            std::string::npos);
  EXPECT_NE(
      message("smc_t3.csv", "t,a\n0,1\n0,2\n").find("smc_t3.csv:3: t: t = 0 s does not increase"),
      std::string::npos);
  EXPECT_NE(message("smc_t4.csv", "t,a\n0,1\n1,x\n").find("smc_t4.csv:3: a: 'x' is not a number"),
            std::string::npos);
  EXPECT_NE(message("smc_t5.csv", "t,a\n0,1\n").find("at least two rows"), std::string::npos);
  EXPECT_THROW(load_csv_trajectory("/nonexistent/traj.csv", {"a"}), InputError);
}

// Samples given in memory: the spline passes its knots, its derivatives are consistent, and
// bad samples are refused naming their index.
TEST(Trajectory, SampledInMemory) {
  const std::vector<double> t{1.0, 1.5, 2.0, 3.0};
  const std::vector<std::vector<double>> q{{0.0, 0.2, -0.1, 0.3}, {1.0, 1.0, 1.0, 1.0}};
  const auto traj = make_sampled_trajectory(t, q);
  EXPECT_EQ(traj->dof(), 2);
  EXPECT_DOUBLE_EQ(traj->duration_s(), 2.0);
  TrajectorySample s;
  for (size_t k = 0; k < t.size(); ++k) {
    traj->sample(t[k] - t[0], s);
    EXPECT_NEAR(s.position_rad[0], q[0][k], 1e-12);
    EXPECT_NEAR(s.position_rad[1], 1.0, 1e-12);
  }
  expect_consistent_derivatives(*traj);
  traj->sample(NAN, s);  // a NaN time gives an end, never a read past it
  EXPECT_DOUBLE_EQ(s.position_rad[0], q[0].back());
  EXPECT_EQ(s.velocity_rad_s[0], 0.0);
  EXPECT_THROW(make_sampled_trajectory({0.0, 0.1, 0.1}, {{0.0, 0.0, 0.0}}), std::invalid_argument);
  try {
    make_sampled_trajectory({0.0, 0.1, 0.2}, {{0.0, NAN, 0.0}});
    ADD_FAILURE() << "a NaN sample was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("position_rad[1, 0]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_sampled_trajectory({0.0, 0.1}, {{0.0}}), std::invalid_argument);
}

}  // namespace
}  // namespace smc::plant
