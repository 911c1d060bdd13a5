// The control law, the switching rule and the switching controller's tick.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "tturt/controller.hpp"
#include "tturt/law.hpp"
#include "tturt/plant.hpp"
#include "tturt/policy.hpp"
#include "tturt/vehicle.hpp"

namespace tturt {
namespace {

using test::AllNear;
using test::V6;

// Dimensionless errors from hand-made ones: positions in references of 0.1 m, angles of 10 deg.
Vector6 D(double x, double y, double z, double roll, double pitch, double yaw) { return V6(x, y, z, roll, pitch, yaw); }

TEST(SwitchingRule, ThePapersRulePicksTheHalfWithTheLargerError) {
  EXPECT_EQ(PaperRule(D(2.0, 0, 1.0, 0, 0, 0)), Configuration::kHorizontal);
  EXPECT_EQ(PaperRule(D(0.5, 0, 1.0, 0, 0, 0)), Configuration::kVertical);
  EXPECT_EQ(PaperRule(D(0, 0, 0, 0, 0, 3.0)), Configuration::kHorizontal);  // yaw is horizontal
  EXPECT_EQ(PaperRule(D(0, 0, 0, 0, 3.0, 0)), Configuration::kVertical);    // pitch is vertical
  EXPECT_EQ(PaperRule(D(0, 0, 0, 3.0, 0, 2.9)), Configuration::kVertical);  // roll is vertical
  EXPECT_EQ(PaperRule(D(1.0, 0, 1.0, 0, 0, 0)), Configuration::kHorizontal);  // a tie: horizontal (H >= V)
  EXPECT_EQ(PaperRule(Vector6::Zero()), Configuration::kHorizontal);
  EXPECT_EQ(SwitchingController::WantedConfiguration(D(0, 0.2, 0.3, 0, 0, 0)), Configuration::kVertical);
}

TEST(SwitchingRule, TheDangerOverrideIsARollOrPitchRunningAwayOverOneTilt) {
  // Horizontal, x 4 references off; pitch 0.5 references off and growing at 2 per second.
  SwitchingContext c{Configuration::kHorizontal, D(4.0, 0, 0, 0, 0.5, 0), Vector6::Zero(), D(0, 0, 0, 0, 2.0, 0),
                     0.6, 1000, 0.01};
  PolicyParams p;
  p.kind = SwitchingPolicy::kRateGate;
  EXPECT_FALSE(InDanger(p, c));  // off at danger = 0
  p.danger = 1.5;
  EXPECT_TRUE(InDanger(p, c));  // 0.5 + 2 x 0.6 = 1.7
  p.danger = 1.9;
  EXPECT_FALSE(InDanger(p, c));
  c.dimless_growth(kPitch) = -2.0;  // coming back: no danger, whatever its size
  c.dimless(kPitch) = 5.0;
  p.danger = 1.0;
  EXPECT_FALSE(InDanger(p, c));
  c.dimless_growth = D(0, 0, 3.0, 0, 0, 0);  // z runs away: drift, not capsize
  c.dimless(kZ) = 5.0;
  EXPECT_FALSE(InDanger(p, c));
  c.configuration = Configuration::kVertical;  // roll and pitch are held there
  c.dimless_growth(kRoll) = 3.0;
  EXPECT_FALSE(InDanger(p, c));
}

TEST(SwitchingRule, OtherPoliciesHoldBackWhereThePapersWouldSwitch) {
  SwitchingContext c{Configuration::kHorizontal, D(1.0, 0, 1.2, 0, 0, 0), Vector6::Zero(), Vector6::Zero(), 0.6, 1000, 0.01};
  PolicyParams paper;
  EXPECT_TRUE(RuleWantsSwitch(paper, c));
  PolicyParams hysteresis;
  hysteresis.kind = SwitchingPolicy::kHysteresis;  // margin 0.5: leave only above 1.5
  EXPECT_FALSE(RuleWantsSwitch(hysteresis, c));
  c.dimless(kZ) = 1.6;
  EXPECT_TRUE(RuleWantsSwitch(hysteresis, c));
  // The deadband: a vertical error of 0.3 references is left alone whatever the rule says.
  c.dimless = D(0.1, 0, 0.3, 0, 0, 0);
  EXPECT_TRUE(RuleWantsSwitch(paper, c));
  EXPECT_FALSE(RuleWantsSwitch(hysteresis, c));
  // The rate gate: stay while a horizontal DOF would coast over a tenth of a reference in one tilt.
  PolicyParams gate;
  gate.kind = SwitchingPolicy::kRateGate;
  c.dimless = D(0.5, 0, 2.0, 0, 0, 0);
  c.dimless_rate = D(0.5, 0, 0, 0, 0, 0);  // 0.5 references/s x 0.6 s = 0.3 > 0.1
  EXPECT_FALSE(RuleWantsSwitch(gate, c));
  c.dimless_rate(kX) = 0.1;  // 0.06 <= 0.1
  EXPECT_TRUE(RuleWantsSwitch(gate, c));
}

TEST(Error, AnglesWrapTheShortWayRound) {
  const Vector6 e = SwitchingController::Error(V6(1, 2, 3, 0, 0, 179 * kDegree), V6(0, 0, 0, 0, 0, -179 * kDegree));
  EXPECT_TRUE(AllNear(e, V6(-1, -2, -3, 0, 0, 2 * kDegree), 1e-12));
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);  // (-pi, pi]
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);
  EXPECT_NEAR(WrapAngle(7 * kPi / 2), -kPi / 2, 1e-12);
}

TEST(Error, AngleWrapIsTheRemainderToTheBit) {
  // WrapAngle returns an angle within (-pi, pi] as it is, without std::remainder: the same
  // value to the bit (remainder is exact), at the ends of the range and around them too.
  const auto by_remainder = [](double a) {
    double w = std::remainder(a, 2.0 * kPi);
    return w <= -kPi ? w + 2.0 * kPi : w;
  };
  std::vector<double> angles = {0.0, -0.0, kPi, -kPi, 2 * kPi, -2 * kPi, 3 * kPi, 1e-300, -1e-300, 1e6, -1e6};
  for (double a : {kPi, -kPi, 2 * kPi, 3 * kPi})
    for (double toward : {-1e9, 1e9}) angles.push_back(std::nextafter(a, toward));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> any(-20.0, 20.0);
  for (int i = 0; i < 10000; ++i) angles.push_back(any(rng));
  for (double a : angles) {
    const double w = WrapAngle(a), r = by_remainder(a);
    EXPECT_EQ(std::memcmp(&w, &r, sizeof w), 0) << a;  // the sign of zero too
  }
  EXPECT_TRUE(std::isnan(WrapAngle(std::nan(""))));
}

TEST(Law, SwitchingFunctions) {
  for (double a : {0.5, 3.0, 15.0}) {
    EXPECT_EQ(SwitchingFunctionValue(SwitchingFunction::kSigmoid, 0.0, a), 0.0);
    for (double s : {0.01, 0.3, 2.0, 50.0}) {
      const double v = SwitchingFunctionValue(SwitchingFunction::kSigmoid, s, a);
      EXPECT_GT(v, 0.0);
      EXPECT_LE(v, 1.0);
      EXPECT_NEAR(SwitchingFunctionValue(SwitchingFunction::kSigmoid, -s, a), -v, 1e-15);
      EXPECT_NEAR(v, std::tanh(a * s / 2), 1e-12);  // 2 / (1 + e^-x) - 1 = tanh(x / 2)
    }
  }
  EXPECT_EQ(SwitchingFunctionValue(SwitchingFunction::kSign, 0.0, 1.0), 0.0);
  EXPECT_EQ(SwitchingFunctionValue(SwitchingFunction::kSign, -1e-300, 1.0), -1.0);
  EXPECT_EQ(SwitchingFunctionValue(SwitchingFunction::kSaturation, 0.05, 10.0), 0.5);
  EXPECT_EQ(SwitchingFunctionValue(SwitchingFunction::kSaturation, -3.0, 10.0), -1.0);
}

TEST(Law, PdIsRestoringAndDampingOnTheActiveDofsOnly) {
  LawParams pd;
  pd.law = ControlLaw::kPD;
  const Gains g = Gains::Table1();
  // Displaced +0.2 m in x from the set point (e = eta_d - eta = -0.2): pushed back, -x.
  const Vector6 e = V6(-0.2, 0, 0.1, 0, 0, 0);
  const Vector6 tau = ControlForce(pd, ConfigurationDofs(Configuration::kHorizontal), e, Vector6::Zero());
  EXPECT_LT(tau(kX), 0.0);
  EXPECT_DOUBLE_EQ(tau(kX), -0.2 * g.kp(kX));
  EXPECT_EQ(tau(kZ), 0.0);  // z is vertical: idle in the horizontal configuration
  // Moving away at 0.5 m/s (e_dot = -0.5): the damping opposes it.
  const Vector6 damp = ControlForce(pd, AllDofs(), Vector6::Zero(), V6(-0.5, 0, 0, 0, 0, 0));
  EXPECT_DOUBLE_EQ(damp(kX), -0.5 * g.kd(kX));
}

TEST(Law, PdSmcAddsTheSlidingTerm) {
  LawParams smc;  // PD-SMC with the sigmoid, Table 1
  const Gains& g = smc.gains;
  const Vector6 e = V6(0, 0, 0.05, 0.1, -0.2, 0), e_dot = V6(0, 0, 0.01, -0.3, 0.05, 0);
  const Vector6 tau = ControlForce(smc, ConfigurationDofs(Configuration::kVertical), e, e_dot);
  for (int i : {kZ, kRoll, kPitch}) {
    const double s = e_dot(i) + g.lambda(i) * e(i);
    const double expected = g.kp(i) * e(i) + g.kd(i) * e_dot(i) + g.p(i) * (2.0 / (1.0 + std::exp(-g.a(i) * s)) - 1.0);
    EXPECT_DOUBLE_EQ(tau(i), expected) << "dof " << i;
  }
  EXPECT_EQ(tau(kX), 0.0);
  EXPECT_EQ(tau(kYaw), 0.0);
}

TEST(ControllerParams, RefuseGainsThatBreakTheStabilityCondition) {
  const VehicleParams v;
  ControllerParams ok;
  EXPECT_NO_THROW(ok.Validate(v));
  ControllerParams bad = ok;
  bad.gains.kd(kY) = 0.5 * bad.gains.lambda(kY) * v.mass(kY);  // Kd - Lambda M < 0 (eq. 18)
  try {
    bad.Validate(v);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gains.kd"), std::string::npos) << e.what();
  }
  bad = ok;
  bad.control_period = 0.0;
  EXPECT_THROW(bad.Validate(v), std::invalid_argument);
  EXPECT_THROW(SwitchingController(bad, v), std::invalid_argument);
}

// The registry is where a law says which terms it carries; every shipped law carries all
// three, so the refusal is tested against a law made here that carries only the integral.
TEST(LawRegistry, ATermALawDoesNotCarryIsRefusedNamingIt) {
  LawInfo integral_only = LawInfoOf(ControlLaw::kPD);
  integral_only.name = "integral-only";
  integral_only.terms = {"integral_rate"};
  LawTerms terms;
  terms.integral_rate = 0.5;
  EXPECT_NO_THROW(RequireCarries(integral_only, terms));
  terms.observer_bandwidth = 1.0;
  try {
    RequireCarries(integral_only, terms);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("law_terms.observer_bandwidth"), std::string::npos) << what;
    EXPECT_NE(what.find("'integral-only' cannot carry"), std::string::npos) << what;
  }
  terms.observer_bandwidth = 0.0;
  terms.restoring = true;
  EXPECT_THROW(RequireCarries(integral_only, terms), std::invalid_argument);
  // The shipped laws carry every term.
  terms.observer_bandwidth = 1.0;
  for (const LawInfo& law : Laws()) EXPECT_NO_THROW(RequireCarries(law, terms)) << law.name;
}

class ControllerTick : public ::testing::Test {
 protected:
  ControllerParams params;
  VehicleParams model;
  ControllerState state;
  Matrix64 B(double alpha) const { return ThrustMatrix(alpha, model.width, model.length); }
};

TEST_F(ControllerTick, TiltsWhenTheVerticalErrorDominatesAndThrustsOnlyOnArrival) {
  const SwitchingController c(params, model);  // the paper's rule, T_tilt 0.6 s, 100 Hz
  const Vector6 eta = Vector6::Zero(), eta_d = V6(0.01, 0, 0.3, 0, 0, 0);  // d_z = 3 > d_x = 0.1
  ControllerOutput out = c.Step(state, 0, eta, Vector6::Zero(), eta_d, 0.0);
  EXPECT_EQ(out.configuration, Configuration::kVertical);
  EXPECT_TRUE(out.tilting);
  EXPECT_EQ(out.alpha_command, kPi / 2);
  EXPECT_EQ(out.thrust, Vector4::Zero());
  EXPECT_EQ(state.switches, 1);
  ASSERT_EQ(c.tilt_ticks(), 60);
  for (std::int64_t k = 1; k < 60; ++k) {
    out = c.Step(state, k, eta, Vector6::Zero(), eta_d, kPi / 2 * k / 60.0);
    ASSERT_TRUE(out.tilting) << k;
    ASSERT_EQ(out.thrust, Vector4::Zero()) << k;
  }
  out = c.Step(state, 60, eta, Vector6::Zero(), eta_d, kPi / 2);
  EXPECT_FALSE(out.tilting);
  EXPECT_FALSE(out.tilt_mismatch);
  // Set point 0.3 m deeper (z down): the thrusters push down, +z, and nothing else.
  const Vector6 wrench = B(kPi / 2) * out.thrust;
  EXPECT_GT(wrench(kZ), 0.0);
  EXPECT_NEAR(wrench(kRoll), 0.0, 1e-9);
  EXPECT_NEAR(wrench(kPitch), 0.0, 1e-9);
}

TEST_F(ControllerTick, StaysHorizontalAndPushesBackTowardsTheSetPoint) {
  params.law = ControlLaw::kPD;
  const SwitchingController c(params, model);
  const Vector6 eta = V6(0.2, 0, 0, 0, 0, 0);  // 0.2 m north of the set point
  const ControllerOutput out = c.Step(state, 0, eta, Vector6::Zero(), Vector6::Zero(), 0.0);
  EXPECT_EQ(out.configuration, Configuration::kHorizontal);
  EXPECT_FALSE(out.tilting);
  const Vector6 wrench = B(0.0) * out.thrust;
  EXPECT_NEAR(wrench(kX), -0.2 * params.gains.kp(kX), 1e-9);  // restoring, and exactly Kp e
  EXPECT_NEAR(wrench(kY), 0.0, 1e-9);
  EXPECT_NEAR(wrench(kYaw), 0.0, 1e-9);
}

TEST_F(ControllerTick, TheTiltGateAndTheThrustLimit) {
  params.max_thrust = 5.0;
  const SwitchingController c(params, model);
  const Vector6 eta = V6(2.0, 0, 0, 0, 0, 0);  // far off: a large command
  // The thrusters are measured 10 deg off the horizontal (the gate is 5 deg): no thrust.
  ControllerOutput out = c.Step(state, 0, eta, Vector6::Zero(), Vector6::Zero(), 10 * kDegree);
  EXPECT_TRUE(out.tilt_mismatch);
  EXPECT_EQ(out.thrust, Vector4::Zero());
  out = c.Step(state, 1, eta, Vector6::Zero(), Vector6::Zero(), 3 * kDegree);
  EXPECT_FALSE(out.tilt_mismatch);
  EXPECT_EQ(out.thrust.cwiseAbs().maxCoeff(), 5.0);  // scaled to the limit exactly
}

// The predictive policy's paths, recorded as it rolls them (the daemon's debug channel),
// are Rollouts()'s, which re-rolls each evaluation from the state before its tick; and
// recording changes nothing of the control. Spread over ticks the branches roll one after
// the other; in one tick (the default) in lockstep, their plants stepped together: both
// are Rollouts()'s sequential roll to the bit, thrust off or on through the tilt.
TEST_F(ControllerTick, RecordedRolloutPathsAreTheEvaluationsOwnAndChangeNothing) {
  params.policy.kind = SwitchingPolicy::kPredictive;
  params.tilt_duration = 1.5;
  params.policy.horizon = 3.07;  // 457 rollout ticks: the end is off the every-5 grid
  struct Variant { int spread_ticks; bool tilt_control; };
  for (const Variant v : {Variant{4, false}, Variant{1, false}, Variant{1, true}}) {
    SCOPED_TRACE("spread_ticks " + std::to_string(v.spread_ticks) + ", tilt_control " + std::to_string(v.tilt_control));
    params.policy.spread_ticks = v.spread_ticks;
    params.tilt_control = v.tilt_control;
    ControllerState state;
    const SwitchingController c(params, model);
    const std::int64_t every = c.PathEvery();
    ASSERT_GT(every, 1);  // (1.5 s + horizon) / rollout_step ticks over at most kMaxPathPoints
    const Plant plant{PlantParams{}};
    PlantState s, quiet_plant;
    s.eta = V6(1.0, -1.0, 0.0, 30.0 * kDegree, -30.0 * kDegree, 60.0 * kDegree);
    quiet_plant = s;
    ControllerState quiet;  // the same run, not recording
    state.prediction.record_paths = true;
    const Vector6 eta_d = test::PaperSetpoint();
    const double h = params.control_period;
    struct Start { ControllerState before; Vector6 eta, nu; };
    std::map<std::int64_t, Start> starts;
    int checked = 0;
    for (std::int64_t k = 0; k < 3000; ++k) {
      const double t = static_cast<double>(k) * h;
      starts[k] = {state, s.eta, s.nu};
      const std::int64_t evaluations = state.prediction.evaluations;
      const ControllerOutput out = c.Step(state, k, s.eta, s.nu, eta_d, plant.TiltAngle(s, t));
      const ControllerOutput same = c.Step(quiet, k, quiet_plant.eta, quiet_plant.nu, eta_d, plant.TiltAngle(quiet_plant, t));
      ASSERT_EQ(out.thrust, same.thrust) << k;
      ASSERT_TRUE(quiet.prediction.branch[0].path.empty());
      if (state.prediction.evaluations > evaluations) {
        const Start& at = starts.at(state.prediction.start_tick);
        const auto paths = c.Rollouts(at.before, state.prediction.start_tick, at.eta, at.nu, eta_d);
        for (int b = 0; b < 2; ++b) {
          const auto& full = b == 0 ? paths.switch_now : paths.stay;
          const std::vector<Vector3>& path = state.prediction.branch[static_cast<std::size_t>(b)].path;
          const auto last = full.rows() - 1;
          const auto points = static_cast<std::size_t>((last + every - 1) / every + 1);
          ASSERT_EQ(path.size(), points) << "evaluation at tick " << state.prediction.start_tick << ", branch " << b;
          for (std::size_t i = 0; i < path.size(); ++i) {
            const auto row = std::min<Eigen::Index>(static_cast<Eigen::Index>(i) * every, last);
            ASSERT_TRUE(AllNear(path[i], full.row(row).head<3>().transpose(), 0.0)) << i;
          }
        }
        EXPECT_EQ(state.prediction.branch[0].cost, paths.switch_now_cost);
        EXPECT_EQ(state.prediction.branch[1].cost, paths.stay_cost);
        ++checked;
      }
      plant.CommandTilt(s, out.alpha_command, t);
      plant.Step(s, out.thrust, t, h);
      plant.CommandTilt(quiet_plant, same.alpha_command, t);
      plant.Step(quiet_plant, same.thrust, t, h);
    }
    EXPECT_GE(checked, 2);  // the second reuses the first's path buffers
  }
}

TEST(ContinuousTilt, AServoTargetOrAngleOffTheGridsRangeReadsNoMatrixBeyondIt) {
  // The grid's B and B^+ are arrays of 7: a caller's target or a measured angle past
  // either end is clamped to the grid, not read beyond it (ASan catches the read).
  for (const bool planned : {false, true}) {
    ControllerParams p;
    p.continuous_tilt = p.tilt_control = true;
    p.tilt_duration = 3.0;
    if (planned) p.policy.kind = SwitchingPolicy::kPredictive;
    const SwitchingController c(p, VehicleParams{});
    for (const double angle : {-0.3, 2.2, 100.0, 7.0 * (kPi / 12)}) {
      ControllerState state;
      state.alpha_target = angle;
      const ControllerOutput out = c.Step(state, 0, Vector6::Zero(), Vector6::Zero(), test::V6(0.3, 0, 0.3, 0, 0, 0), angle);
      EXPECT_TRUE(out.thrust.allFinite()) << angle;
      EXPECT_GE(out.alpha_command, -0.3) << angle;
      EXPECT_LE(out.alpha_command, 100.0) << angle;
    }
  }
}

}  // namespace
}  // namespace tturt
