#pragma once
/// Analytic Jacobian of the rigid-body ODE (integrators/rigid_body_ode.hpp), implicit forces
/// only, from MechanicalSystem::implicit_linearisation, written into BlockJacobian's fixed CSC
/// pattern. BlockJacobian::fill (colour-compressed finite differences) is its test oracle.
///
/// With K, C the summed 6x6 blocks (rows F_i, T_i; columns dx_j, dphi_j resp. v_j, w_j, dphi a
/// world rotation increment), per body i (mass m, world inertia I_w, w its angular velocity,
/// theta its rotation vector in the ODE, projections from constrain(): P_F on the force, P_T on
/// the torque, P_alpha on the angular acceleration, which is zero for along_axis and fixed
/// bodies):
///   x' = v:                        dx'/dv = I
///   theta' = J_l(theta)^-1 w:      dtheta'/dtheta = d/dtheta (Jr^-T(theta) w),
///                                  dtheta'/dw = Jr^-T(theta)   (J_l = Jr^T, model/so3.hpp)
///   v' = P_F F / m:                dv'/d(x_j, theta_j, v_j, w_j) = -P_F (K_x, K_phi G_j, C_v, C_w)
///   / m w' = P_alpha alpha,  alpha = I_w^-1 b,  b = P_T T - w x I_w w:
///     dalpha/dphi_i += -[alpha]x + I_w^-1 [b]x - I_w^-1 [w]x (I_w [w]x - [I_w w]x)
///     dalpha/dw_i   += -I_w^-1 ([w]x I_w - [I_w w]x)
///   plus -I_w^-1 P_T times the torque rows of K and C,
/// using dI_w = [dphi]x I_w - I_w [dphi]x. A theta column maps through dphi = G dtheta,
/// G = J_l(theta_j): the world rotation of q = exp(theta) q_ref under a change of theta.

#include <cstddef>
#include <vector>

#include "integrators/block_jacobian.hpp"
#include "integrators/rigid_body_ode.hpp"
#include "model/mechanical_system.hpp"

namespace fiberdem {

class AnalyticJacobian {
 public:
  /// `pattern` must be the BlockJacobian of the ODE's system's implicit_coupling(); both are
  /// referenced (the ODE for its reference orientations, which y's rotation vectors turn).
  AnalyticJacobian(const RigidBodyOde& ode, const BlockJacobian& pattern);

  /// Fills `values` (nnz, CSC order of `pattern`) with df/dy at (t, y), every stored entry
  /// written. Returns false, values untouched, when the system has no linearisation. Throws
  /// RecoverableEvaluationError for non-finite forces, std::logic_error for a block that
  /// couples bodies outside the pattern.
  bool fill(double t, const double* y, double* values);

 private:
  /// Index of the (row body i, column body j) block among the stored ones, or -1.
  std::ptrdiff_t slot(std::size_t i, std::size_t j) const;

  const RigidBodyOde& ode_;
  const MechanicalSystem& system_;
  const BlockJacobian& pattern_;
  std::vector<std::size_t> first_slot_;  ///< per column body j, into neighbours_, size n + 1
  std::vector<std::size_t> neighbours_;  ///< row bodies of each column body's blocks, sorted
  // Scratch, reused between calls.
  State state_;
  Forces forces_;
  std::vector<LinearisationBlock> blocks_;
  std::vector<Mat6> stiffness_, damping_;  ///< summed, per slot
};

}  // namespace fiberdem
