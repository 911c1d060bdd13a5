// The vehicle model: rotation and J(eta), the thrust matrix B(alpha), C, D and g.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <utility>

#include "test_util.hpp"
#include "tturt/allocator.hpp"
#include "tturt/vehicle.hpp"

namespace tturt {
namespace {

using test::AllNear;
using test::V6;

// Rank by singular values above a relative tolerance (B(pi/2) has 1e-17 entries where
// cos(pi/2) is not exactly zero).
int Rank(const Matrix64& b) {
  Eigen::JacobiSVD<Matrix64> svd(b);
  const auto s = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < s.size(); ++i) rank += s(i) > 1e-9 * s(0);
  return rank;
}

std::vector<Vector6> RandomPoses(int n) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-5.0, 5.0), ang(-kPi, kPi), pitch(-80.0 * kDegree, 80.0 * kDegree);
  std::vector<Vector6> poses;
  for (int i = 0; i < n; ++i) poses.push_back(V6(pos(rng), pos(rng), pos(rng), ang(rng), pitch(rng), ang(rng)));
  return poses;
}

TEST(Rotation, IsProperOrthogonalAtAnyPose) {
  for (const Vector6& eta : RandomPoses(50)) {
    const Matrix3 r = Rotation(eta);
    EXPECT_TRUE(AllNear(r.transpose() * r, Matrix3::Identity(), 1e-14));
    EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
  }
}

TEST(Rotation, KnownAnglesRotateTheAxesAsZyxEulerAngles) {
  // North-east-down: yaw +90 deg turns the body's x axis east (earth y), its y axis south (-x).
  EXPECT_TRUE(AllNear(Rotation(V6(0, 0, 0, 0, 0, 90 * kDegree)) * Vector3::UnitX(), Vector3::UnitY(), 1e-15));
  EXPECT_TRUE(AllNear(Rotation(V6(0, 0, 0, 0, 0, 90 * kDegree)) * Vector3::UnitY(), -Vector3::UnitX(), 1e-15));
  // Pitch +90 deg (nose up in NED): body x -> earth -z (up).
  EXPECT_TRUE(AllNear(Rotation(V6(0, 0, 0, 0, 90 * kDegree, 0)) * Vector3::UnitX(), -Vector3::UnitZ(), 1e-15));
  // Roll +90 deg: body y -> earth z (down).
  EXPECT_TRUE(AllNear(Rotation(V6(0, 0, 0, 90 * kDegree, 0, 0)) * Vector3::UnitY(), Vector3::UnitZ(), 1e-15));
  // R_zyx = Rz(psi) Ry(theta) Rx(phi).
  const double phi = 0.3, theta = -0.4, psi = 1.1;
  const Matrix3 expected = (Eigen::AngleAxisd(psi, Vector3::UnitZ()) * Eigen::AngleAxisd(theta, Vector3::UnitY()) *
                            Eigen::AngleAxisd(phi, Vector3::UnitX()))
                               .toRotationMatrix();
  EXPECT_TRUE(AllNear(Rotation(V6(1, 2, 3, phi, theta, psi)), expected, 1e-15));
}

TEST(Jacobian, IsTheIdentityLevelAndBlockDiagonal) {
  EXPECT_TRUE(AllNear(Jacobian(Vector6::Zero()), Matrix6::Identity(), 0.0));
  const Vector6 eta = V6(1, -2, 3, 0.2, -0.5, 2.0);
  const Matrix6 j = Jacobian(eta);
  EXPECT_TRUE(AllNear(j.topRightCorner<3, 3>(), Matrix3::Zero(), 0.0));
  EXPECT_TRUE(AllNear(j.bottomLeftCorner<3, 3>(), Matrix3::Zero(), 0.0));
  EXPECT_TRUE(AllNear(j.topLeftCorner<3, 3>(), Rotation(eta), 0.0));
}

TEST(Jacobian, AngularTransformMapsBodyRatesToEulerRates) {
  // A pure body roll rate p is an Euler roll rate p; at theta = 0 and phi = 90 deg a body
  // pitch rate q turns the yaw (T = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]).
  EXPECT_TRUE(AllNear(AngularTransform(V6(0, 0, 0, 0.4, 0.3, 0)) * Vector3::UnitX(), Vector3::UnitX(), 1e-15));
  Matrix3 t90;
  t90 << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  EXPECT_TRUE(AllNear(AngularTransform(V6(0, 0, 0, 90 * kDegree, 0, 0)), t90, 1e-15));
  // T is singular at theta = 90 deg: entries of 1 / cos(theta) there.
  EXPECT_GT(std::abs(AngularTransform(V6(0, 0, 0, 0.1, 90 * kDegree, 0))(2, 1)), 1e12);
}

TEST(Jacobian, EtaDotIsJTimesNu) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const Vector6& eta : RandomPoses(20)) {
    const Vector6 nu = V6(n(rng), n(rng), n(rng), n(rng), n(rng), n(rng));
    EXPECT_TRUE(AllNear(EtaDot(eta, nu), Jacobian(eta) * nu, 1e-12));
  }
}

class ThrustMatrixTest : public ::testing::Test {
 protected:
  VehicleParams v;
  Matrix64 B(double alpha) const { return ThrustMatrix(alpha, v.width, v.length); }
};

TEST_F(ThrustMatrixTest, IsThePapersEquation5) {
  // docs/model.md: rows [c/√2]*4, c/√2 [1,-1,1,-1], -s [1]*4, W s/2 [1,-1,-1,1],
  // L s/2 [1,1,-1,-1], (W + L) c / (2√2) [1,-1,-1,1].
  const double alpha = 0.4, c = std::cos(alpha), s = std::sin(alpha), r2 = std::sqrt(2.0);
  const double w = v.width, l = v.length;
  Matrix64 expected;
  expected << c / r2, c / r2, c / r2, c / r2,              //
      c / r2, -c / r2, c / r2, -c / r2,                    //
      -s, -s, -s, -s,                                      //
      w * s / 2, -w * s / 2, -w * s / 2, w * s / 2,        //
      l * s / 2, l * s / 2, -l * s / 2, -l * s / 2,        //
      (w + l) * c / (2 * r2), -(w + l) * c / (2 * r2), -(w + l) * c / (2 * r2), (w + l) * c / (2 * r2);
  EXPECT_TRUE(AllNear(B(alpha), expected, 1e-15));
  // Vertical: thruster 1 lifts (-z) and rolls and pitches positive; all four lift the body alone.
  EXPECT_TRUE(AllNear(B(kPi / 2) * Vector4::Ones(), test::V6(0, 0, -4, 0, 0, 0), 1e-14));
}

TEST_F(ThrustMatrixTest, EachConfigurationActsOnItsOwnThreeDofsOnly) {
  const Matrix64 h = B(0.0), ve = B(kPi / 2);
  EXPECT_EQ(Rank(h), 3);
  EXPECT_EQ(Rank(ve), 3);
  EXPECT_EQ(Rank(B(45 * kDegree)), 4);
  for (int row : {kZ, kRoll, kPitch}) EXPECT_EQ(h.row(row).cwiseAbs().maxCoeff(), 0.0) << "row " << row;
  for (int row : {kX, kY, kYaw}) EXPECT_LT(ve.row(row).cwiseAbs().maxCoeff(), 1e-15) << "row " << row;
  // Vertical thrust pushes up (-z in NED): the z row is -1 for every thruster.
  EXPECT_TRUE(AllNear(ve.row(kZ), -Eigen::RowVector4d::Ones(), 1e-15));
}

TEST_F(ThrustMatrixTest, PseudoInverseInvertsItOnTheControlledDofs) {
  const Allocator allocator(v.width, v.length);
  for (const Configuration c : {Configuration::kHorizontal, Configuration::kVertical}) {
    const double alpha = ConfigurationAngle(c);
    const Matrix64 b = B(alpha);
    const Matrix46 pinv = allocator.PseudoInverse(alpha);
    const Matrix6 bbp = b * pinv;
    // The projector onto the configuration's DOFs: I there, zero elsewhere.
    const std::array<int, 3> dofs = c == Configuration::kHorizontal ? std::array<int, 3>{kX, kY, kYaw}
                                                                     : std::array<int, 3>{kZ, kRoll, kPitch};
    Matrix6 expected = Matrix6::Zero();
    for (int i : dofs) expected(i, i) = 1.0;
    EXPECT_TRUE(AllNear(bbp, expected, 1e-12)) << "configuration " << static_cast<int>(c);
    // Moore-Penrose: B^+ B B^+ = B^+.
    EXPECT_TRUE(AllNear(pinv * b * pinv, pinv, 1e-12));
  }
}

// Between the configurations the allocator inverts B by its thrust patterns in closed
// form: the SVD's pseudo-inverse with the weak singular values dropped, and with a failed
// thruster (no patterns) the SVD itself.
TEST_F(ThrustMatrixTest, BetweenTheConfigurationsThePseudoInverseIsTheTruncatedSvds) {
  const auto truncated = [](const Matrix64& b) {
    Eigen::JacobiSVD<Matrix64> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Vector4 sigma = svd.singularValues();
    Vector4 inv = Vector4::Zero();
    for (int i = 0; i < 4; ++i)
      if (sigma(i) > Allocator::kWeakSingularValue * sigma(0)) inv(i) = 1.0 / sigma(i);
    // How near a singular value is to the cut: there the kept rank is round-off's choice.
    double margin = 1.0;
    for (int i = 0; i < 4; ++i) margin = std::min(margin, std::abs(sigma(i) / sigma(0) - Allocator::kWeakSingularValue));
    return std::make_pair(Matrix46(svd.matrixV() * inv.asDiagonal() * svd.matrixU().leftCols<4>().transpose()), margin);
  };
  // TTURT's arms, and arms the other way round (which pattern the cut drops first moves).
  for (const auto& [width, length] : {std::pair{v.width, v.length}, std::pair{0.6, 0.5}}) {
    const auto b_of = [&](double alpha) { return ThrustMatrix(alpha, width, length); };
    const Allocator allocator(width, length);
    const Allocator failed(width, length, {{false, false, true, false}});
    int compared = 0, ranks[5] = {};
    for (int i = 1; i < 900; ++i) {  // every 0.1 deg strictly between 0 and 90
      const double alpha = i * 0.1 * kDegree;
      const auto [expected, margin] = truncated(b_of(alpha));
      if (margin < 1e-9) continue;
      const Matrix46 pinv = allocator.PseudoInverse(alpha);
      ASSERT_TRUE(AllNear(pinv, expected, 1e-13 * expected.cwiseAbs().maxCoeff())) << "alpha " << alpha;
      ++ranks[Rank(b_of(alpha) * pinv * b_of(alpha))];
      Matrix64 b_failed = b_of(alpha);
      b_failed.col(2).setZero();
      EXPECT_TRUE(AllNear(failed.PseudoInverse(alpha), truncated(b_failed).first, 1e-12)) << "alpha " << alpha;
      ++compared;
    }
    EXPECT_GT(compared, 890) << "width " << width;
    EXPECT_GT(ranks[3], 100) << "width " << width;  // both sides of the cut were compared
    EXPECT_GT(ranks[4], 100) << "width " << width;
  }
}

TEST_F(ThrustMatrixTest, AllocationProducesTheWrenchAskedFor) {
  // A horizontal wrench at level: f = B^+ tau gives back B f = tau.
  const Allocator allocator(v.width, v.length);
  const Vector6 tau = V6(12.0, -7.0, 0.0, 0.0, 0.0, 3.0);
  const Vector4 f = allocator.Allocate(0.0, Vector6::Zero(), tau);
  EXPECT_TRUE(AllNear(B(0.0) * f, tau, 1e-12));
  // A failed thruster is never commanded; the other three still make a planar wrench.
  const Allocator failed(v.width, v.length, {{false, true, false, false}});
  const Vector4 g = failed.Allocate(0.0, Vector6::Zero(), tau);
  EXPECT_EQ(g(1), 0.0);
  EXPECT_TRUE(AllNear(B(0.0) * g, tau, 1e-9));
  EXPECT_THROW(Allocator(v.width, v.length, {{true, true, true, false}}), std::invalid_argument);
}

TEST(Dynamics, CoriolisDoesNoWorkAndDampingDissipates) {
  const VehicleParams v;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    const Vector6 nu = V6(n(rng), n(rng), n(rng), n(rng), n(rng), n(rng));
    const Matrix6 c = CoriolisMatrix(v, nu);
    EXPECT_TRUE(AllNear(c, -c.transpose(), 1e-12));
    EXPECT_NEAR(nu.dot(c * nu), 0.0, 1e-9);
    EXPECT_GE(nu.dot(DampingMatrix(v, nu) * nu), 0.0);
  }
  // No CG offset (the paper's assumption): no restoring force at any pose.
  EXPECT_EQ(Restoring(v, V6(0, 0, 0, 0.5, -0.4, 1.0)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Dynamics, ALowCentreOfGravityRightsTheVehicle) {
  VehicleParams v;
  v.cg_offset = Vector3(0.0, 0.0, 0.02);  // below the centre of buoyancy (body z down)
  // Rolled +10 deg: the restoring moment g(eta) is positive, so -g(eta) rolls back.
  const Vector6 g = Restoring(v, V6(0, 0, 0, 10 * kDegree, 0, 0));
  EXPECT_GT(g(kRoll), 0.0);
  EXPECT_NEAR(g(kRoll), v.dry_mass * v.gravity * 0.02 * std::sin(10 * kDegree), 1e-9);
  EXPECT_TRUE(AllNear(g.head<3>(), Vector3::Zero(), 1e-12));  // weight = buoyancy: no net force
}

}  // namespace
}  // namespace tturt
