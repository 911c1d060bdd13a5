// The per-configuration control law (paper eqs. 11-15): PD or PD-SMC on a set of DOFs,
//   tau_eta_i = Kp_i e_i + Kd_i e_dot_i [+ P_i phi(s_i, a_i)],  s_i = e_dot_i + Lambda_i e_i,
// plus the disturbance-rejection terms of LawTerms (all off by default: the paper's laws):
//   integral   + I_i, I_i = clamp(sum Ki_i e_i dt), Ki = integral_rate Kp, integrated only
//              on the DOFs the configuration actuates and only outside a tilt;
//   restoring  + [J^-T g_hat(eta)]_i, the controller's model's restoring force;
//   observer   + [J^-T (g_hat(eta) - d_hat)]_i, d_hat the 6-DOF body-frame disturbance
//              wrench of a generalised-momentum observer of bandwidth observer_bandwidth.
// The terms' memory is a LawState the controller's state owns (and its rollouts copy).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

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

struct VehicleParams;

/// The disturbance-rejection terms a law may carry. Defaults: none (the paper's laws).
struct LawTerms {
  double integral_rate = 0.0;         ///< 1/s: Ki = integral_rate * Kp per DOF (0: no integral)
  double integral_force_limit = 20.0; ///< N: |I| of x, y, z
  double integral_moment_limit = 5.0; ///< N m: |I| of roll, pitch, yaw
  bool restoring = false;             ///< feed forward g(eta) of the controller's model
  double observer_bandwidth = 0.0;    ///< rad/s: the disturbance observer's (0: off)

  bool integral() const { return integral_rate > 0.0; }
  bool observer() const { return observer_bandwidth > 0.0; }
  bool any() const { return integral() || restoring || observer(); }
  /// Throws std::invalid_argument naming the bad field (law_terms.KEY).
  void Validate() const;
  void Serialize(Archive* a);
};

/// One registered law: the name every tool uses, its display name, meaning and the
/// terms it may carry.
struct LawInfo {
  const char* name;
  ControlLaw kind;
  const char* display;  ///< for figures and tables
  const char* doc;
  bool sliding;         ///< has the sliding term (P, Lambda, a and the switching function)
  std::vector<const char*> terms;  ///< LawTerms keys it carries
};

/// Every law, in registry order (names::ControlLaws and Python read these).
const std::vector<LawInfo>& Laws();
const LawInfo& LawInfoOf(ControlLaw kind);
/// The law of `name`; throws std::invalid_argument listing the names.
ControlLaw LawByName(const std::string& name);
/// Throws std::invalid_argument (law_terms.KEY) if `terms` turns on a term `law` does not carry.
void RequireCarries(const LawInfo& law, const LawTerms& terms);

struct LawParams {
  ControlLaw law = ControlLaw::kPDSMC;
  SwitchingFunction switching_function = SwitchingFunction::kSigmoid;
  Gains gains = Gains::Table1();
  LawTerms terms;
};

/// The law's memory: what its terms integrate (the controller's state owns it).
struct LawState {
  Vector6 integral = Vector6::Zero();    ///< I, earth frame, N and N m
  Vector6 momentum = Vector6::Zero();    ///< observer: integral of the modelled M nu_dot + d_hat, body frame
  Vector6 disturbance = Vector6::Zero(); ///< d_hat, body frame, N and N m
  Vector4 thrust = Vector4::Zero();      ///< the last tick's command, N (held until this tick)
  double alpha = 0.0;                    ///< the tilt angle it acted at, rad
  bool started = false;                  ///< the observer has a first measurement
};

/// tau_eta of the law's PD / PD-SMC part on the DOFs of `active`, zero on the others (earth frame).
Vector6 ControlForce(const LawParams& params, const DofMask& active, const Vector6& e, const Vector6& e_dot);

/// The observer's update at a control tick: the last tick's thrust acted over dt (s) at
/// the last tick's tilt; eta, nu: this tick's measurement. A no-op with the observer off.
void UpdateObserver(const LawParams& params, const VehicleParams& model, LawState& state, const Vector6& eta,
                    const Vector6& nu, double dt);

/// The terms' share of tau_eta on the DOFs of `active` (earth frame). On the DOFs of
/// `integrating` (within `active`) the integral first takes this tick's error (dt s), clamped.
Vector6 TermsForce(const LawParams& params, const VehicleParams& model, LawState& state, const DofMask& active,
                   const DofMask& integrating, const Vector6& e, const Vector6& eta, double dt);

}  // namespace tturt
