// The plant and the closed loop: the paper's simulation scenario.
#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <vector>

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

// Plants of every kind StepTogether packs or hands on: CG offset, current, both, a
// failed thruster, a thrust limit; lagged and restricted ones are stepped one by one.
std::vector<PlantParams> TogetherPlants() {
  std::vector<PlantParams> plants(7);
  plants[1].vehicle.cg_offset = Vector3(0.001, -0.001, 0.01);
  plants[2].disturbance.current_ned = Vector3(0.2, -0.1, 0.05);
  plants[3].vehicle.cg_offset = Vector3(0.0, 0.0, 0.02);
  plants[3].disturbance.current_ned = Vector3(-0.1, 0.3, 0.0);
  plants[3].thrusters.failed[1] = true;
  plants[3].thrusters.max_thrust = 15.0;
  plants[4].thrusters.time_constant = 0.15;
  plants[5].restrict_xy_in_vertical = true;
  plants[6].servo.tilt_duration = 0.0;
  for (std::size_t i = 0; i < plants.size(); ++i)
    if (i != 6) plants[i].servo.tilt_duration = 0.6;
  return plants;
}

TEST(Plant, StatesSteppedTogetherAreEachItsOwnStepToTheBit) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vector6 body_wrenches[] = {Vector6::Zero(), V6(1.0, -2.0, 0.5, -0.0, 0.1, 0.2)};  // -0.0: no shortcut
  int moving = 0, zero_thrust = 0;
  for (const PlantParams& params : TogetherPlants()) {
    const Plant plant(params);
    for (int n = 1; n <= Plant::kMaxTogether; ++n) {
      for (const Vector6& wrench : body_wrenches) {
        PlantState together[Plant::kMaxTogether], alone[Plant::kMaxTogether];
        PlantState* states[Plant::kMaxTogether];
        Vector4 f[Plant::kMaxTogether];
        double t[Plant::kMaxTogether];
        for (int l = 0; l < n; ++l) {
          PlantState& s = together[l];
          for (int i = 0; i < 6; ++i) s.eta(i) = 0.5 * u(rng), s.nu(i) = 0.3 * u(rng);
          f[l] = l % 3 == 2 ? Vector4::Zero() : Vector4(20 * u(rng), 20 * u(rng), 20 * u(rng), 20 * u(rng));
          t[l] = 0.05 * (l + 1);
          // Odd n: no lane goes vertical, so the restriction's plant packs them too.
          const bool vertical = l % 2 == 1 && n % 2 == 0;
          plant.CommandTilt(s, vertical ? ConfigurationAngle(Configuration::kVertical) : 0.3 * (l % 4), 0.0);
          moving += plant.TiltAngle(s, t[l]) != s.servo.alpha_end;
          zero_thrust += l % 3 == 2;
          alone[l] = s;
          states[l] = &together[l];
        }
        plant.StepTogether(states, f, t, n, 1e-3, wrench);
        for (int l = 0; l < n; ++l) {
          plant.Step(alone[l], f[l], t[l], 1e-3, wrench);
          ASSERT_EQ(together[l].eta, alone[l].eta) << "lane " << l << " of " << n;
          ASSERT_EQ(together[l].nu, alone[l].nu) << "lane " << l << " of " << n;
          ASSERT_EQ(together[l].thrust, alone[l].thrust) << "lane " << l << " of " << n;
        }
      }
    }
  }
  EXPECT_GT(moving, 50);  // servos moving and at rest, thrust and none, were both stepped
  EXPECT_GT(zero_thrust, 50);
  const Plant plant(PlantParams{});
  PlantState s;
  PlantState* states[] = {&s};
  const Vector4 f = Vector4::Zero();
  const double t = 0.0;
  EXPECT_THROW(plant.StepTogether(states, &f, &t, 0, 1e-3, Vector6::Zero()), std::invalid_argument);
  EXPECT_THROW(plant.StepTogether(states, &f, &t, Plant::kMaxTogether + 1, 1e-3, Vector6::Zero()),
               std::invalid_argument);
}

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
