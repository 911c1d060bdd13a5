// The plant and the closed loop: the paper's simulation scenario.
#include <gtest/gtest.h>

#include "test_util.hpp"
#include "tturt/controller.hpp"
#include "tturt/plant.hpp"
#include "tturt/simulator.hpp"
#include "bare_rk4.hpp"

namespace tturt {
namespace {

using test::AllNear;
using test::PaperSetpoint;
using test::PaperStart;
using test::V6;

SimulationLog RunPaperScenario(ControlLaw law, double tilt_duration) {
  PlantParams plant;
  plant.servo.tilt_duration = tilt_duration;
  ControllerParams params;
  params.law = law;
  params.tilt_duration = tilt_duration;
  const SwitchingController controller(params, plant.vehicle);
  SimulationParams sim;  // 60 s, RK4 step 1 ms, 100 Hz control
  sim.record_every = 10;
  return Simulate(plant, controller, PaperStart(), PaperSetpoint(), sim);
}

TEST(Plant, UnforcedMotionLosesEnergyToDamping) {
  const Plant plant(PlantParams{});
  PlantState s;
  s.nu = V6(0.5, -0.2, 0.3, 0.4, -0.3, 0.6);
  double energy = KineticEnergy(plant.params().vehicle, s.nu);
  for (int k = 0; k < 2000; ++k) {
    plant.Step(s, Vector4::Zero(), k * 1e-3, 1e-3);
    const double e = KineticEnergy(plant.params().vehicle, s.nu);
    ASSERT_LT(e, energy) << "step " << k;
    energy = e;
  }
  EXPECT_TRUE(Plant::Healthy(s));
  PlantState tipped;
  tipped.eta(kPitch) = 86 * kDegree;
  EXPECT_FALSE(Plant::Healthy(tipped));
}

TEST(Plant, MatchesTheScalarReferenceLoop) {
  // BareRk4 is the same model written as plain scalar code: B f at rest horizontal.
  const PlantParams params;
  const Plant plant(params);
  const Vector4 f(20.0, -5.0, 10.0, 3.0);
  const Vector6 tau = ThrustMatrix(0.0, params.vehicle.width, params.vehicle.length) * f;
  PlantState s;
  s.eta = V6(0.1, 0.2, 0.3, 0.1, -0.2, 0.3);
  BareState bare{s.eta, s.nu};
  plant.Advance(s, f, 0, 3000, 1e-3);
  bare = BareRk4(bare, tau, 1e-3, 3000);
  EXPECT_TRUE(AllNear(s.eta, bare.eta, 1e-12));
  EXPECT_TRUE(AllNear(s.nu, bare.nu, 1e-12));
  EXPECT_GT((s.eta - V6(0.1, 0.2, 0.3, 0.1, -0.2, 0.3)).norm(), 0.1);  // it did move
}

TEST(ClosedLoop, PdSmcConvergesFromThePapersStart) {
  const SimulationLog log = RunPaperScenario(ControlLaw::kPDSMC, 0.6);
  EXPECT_EQ(log.diverged_tick, -1);
  EXPECT_TRUE(log.metrics.converged);
  EXPECT_LT(log.metrics.final_max_dimless, 0.05);
  EXPECT_GT(log.metrics.switches, 2);  // it had to switch back and forth to get there
  // Every dimensionless error starts at 3 (0.3 m, 30 deg) and ends near the set point.
  ASSERT_GT(log.t.size(), 1);
  EXPECT_TRUE(AllNear(log.dimless.row(0).transpose(), Vector6::Constant(3.0), 1e-12));
  EXPECT_TRUE(AllNear(log.eta.bottomRows<1>().transpose(), PaperSetpoint(), 0.01));
  EXPECT_EQ(log.t.size(), 600);  // 6000 ticks, every 10th recorded
}

TEST(ClosedLoop, PdSmcHasTheLowerErrorNormThanPd) {
  // The paper's claim (Fig 9): PD-SMC's mean dimensionless error norm is below PD's.
  const SimulationLog pd = RunPaperScenario(ControlLaw::kPD, 0.6);
  const SimulationLog smc = RunPaperScenario(ControlLaw::kPDSMC, 0.6);
  ASSERT_TRUE(pd.metrics.converged);
  ASSERT_TRUE(smc.metrics.converged);
  EXPECT_LT(smc.metrics.mean_error_norm, 0.8 * pd.metrics.mean_error_norm)
      << "PD-SMC " << smc.metrics.mean_error_norm << ", PD " << pd.metrics.mean_error_norm;
}

TEST(ClosedLoop, BadTimingIsRefused) {
  PlantParams plant;
  const SwitchingController controller(ControllerParams{}, plant.vehicle);
  SimulationParams sim;
  sim.step = 0.003;  // does not divide the 10 ms control period
  EXPECT_THROW(Simulate(plant, controller, PaperStart(), PaperSetpoint(), sim), std::invalid_argument);
  sim = SimulationParams{};
  Vector6 bad = PaperStart();
  bad(kX) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Simulate(plant, controller, bad, PaperSetpoint(), sim), std::invalid_argument);
}

TEST(Metrics, ConvergenceWindowAndMeanNorm) {
  MetricsAccumulator m(10.0, 5.0, 1.0);  // window: t >= 5
  m.Add(0.0, Vector6::Constant(3.0));   // outside the window: only the mean sees it
  m.Add(5.0, V6(0.5, 0, 0, 0, 0, 0));
  m.Add(10.0, V6(0, 0, 0, 0, 0.2, 0));
  const SimulationMetrics r = m.Finish(4, -1);
  EXPECT_TRUE(r.converged);
  EXPECT_DOUBLE_EQ(r.final_max_dimless, 0.2);
  EXPECT_NEAR(r.mean_error_norm, (std::sqrt(54.0) + 0.5 + 0.2) / 3.0, 1e-12);
  EXPECT_EQ(r.switches, 4);
  MetricsAccumulator late(10.0, 5.0, 1.0);
  late.Add(10.0, V6(0, 0, 1.0, 0, 0, 0));  // not below 1
  EXPECT_FALSE(late.Finish(0, -1).converged);
  EXPECT_FALSE(m.Finish(4, 3).converged);  // diverged
}

}  // namespace
}  // namespace tturt
