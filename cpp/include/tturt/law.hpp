// The per-configuration control law (paper eqs. 11-15): PD or PD-SMC on a set of DOFs.
//   tau_eta_i = Kp_i e_i + Kd_i e_dot_i [+ P_i phi(s_i, a_i)],  s_i = e_dot_i + Lambda_i e_i
// Pure functions of the errors: no state, no allocation, no I/O.
#pragma once

#include <cstdint>

#include "tturt/serialize.hpp"
#include "tturt/types.hpp"

namespace tturt {

enum class ControlLaw : std::int8_t { kPD = 0, kPDSMC = 1 };

/// The function replacing sign(s) in the sliding term (paper Fig 4).
enum class SwitchingFunction : std::int8_t {
  kSigmoid = 0,     ///< 2 / (1 + exp(-a s)) - 1 (eq. 15), the paper's choice
  kSign = 1,        ///< sign(s), sign(0) = 0
  kSaturation = 2,  ///< clamp(a s, -1, 1): boundary layer of half-width 1/a
};

/// Per-DOF gains, each in eta order [x, y, z, roll, pitch, yaw] (SI units: N/m,
/// N s/m, N, 1/s, s/m for positions; N m/rad, N m s/rad, N m, 1/s, s/rad for angles).
struct Gains {
  Vector6 kp, kd, p, lambda, a;
  /// The paper's Table 1 (optimal PD-SMC gains), re-ordered to eta order.
  static Gains Table1();
  void Serialize(Archive* a);
};

/// Which DOFs a law acts on: 1 for active, 0 for idle, in eta order.
using DofMask = Eigen::Matrix<double, 6, 1>;

/// The three DOFs a configuration controls: horizontal x, y, yaw; vertical z, roll, pitch.
DofMask ConfigurationDofs(Configuration configuration);
/// Every DOF (control while tilting).
inline DofMask AllDofs() { return DofMask::Ones(); }

/// The switching function phi(s, a) of `kind`.
double SwitchingFunctionValue(SwitchingFunction kind, double s, double a);

struct LawParams {
  ControlLaw law = ControlLaw::kPDSMC;
  SwitchingFunction switching_function = SwitchingFunction::kSigmoid;
  Gains gains = Gains::Table1();
};

/// tau_eta of the law on the DOFs of `active`, zero on the others (earth frame).
Vector6 ControlForce(const LawParams& params, const DofMask& active, const Vector6& e, const Vector6& e_dot);

}  // namespace tturt
