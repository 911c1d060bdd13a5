// The tilt servo's timing and the thrusters' output stage.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "test_util.hpp"
#include "tturt/allocator.hpp"
#include "tturt/controller.hpp"
#include "tturt/thrusters.hpp"
#include "tturt/tilt_servo.hpp"
#include "tturt/vehicle.hpp"

namespace tturt {
namespace {

using test::AllNear;

TiltServoParams Servo(double duration, double accel_fraction = 0.25) {
  TiltServoParams p;
  p.tilt_duration = duration;
  p.accel_fraction = accel_fraction;
  return p;
}

TEST(TiltServo, AFullMoveTakesExactlyTheTiltDuration) {
  const TiltServo servo(Servo(0.9));
  TiltServoState s;
  servo.Command(s, kPi / 2, 2.0);
  EXPECT_EQ(servo.Angle(s, 2.0), 0.0);
  EXPECT_TRUE(servo.Moving(s, 2.0));
  EXPECT_TRUE(servo.Moving(s, 2.0 + 0.9 - 1e-9));
  EXPECT_FALSE(servo.Moving(s, 2.0 + 0.9 + 1e-12));
  EXPECT_EQ(servo.Angle(s, 2.9 + 1e-12), kPi / 2);  // the end point exactly
  EXPECT_DOUBLE_EQ(servo.Progress(s, 2.0 + 0.45), 0.5);  // symmetric profile: half way at half time
  EXPECT_NEAR(servo.Angle(s, 2.45), kPi / 4, 1e-15);
  EXPECT_DOUBLE_EQ(servo.MoveDuration(kPi / 4), 0.45);  // half the angle, half the time
}

TEST(TiltServo, TrapezoidalRateReachesItsPeakAndTheAngleNeverGoesBack) {
  const TiltServoParams p = Servo(0.6, 0.25);
  const TiltServo servo(p);
  TiltServoState s;
  servo.Command(s, kPi / 2, 0.0);
  const double peak = (kPi / 2) / ((1.0 - 0.25) * 0.6);
  EXPECT_DOUBLE_EQ(servo.PeakRate(), peak);
  EXPECT_DOUBLE_EQ(servo.Rate(s, 0.3), peak);             // cruising in the middle
  EXPECT_NEAR(servo.Rate(s, 0.075), peak / 2, 1e-12);     // half way through the acceleration
  EXPECT_EQ(servo.Rate(s, 0.0), 0.0);
  EXPECT_EQ(servo.Rate(s, 0.6), 0.0);
  double last = -1.0;
  for (int k = 0; k <= 600; ++k) {
    const double a = servo.Angle(s, k * 1e-3);
    EXPECT_GE(a, last);
    EXPECT_LE(servo.Rate(s, k * 1e-3), peak * (1 + 1e-12));
    last = a;
  }
  // The rate is the angle's derivative (central differences).
  for (double t : {0.05, 0.2, 0.5, 0.57}) {
    const double h = 1e-6;
    EXPECT_NEAR((servo.Angle(s, t + h) - servo.Angle(s, t - h)) / (2 * h), servo.Rate(s, t), 1e-6) << "t = " << t;
  }
}

TEST(TiltServo, InstantServoAndBadParameters) {
  const TiltServo instant(Servo(0.0));
  TiltServoState s;
  instant.Command(s, kPi / 2, 1.0);
  EXPECT_EQ(instant.Angle(s, 1.0), kPi / 2);
  EXPECT_FALSE(instant.Moving(s, 1.0));
  EXPECT_THROW(TiltServo(Servo(0.6, 0.0)), std::invalid_argument);
  EXPECT_THROW(TiltServo(Servo(0.6, 0.6)), std::invalid_argument);
  EXPECT_THROW(TiltServo(Servo(-0.1)), std::invalid_argument);
  EXPECT_THROW(TiltServo(Servo(std::numeric_limits<double>::quiet_NaN())), std::invalid_argument);
}

TEST(TiltServo, TheControllerWaitsExactlyUntilTheServoHasArrived) {
  for (double duration : {0.3, 0.6, 0.605, 1.5}) {
    ControllerParams params;
    params.tilt_duration = duration;
    const SwitchingController controller(params, VehicleParams{});
    const TiltServo servo(Servo(duration));
    TiltServoState s;
    servo.Command(s, kPi / 2, 0.0);
    const std::int64_t ticks = controller.tilt_ticks();
    EXPECT_EQ(ticks, static_cast<std::int64_t>(std::ceil(duration / params.control_period - 1e-9)));
    EXPECT_FALSE(servo.Moving(s, ticks * params.control_period + 1e-12)) << duration;
    EXPECT_TRUE(servo.Moving(s, (ticks - 1) * params.control_period)) << duration;
  }
}

TEST(SaturateThrust, ScalesTheWholeVectorKeepingItsDirection) {
  const Vector4 f(120.0, -30.0, 60.0, 0.0);
  const Vector4 s = SaturateThrust(f, 60.0);
  EXPECT_TRUE(AllNear(s, Vector4(60.0, -15.0, 30.0, 0.0), 1e-12));
  EXPECT_EQ(s.cwiseAbs().maxCoeff(), 60.0);
  // Within the limit, or no limit: untouched, bit for bit.
  const Vector4 small(10.0, -59.999, 0.5, 60.0);
  EXPECT_EQ(SaturateThrust(small, 60.0), small);
  EXPECT_EQ(SaturateThrust(f, std::numeric_limits<double>::infinity()), f);
}

TEST(SaturateThrust, NeverExceedsTheLimitByEvenAnUlp) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1000.0, 1000.0), limit(0.1, 200.0);
  for (int k = 0; k < 20000; ++k) {
    const Vector4 f(u(rng), u(rng), u(rng), u(rng));
    const double max = limit(rng);
    const Vector4 s = SaturateThrust(f, max);
    ASSERT_LE(s.cwiseAbs().maxCoeff(), max) << "f = " << f.transpose() << ", max = " << max;
    if (f.cwiseAbs().maxCoeff() > max) {
      // Same direction: parallel to f and pointing the same way, within rounding.
      EXPECT_NEAR(s.normalized().dot(f.normalized()), 1.0, 1e-12);
      EXPECT_NEAR(s.cwiseAbs().maxCoeff(), max, 1e-12 * max);
    }
  }
}

TEST(Thrusters, FailedThrustersProduceNothing) {
  ThrusterParams p;
  p.failed = {{false, true, false, true}};
  EXPECT_EQ(ApplyFailures(p, Vector4(1, 2, 3, 4)), Vector4(1, 0, 3, 0));
  p.time_constant = 0.5;
  EXPECT_TRUE(AllNear(ThrustRate(p, Vector4(10, 0, 0, 0), Vector4::Zero()), Vector4(20, 0, 0, 0), 1e-15));
}

TEST(Allocator, TheUnharmfulAllocationPushesNoDofAgainstItsDemandNorPastIt) {
  const Allocator allocator(0.326, 0.755);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> pose(-0.5, 0.5), force(-60.0, 60.0);
  int served = 0;
  for (double alpha : {0.3, 0.6, kPi / 4, 1.0, 1.3}) {
    const Matrix64 b = ThrustMatrix(alpha, 0.326, 0.755);
    for (int k = 0; k < 100; ++k) {
      Vector6 eta, tau;
      for (int i = 0; i < 6; ++i) eta(i) = pose(rng), tau(i) = force(rng);
      const Vector6 w = Jacobian(eta).transpose() * tau;
      const Vector6 made = b * allocator.AllocateUnharmful(alpha, eta, tau);
      for (int i = 0; i < 6; ++i) {
        const double slack = 1e-9 * (1.0 + std::abs(w(i)));
        EXPECT_GE(made(i) * (w(i) >= 0 ? 1.0 : -1.0), -slack) << "alpha " << alpha << " DOF " << i;
        EXPECT_LE(std::abs(made(i)), std::abs(w(i)) + slack) << "alpha " << alpha << " DOF " << i;
      }
      served += made.norm() > 1e-6;
    }
  }
  EXPECT_GT(served, 400);  // it acts: it is not the zero allocation
  // In the configurations it is the least-squares allocation.
  const Vector6 eta = test::V6(0.1, -0.2, 0.3, 0.1, -0.1, 0.4), tau = test::V6(5, -7, 9, 1, -2, 3);
  for (double alpha : {0.0, kPi / 2})
    EXPECT_TRUE(test::AllNear(allocator.AllocateUnharmful(alpha, eta, tau), allocator.Allocate(alpha, eta, tau), 0.0));
}

}  // namespace
}  // namespace tturt

// A control tick takes J(eta) from the sin and cos of its eta_dot: the same values, to the
// bit, as Jacobian and EtaDot apart, and the same allocation.
TEST(Kinematics, TheTicksSharedJacobianIsJacobiansToTheBit) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-1.4, 1.4), any(-2.0, 2.0);
  const tturt::Allocator allocator(0.326, 0.755);
  for (int n = 0; n < 1000; ++n) {
    tturt::Vector6 eta, nu, tau;
    for (int i = 0; i < 6; ++i) {
      eta(i) = i < 3 ? any(rng) : angle(rng);
      nu(i) = any(rng);
      tau(i) = 50.0 * any(rng);
    }
    tturt::Matrix6 j;
    const tturt::Vector6 eta_dot = tturt::EtaDot(eta, nu, j);
    ASSERT_TRUE((eta_dot.array() == tturt::EtaDot(eta, nu).array()).all());
    ASSERT_TRUE((j.array() == tturt::Jacobian(eta).array()).all());
    for (double alpha : {0.0, tturt::kPi / 2, 0.4}) {
      const tturt::Vector4 shared = allocator.AllocateWithJacobian(alpha, j, tau), apart = allocator.Allocate(alpha, eta, tau);
      ASSERT_TRUE((shared.array() == apart.array()).all());
    }
  }
}
