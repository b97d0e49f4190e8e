// Drives an arm with references a program computes while it runs: a deploy::ReferenceStream
// fed every period, on the deployment runtime (the same code that drives real servos). Here
// the servos are a virtual bus in lockstep (dxl::SimulatedLine), so the example runs without
// hardware and gives the same numbers every time; on a real arm, open the port instead
// (leave the transport out) and push from any thread.
//   stream_reference GAINS.yaml [ROBOT]
#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>

#include "smc/control/gains_file.h"
#include "smc/deploy/reference_stream.h"
#include "smc/deploy/runtime.h"
#include "smc/dxl/simulated_line.h"
#include "smc/dxl/virtual_bus.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s GAINS.yaml [ROBOT]\n", argv[0]);
    return 2;
  }
  try {
    const smc::control::GainFile gains = smc::control::load_gain_file(argv[1]);
    const std::string robot_name =
        argc > 2 ? argv[2]
                 : (gains.provenance.count("robot") ? gains.provenance.at("robot") : "cool3");
    const smc::plant::RobotDescription robot = smc::plant::load_robot(robot_name);
    const int n = robot.arm.dof();

    // The servos: a virtual bus whose arm has no bus latency of its own (the line is).
    smc::plant::PlantOptions plant_options;
    plant_options.bus_latency_s = 0.0;
    const smc::plant::PlantModel model(robot, plant_options);
    smc::dxl::VirtualBus bus(model, {});
    smc::dxl::SimulatedLine line(bus, 1000000);

    // The reference: home, then each joint swinging 0.3 rad at 0.5 Hz, computed as we go.
    smc::plant::JointVectord home(n);
    for (int j = 0; j < n; ++j) home[j] = robot.home_rad[static_cast<size_t>(j)];
    auto stream = std::make_shared<smc::deploy::ReferenceStream>(robot.arm, home, 4.0);
    smc::deploy::DeployOptions options;
    options.port = "lockstep";
    options.trajectory = stream;
    smc::deploy::Runtime runtime(gains, robot, options, &line);
    runtime.start();
    const double t0 = line.now_s() + 2.0;  // the runtime's move to the start takes 2 s
    smc::plant::TrajectorySample ref;
    ref.position_rad = home;
    ref.velocity_rad_s = ref.acceleration_rad_s2 = smc::plant::JointVectord::Zero(n);
    const std::atomic<bool> stop{false};
    const double w = 2.0 * std::numbers::pi * 0.5;
    do {
      const double t = std::max(0.0, line.now_s() - t0);
      const double ramp = std::min(1.0, t);  // fade in over the first second
      for (int j = 0; j < n; ++j) {
        ref.position_rad[j] = home[j] + ramp * 0.3 * std::sin(w * t);
        ref.velocity_rad_s[j] = ramp * 0.3 * w * std::cos(w * t);
        ref.acceleration_rad_s2[j] = -ramp * 0.3 * w * w * std::sin(w * t);
      }
      stream->push(ref);
    } while (runtime.step(stop));
    const smc::deploy::DeploySummary s = runtime.finish();
    std::printf("stream_reference: %s, %ld references pushed, %d periods, RMS error %.6f mrad\n",
                s.stop_message.c_str(), stream->pushed(), s.periods, 1e3 * s.rms_error_rad);
    return s.completed ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stream_reference: %s\n", e.what());
    return 1;
  }
}
