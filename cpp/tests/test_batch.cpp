// The batched engine: every lane is Simulate's run to the bit, whatever the lane width,
// the plant's kind or the order of the runs; bad input is refused before any run.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "test_util.hpp"
#include "tturt/batch.hpp"

namespace tturt {
namespace {

using test::PaperSetpoint;
using test::PaperStart;
using test::V6;

// One case of the mix: its plant, controller and simulation.
struct Case {
  PlantParams plant;
  ControllerParams controller;
  SimulationParams sim;
  Vector6 eta0, eta_d;
};

// Cases of every plant kind (lag or not, CG offset or not, current constant, varying
// or none), with failures, the paper's restriction, noise, tilt control and continuous
// tilt, on random starts (seeded).
std::vector<Case> Mix(int n) {
  std::vector<Case> cases;
  for (int i = 0; i < n; ++i) {
    Case c;
    const double tilt = i % 3 == 0 ? 0.6 : (i % 3 == 1 ? 1.5 : 3.0);
    c.plant.servo.tilt_duration = c.controller.tilt_duration = tilt;
    c.sim.t_end = 6.0;
    c.sim.record_every = 1;
    c.eta0 = PaperStart() + 0.05 * V6(i % 5, -(i % 3), i % 2, 0.1 * (i % 4), -0.05 * (i % 3), 0.2 * (i % 7));
    c.eta_d = PaperSetpoint();
    if (i % 2) c.plant.thrusters.time_constant = 0.1;
    if (i % 4 >= 2) c.plant.vehicle.cg_offset = Vector3(0.001, -0.001, 0.01);
    if (i % 8 >= 4) c.plant.disturbance.current_ned = Vector3(0.15, -0.1, 0.0);
    if (i % 16 >= 12) {
      c.plant.disturbance.variation.speed_std = 0.05;
      c.plant.disturbance.variation.direction_std = 0.3;
      c.plant.disturbance.variation.seed = static_cast<std::uint64_t>(i);
    }
    if (i % 5 == 1) c.plant.thrusters.failed[2] = true;
    if (i % 7 == 3) c.plant.restrict_xy_in_vertical = true;
    if (i % 3 == 2) c.plant.thrusters.max_thrust = 60.0;
    if (i % 6 == 5) {
      c.sim.noise.eta_std.setConstant(0.005);
      c.sim.noise.nu_std.setConstant(0.01);
      c.sim.noise.seed = static_cast<std::uint64_t>(i);
    }
    if (i % 9 == 4) c.controller.tilt_control = true;
    if (i % 11 == 6) {
      c.controller.tilt_control = true;
      c.controller.continuous_tilt = true;
    }
    cases.push_back(c);
  }
  return cases;
}

void ExpectSameLog(const SimulationLog& a, const SimulationLog& b, const std::string& what) {
  EXPECT_EQ(a.eta, b.eta) << what;
  EXPECT_EQ(a.nu, b.nu) << what;
  EXPECT_EQ(a.thrust, b.thrust) << what;
  EXPECT_EQ(a.alpha, b.alpha) << what;
  EXPECT_EQ(a.configuration, b.configuration) << what;
  EXPECT_EQ(a.switches, b.switches) << what;
  EXPECT_EQ(a.diverged_tick, b.diverged_tick) << what;
  EXPECT_EQ(a.rk4_steps, b.rk4_steps) << what;
  EXPECT_EQ(a.metrics.converged, b.metrics.converged) << what;
  EXPECT_EQ(a.metrics.mean_error_norm, b.metrics.mean_error_norm) << what;
}

// The cases with their controllers, as a batch's runs (which point into it).
struct Batch {
  explicit Batch(std::vector<Case> mix) : cases(std::move(mix)) {
    controllers.reserve(cases.size());
    for (const Case& c : cases) {
      controllers.emplace_back(c.controller, c.plant.vehicle);
      runs.push_back(BatchRun{&c.plant, &controllers.back(), c.eta0, c.eta_d, &c.sim});
    }
  }
  std::vector<Case> cases;
  std::vector<SwitchingController> controllers;
  std::vector<BatchRun> runs;
};

TEST(Batch, EveryLaneIsSimulateToTheBit) {
  const Batch batch(Mix(48));
  const std::vector<BatchRun>& runs = batch.runs;
  std::vector<SimulationLog> expected;
  for (const BatchRun& r : runs) expected.push_back(Simulate(*r.plant, *r.controller, r.eta0, r.eta_d, *r.sim));
  int moved = 0;  // runs whose state left the start: the comparison is not of idle runs
  for (const SimulationLog& log : expected) moved += (log.eta.row(log.eta.rows() - 1) - log.eta.row(0)).norm() > 0.01;
  ASSERT_GT(moved, 40);
  for (const int lanes : {1, 2, 4, 8, 0}) {
    const std::vector<SimulationLog> logs = SimulateBatch(runs, lanes);
    ASSERT_EQ(logs.size(), runs.size());
    for (std::size_t i = 0; i < runs.size(); ++i)
      ExpectSameLog(expected[i], logs[i], "lanes " + std::to_string(lanes) + ", run " + std::to_string(i));
  }
}

TEST(Batch, RefusesBadLanesAndNamesTheBadRun) {
  Case c = Mix(1)[0];
  const SwitchingController controller(c.controller, c.plant.vehicle);
  std::vector<BatchRun> runs{BatchRun{&c.plant, &controller, c.eta0, c.eta_d, &c.sim}};
  for (const int lanes : {-1, 3, 16}) {
    try {
      SimulateBatch(runs, lanes);
      ADD_FAILURE() << "lanes " << lanes << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("lanes"), std::string::npos) << e.what();
    }
  }
  SimulationParams bad = c.sim;
  bad.t_end = 0.005;  // not a whole number of control periods
  runs.push_back(BatchRun{&c.plant, &controller, c.eta0, c.eta_d, &bad});
  try {
    SimulateBatch(runs, 4);
    ADD_FAILURE() << "a bad run accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("runs[1]: t_end", 0), 0u) << e.what();
  }
}

TEST(Batch, ProgressCountsRunsAndStopsTheBatch) {
  const Batch batch(Mix(6));
  const std::vector<BatchRun>& runs = batch.runs;
  std::vector<std::int64_t> told;
  SimulateBatch(runs, 4, [&](std::int64_t done, std::int64_t total) {
    EXPECT_EQ(total, 6);
    told.push_back(done);
    return true;
  });
  EXPECT_EQ(told, (std::vector<std::int64_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_THROW(SimulateBatch(runs, 4, [](std::int64_t done, std::int64_t) { return done < 2; }), SimulationCancelled);
}

}  // namespace
}  // namespace tturt
