#pragma once
/// First-order ODE form of rigid-body dynamics used by the SUNDIALS adapters.
///
/// Layout: 12 unknowns per body, interleaved so that the Jacobian is block sparse:
///   [x(3), theta(3), v(3), w(3)]
///   x' = v,  theta' = J_l(theta)^-1 w,  v' = F/m,  w' = I_w^-1 (T - w x I_w w)
/// with world-frame angular velocity w, world inertia I_w = R diag(I) R^T, and theta the world
/// rotation vector (rad) that turns the body from a reference orientation the ODE keeps per body:
/// q = turned(q_ref, theta) = exp(theta) q_ref, the same increment every integrator and
/// linearisation here uses (model/so3.hpp). J_l(theta) = Jr(theta)^T is the left Jacobian of
/// SO(3): the angular velocity of exp(theta(t)) q_ref is J_l(theta) theta'.
///
/// Why a rotation vector and not the quaternion's 4 components: the 6 entries per body of the
/// other integrators' deltas (imex's Newton corrections, the linearisation's columns), no norm
/// constraint (q is unit by construction, so nothing drifts and nothing is projected or
/// renormalised), and a 12x12 block per body pair for KLU instead of 13x13.
///
/// The coordinates hold while |theta| is moderate: rebase() moves every reference onto its body
/// (theta = 0); the adapters do it after an accepted step once max |theta| > kRebaseAngle, and
/// restart the solver from there (sundials_integrator.hpp).

#include <vector>

#include "integrators/integrator.hpp"

namespace fiberdem {

constexpr int kBodyStride = 12;

/// max |theta| past which the adapters rebase (rad). Below pi/2 the map theta -> q is well
/// conditioned: J_l's singular values lie in [2 sin(t/2) / t, 1], at least 0.90, so the
/// tolerance on theta is the tolerance on the rotation within 10 %.
constexpr double kRebaseAngle = 1.5707963267948966;

/// Per-unknown absolute tolerances in the layout above.
std::vector<double> tolerance_vector(std::size_t bodies, const Tolerances& tol);

class RigidBodyOde {
 public:
  explicit RigidBodyOde(MechanicalSystem& system);

  std::size_t size() const { return kBodyStride * system_.body_count(); }
  MechanicalSystem& system() const { return system_; }

  /// y from s: the references become s's orientations (normalised) and theta = 0.
  void pack(const State& s, double* y);
  /// The state of y: q = turned(q_ref, theta), normalised.
  void unpack(const double* y, State& s) const;
  /// max over the bodies of |theta| in y (rad).
  double max_rotation(const double* y) const;
  /// Moves every body's reference onto its orientation in y and zeroes its theta: the state y
  /// stands for is unchanged (to round-off).
  void rebase(double* y);
  /// The rebases so far.
  std::int64_t rebases() const { return rebases_; }

  /// ydot = f(t, y) with the implicit forces only (include_explicit = false) or all forces.
  /// Returns the power bookkeeping of that evaluation in `forces()`.
  void rhs(double t, const double* y, double* ydot, bool include_explicit);

  /// Accelerations from the explicit forces alone (x' = theta' = 0 rows), for IMEX splitting.
  void explicit_rhs(double t, const double* y, double* ydot);

  const Forces& forces() const { return forces_; }
  long evaluations() const { return evaluations_; }

 private:
  /// ydot from s, its forces and the rotation vectors theta of y.
  void derivative(const State& s, const Forces& f, const double* y, double* ydot) const;

  MechanicalSystem& system_;
  std::vector<InverseInertia> inverse_;
  std::vector<Quat> reference_;
  std::int64_t rebases_ = 0;
  State state_;
  Forces forces_;
  long evaluations_ = 0;
};

}  // namespace fiberdem
